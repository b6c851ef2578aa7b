"""Unit tests of the thesis metrics (no rclpy)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tpsys_host.metrics import (
    ErrorStatistic,
    MoveSignals,
    format_table,
    move_metrics,
    settling_time,
)

PERIOD = 420e-6
UM = 1e-6


def make_signals(
    measured,
    reference_end,
    *,
    reference=None,
    reference_velocity=None,
    reference_acceleration=None,
    velocity=None,
    acceleration=None,
    current=None,
    saturated=None,
) -> MoveSignals:
    """MoveSignals with zeros for every signal not given."""
    measured = np.asarray(measured, dtype=float)
    n = measured.size

    def column(values, dtype=float):
        return np.zeros(n, dtype=dtype) if values is None else np.asarray(values, dtype=dtype)

    return MoveSignals(
        period=PERIOD,
        reference_position=column(reference),
        reference_velocity=column(reference_velocity),
        reference_acceleration=column(reference_acceleration),
        measured_position=measured,
        velocity=column(velocity),
        acceleration=column(acceleration),
        current=column(current),
        saturated=column(saturated, bool),
        reference_end=reference_end,
    )


def step_response(start: float, target: float):
    """A 100-sample move; afterwards 2 um lag, 3 um overshoot, then settling to the target."""
    direction = 1.0 if target >= start else -1.0
    reference = np.concatenate(
        [np.linspace(start, target, 100, endpoint=False), np.full(60, target)]
    )
    after = np.array([-2.0, -1.0, 1.5, 3.0, 2.0, -0.5, 0.8, 0.2] + [0.0] * 52) * UM
    measured = reference.copy()
    measured[100:] = target + direction * after
    return reference, measured


# --- overshoot / undershoot / settling ---------------------------------------------------


@pytest.mark.parametrize('start, target', [(0.2, 0.21), (0.21, 0.2)], ids=['positive', 'negative'])
def test_overshoot_and_undershoot_of_a_step(start, target):
    """3 um past the target is overshoot, 2 um short of it is undershoot, in both directions."""
    reference, measured = step_response(start, target)
    metrics = move_metrics(1, start, target, make_signals(measured, 100, reference=reference))
    assert metrics.overshoot == pytest.approx(3.0 * UM, abs=1e-15)
    assert metrics.undershoot == pytest.approx(2.0 * UM, abs=1e-15)
    # last sample outside +-1 um is index 4 after the end (2 um): settled one period later
    assert metrics.settled
    assert metrics.settling_time == pytest.approx(5 * PERIOD, rel=1e-12)
    assert metrics.reference_duration == pytest.approx(100 * PERIOD, rel=1e-12)
    assert (metrics.start_position, metrics.target_position) == (start, target)


def test_no_overshoot_when_approaching_from_one_side():
    """A response that never passes the target has zero overshoot."""
    measured = np.concatenate([np.linspace(0.0, 0.01, 10), 0.01 - np.array([5, 3, 1, 0]) * UM])
    metrics = move_metrics(1, 0.0, 0.01, make_signals(measured, 10))
    assert metrics.overshoot == 0.0
    assert metrics.undershoot == pytest.approx(5 * UM, abs=1e-15)


def test_settling_time_is_last_outside_sample_plus_one_period():
    """Last |error| > 1 um at index 2 gives a settling time of 3 periods."""
    error = np.array([3.0, -2.0, 1.5, 0.5, -0.9, 1.0, -1.0, 0.0, 0.0]) * UM
    assert settling_time(error, 1e-6, PERIOD) == (3 * PERIOD, True)


def test_settling_time_zero_when_never_outside():
    """Inside the window from the first sample on: settling time 0."""
    error = np.array([0.5, -1.0, 1.0, 0.0]) * UM
    assert settling_time(error, 1e-6, PERIOD) == (0.0, True)


def test_settling_time_nan_when_still_outside_at_the_end():
    """Outside the window at the last sample: NaN and not settled."""
    error = np.array([0.5, 0.0, -1.2]) * UM
    time, settled = settling_time(error, 1e-6, PERIOD)
    assert math.isnan(time) and settled is False


def test_unsettled_move_reports_nan():
    """move_metrics carries the unsettled result through."""
    measured = np.concatenate([np.linspace(0.0, 0.01, 10), np.full(5, 0.01 + 4 * UM)])
    metrics = move_metrics(1, 0.0, 0.01, make_signals(measured, 10))
    assert not metrics.settled and math.isnan(metrics.settling_time)


def test_window_edge_survives_float_round_off():
    """A position exactly 1 um (in decimal) from the target counts as inside."""
    target = 0.21
    measured = np.concatenate([np.linspace(0.2, target, 10), [target + 1e-6, target - 1e-6]])
    metrics = move_metrics(1, 0.2, target, make_signals(measured, 10))
    assert metrics.settled and metrics.settling_time == 0.0


# --- tracking errors ---------------------------------------------------------------------


@pytest.mark.parametrize(
    'error, rms, peak',
    [
        ([3.0, -4.0], math.sqrt(12.5), 4.0),
        ([1.0, -1.0, 1.0, -1.0], 1.0, 1.0),
        ([0.0, 0.0, 0.0, -2.0], 1.0, 2.0),
        ([-5.0], 5.0, 5.0),
    ],
)
def test_error_statistic_on_hand_made_arrays(error, rms, peak):
    """RMS and peak of small arrays with known answers."""
    statistic = ErrorStatistic.of(np.array(error))
    assert statistic.rms == pytest.approx(rms, rel=1e-15)
    assert statistic.peak == peak


def test_error_statistic_of_empty_array_is_nan():
    """No samples: NaN."""
    statistic = ErrorStatistic.of(np.array([]))
    assert math.isnan(statistic.rms) and math.isnan(statistic.peak)


def test_tracking_errors_only_while_the_reference_moves():
    """Position/velocity/acceleration errors use samples before reference_end only."""
    reference = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 6.0, 6.0, 6.0]) * 1e-3
    deviation = np.array([0.0, 1.0, -2.0, 2.0, 0.0, -1.0, 50.0, -50.0, 50.0, 40.0]) * UM
    reference_velocity = np.array([0.0, 0.1, 0.2, 0.2, 0.2, 0.1, 0.0, 0.0, 0.0, 0.0])
    velocity = reference_velocity - np.array([0.1, 0.0, 0.0, 0.3, 0.0, 0.0, 9.0, 9, 9, 9])
    reference_acceleration = np.array([1.0, 1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0])
    acceleration = reference_acceleration - np.array([2.0, 0, 0, 0, 0, 1.0, 7.0, 7, 7, 7])
    signals = make_signals(
        reference - deviation,
        6,
        reference=reference,
        reference_velocity=reference_velocity,
        velocity=velocity,
        reference_acceleration=reference_acceleration,
        acceleration=acceleration,
    )
    metrics = move_metrics(1, 0.0, 6e-3, signals)
    assert metrics.position_error.rms == pytest.approx(math.sqrt(10.0 / 6.0) * UM, rel=1e-9)
    assert metrics.position_error.peak == pytest.approx(2.0 * UM, rel=1e-9)
    assert metrics.velocity_error.rms == pytest.approx(math.sqrt(0.1 / 6.0), rel=1e-9)
    assert metrics.velocity_error.peak == pytest.approx(0.3, rel=1e-9)
    assert metrics.acceleration_error.rms == pytest.approx(math.sqrt(5.0 / 6.0), rel=1e-9)
    assert metrics.acceleration_error.peak == pytest.approx(2.0, rel=1e-9)
    assert metrics.standstill_position_error.peak == pytest.approx(50.0 * UM, rel=1e-9)
    assert metrics.standstill_position_error.rms == pytest.approx(
        math.sqrt((3 * 2500.0 + 1600.0) / 4.0) * UM, rel=1e-9
    )


def test_cruise_velocity_error_uses_only_constant_speed_samples():
    """Only samples with a_ref == 0 and v_ref != 0 before reference_end count as cruising."""
    reference_velocity = np.array([0.0, 0.5, 1.0, 1.0, 1.0, 0.5, 0.0, 0.3, 0.3, 0.0])
    reference_acceleration = np.array([0.0, 5.0, 0.0, 0.0, 0.0, -5.0, 0.0, 0.0, 0.0, 0.0])
    velocity_error = np.array([0.7, 0.6, 0.01, -0.02, 0.02, -0.6, 0.8, 0.9, 0.9, 0.9])
    signals = make_signals(
        np.zeros(10),
        6,
        reference_velocity=reference_velocity,
        reference_acceleration=reference_acceleration,
        velocity=reference_velocity - velocity_error,
    )
    cruise = move_metrics(1, 0.0, 0.0, signals).cruise_velocity_error
    assert cruise.rms == pytest.approx(math.sqrt(9e-4 / 3.0), rel=1e-9)
    assert cruise.peak == pytest.approx(0.02, rel=1e-9)


def test_cruise_velocity_error_nan_without_cruise():
    """A move that never cruises has a NaN cruise error."""
    signals = make_signals(
        np.zeros(4),
        3,
        reference_velocity=[0.0, 1.0, 1.0, 0.0],
        reference_acceleration=[1.0, 1.0, -1.0, 0.0],
    )
    cruise = move_metrics(1, 0.0, 0.0, signals).cruise_velocity_error
    assert math.isnan(cruise.rms) and math.isnan(cruise.peak)


def test_peak_current_and_saturated_cycles():
    """Largest |current| over the window and the number of saturated cycles."""
    signals = make_signals(
        np.zeros(6),
        3,
        current=[1.0, -7.5, 3.0, 2.0, -1.0, 0.0],
        saturated=[False, True, True, False, True, False],
    )
    metrics = move_metrics(1, 0.0, 0.0, signals)
    assert metrics.peak_current == 7.5
    assert metrics.saturated_cycles == 3


# --- format_table ------------------------------------------------------------------------


def test_format_table_renders_micrometres_and_milliseconds():
    """Overshoot 3 um shows as 3.00, a 5-period settling as 2.1 ms, currents in A."""
    reference, measured = step_response(0.2, 0.21)
    current = np.zeros(160)
    current[10] = -12.346
    metrics = move_metrics(
        7, 0.2, 0.21, make_signals(measured, 100, reference=reference, current=current)
    )
    lines = format_table([metrics]).splitlines()
    assert len(lines) == 3
    assert '[um]' in lines[1] and '[ms]' in lines[1] and '[mm/s]' in lines[1]
    row = lines[2].split()
    assert row[:6] == ['7', '0.2000', '0.2100', '2.00', '3.00', '2.1']
    assert row[6:8] == ['0.00', '0.00']  # measured == reference while moving
    assert row[-1] == '12.35'


def test_format_table_says_never_for_unsettled():
    """An unsettled move shows 'never' in the settle column."""
    measured = np.concatenate([np.linspace(0.0, 0.01, 10), np.full(5, 0.01 + 4 * UM)])
    metrics = move_metrics(2, 0.0, 0.01, make_signals(measured, 10))
    row = format_table([metrics]).splitlines()[2].split()
    assert row[4] == '4.00' and row[5] == 'never'
