"""The verdict of ScenarioRunner.result(): saturation, missed and late periods of a
wall-clock run, and the bounds a move states (expect)."""

from __future__ import annotations

import math

import pytest

from test_scenario import PERIOD, UM, feed_move, servo_record, truth_record, two_move_scenario
from tpsys_host.scenario import (
    MAXIMUM_LATE_FRACTION,
    MAXIMUM_SATURATION,
    ScenarioError,
    ScenarioRunner,
    parse_scenario,
)

#: Steps a standstill run covers (the scenario's first move would start at step 238).
STEPS = 100


def late_truth(step: int, late: bool = True):
    """A truth record of step, run on a held reference when late (truth_record fixes
    reference_late to False, as servo_record fixes saturated)."""
    record = truth_record(step)
    record.reference_late = late
    return record


def feed(runner: ScenarioRunner, servo_steps, *, saturated=(), late=()) -> None:
    """Servo records of servo_steps, the truth of every step 0..STEPS-1."""
    for step in servo_steps:
        record = servo_record(step)
        record.saturated = step in saturated
        runner.on_servo_record(record)
    for step in range(STEPS):
        runner.on_truth_record(late_truth(step, step in late))


# --- saturation --------------------------------------------------------------------------


def test_a_current_saturated_longer_than_the_maximum_fails_with_its_duration():
    """48 saturated cycles in a row (20.16 ms at 420 us) exceed 20 ms: the run fails."""
    assert MAXIMUM_SATURATION == 0.02 and 47 * PERIOD < MAXIMUM_SATURATION < 48 * PERIOD
    runner = ScenarioRunner(two_move_scenario(), PERIOD, use_truth=False)
    feed(runner, range(STEPS), saturated=range(30, 30 + 48))
    result = runner.result()
    assert result.errors == [
        'the current stayed saturated for 20.2 ms (more than 20 ms): the rig cannot follow'
    ]
    assert result.longest_saturation == pytest.approx(48 * PERIOD)


def test_a_current_saturated_just_under_the_maximum_passes():
    """47 saturated cycles in a row (19.74 ms) are within the limit."""
    runner = ScenarioRunner(two_move_scenario(), PERIOD, use_truth=False)
    feed(runner, range(STEPS), saturated=range(30, 30 + 47))
    result = runner.result()
    assert result.ok, result.errors
    assert result.longest_saturation == pytest.approx(47 * PERIOD)


def test_saturation_counts_only_cycles_in_a_row():
    """Two runs of 40 saturated cycles split by one unsaturated cycle are no 80 in a row."""
    runner = ScenarioRunner(two_move_scenario(), PERIOD, use_truth=False)
    feed(runner, range(STEPS), saturated=[*range(10, 50), *range(51, 91)])
    result = runner.result()
    assert result.ok, result.errors
    assert result.longest_saturation == pytest.approx(40 * PERIOD)


# --- missed and late periods -------------------------------------------------------------

MISSED = {20, 21, 22, 50}  # two gaps in the servo records, four steps


def test_wall_clock_steps_missing_from_the_servo_records_are_missed_periods():
    """Wall clock: a step without a servo record is a period the servo missed, no gap."""
    runner = ScenarioRunner(two_move_scenario(), PERIOD, use_truth=True, wall_clock=True)
    feed(runner, [step for step in range(STEPS) if step not in MISSED])
    result = runner.result()
    assert result.missed_periods == len(MISSED)
    assert result.data_gaps == 0
    assert result.ok, result.errors


def test_sim_clock_steps_missing_from_the_servo_records_are_data_gaps():
    """Sim clock: the same missing steps are lost data, an error, and no missed period."""
    runner = ScenarioRunner(two_move_scenario(), PERIOD, use_truth=True)
    feed(runner, [step for step in range(STEPS) if step not in MISSED])
    result = runner.result()
    assert result.missed_periods == 0
    assert result.data_gaps == 2
    assert result.errors == ['2 gaps in the recorded signals: metrics are incomplete']


def test_truth_records_on_a_held_reference_are_late_periods_counted_once():
    """reference_late truth records count in late_periods; a repeated record does not."""
    runner = ScenarioRunner(two_move_scenario(), PERIOD, use_truth=True, wall_clock=True)
    feed(runner, range(STEPS), late={3, 4, 40, 70})
    runner.on_truth_record(late_truth(40))
    result = runner.result()
    assert result.late_periods == 4
    assert result.ok, result.errors


LIMIT = round(MAXIMUM_LATE_FRACTION * STEPS)  # 20 of 100 periods


@pytest.mark.parametrize(
    'missed, late, ok',
    [
        (10, LIMIT - 11, True),
        (10, LIMIT - 10, True),
        (10, LIMIT - 9, False),
        (LIMIT + 1, 0, False),
        (0, LIMIT + 1, False),
    ],
)
def test_a_wall_clock_run_fails_when_too_many_periods_were_missed_or_late(missed, late, ok):
    """More than MAXIMUM_LATE_FRACTION of the periods missed (servo) plus late (plant)
    fail the run: the machine did not hold the period; at or below the limit it passes."""
    runner = ScenarioRunner(two_move_scenario(), PERIOD, use_truth=True, wall_clock=True)
    feed(
        runner,
        [step for step in range(STEPS) if not 10 <= step < 10 + missed],
        late=set(range(60, 60 + late)),
    )
    result = runner.result()
    assert (result.missed_periods, result.late_periods) == (missed, late)
    if ok:
        assert result.ok, result.errors
    else:
        (error,) = result.errors
        assert error.startswith(
            f'{missed} periods missed by the servo and {late} run on a '
            f'held reference, of {STEPS} '
        ), error
        assert error.endswith('this machine did not hold the sample period'), error


# --- expect ------------------------------------------------------------------------------


def run_move(expect: dict, after: list[float]) -> ScenarioRunner:
    """One move of +10 mm in 10 cycles from step 119, then its 0.05 s hold (119 cycles,
    to step 247), with `after` the measured minus target position from the reference end."""
    scenario = parse_scenario(
        {
            'name': 'expect',
            'start_time': 0.05,
            'moves': [{'by': 0.01, 'hold': 0.05, 'expect': expect}],
        }
    )
    runner = ScenarioRunner(scenario, PERIOD, use_truth=False)
    for step in range(119):
        runner.on_servo_record(servo_record(step))
    feed_move(runner, 119, 10, 1, 0.2, 0.21, 247, after)
    assert runner.finished and len(runner.result().moves) == 1
    return runner


#: Overshoot 3 um, undershoot 2 um, settled after 2 periods (0.84 ms), no tracking error.
AFTER = [3 * UM, -2 * UM]


def test_a_move_that_keeps_its_bounds_passes():
    """Every stated bound kept (an error bound of 0 by an error of exactly 0) passes."""
    runner = run_move(
        {
            'overshoot_um': 3.5,
            'undershoot_um': 2.5,
            'settling_ms': 1.0,
            'position_rms_um': 0,
            'position_peak_um': 0,
        },
        AFTER,
    )
    result = runner.result()
    assert result.ok, result.errors
    move = result.moves[0]
    assert move.overshoot == pytest.approx(3 * UM)
    assert move.undershoot == pytest.approx(2 * UM)
    assert move.settling_time == pytest.approx(2 * PERIOD)


@pytest.mark.parametrize(
    'expect, error',
    [
        ({'overshoot_um': 2.5}, 'move 1: overshoot 3 um above the expected 2.5'),
        ({'undershoot_um': 1.5}, 'move 1: undershoot 2 um above the expected 1.5'),
        ({'settling_ms': 0.5}, 'move 1: settling 0.84 ms above the expected 0.5'),
    ],
)
def test_a_move_that_breaks_a_bound_fails_naming_move_metric_and_bound(expect, error):
    """A broken bound fails the run with the move, the metric, its value and the bound."""
    assert run_move(expect, AFTER).result().errors == [error]


def test_every_broken_bound_is_reported():
    """Two broken bounds of one move give two errors; the kept one none."""
    errors = (
        run_move({'overshoot_um': 1, 'undershoot_um': 1, 'settling_ms': 5}, AFTER).result().errors
    )
    assert errors == [
        'move 1: overshoot 3 um above the expected 1',
        'move 1: undershoot 2 um above the expected 1',
    ]


def test_a_move_that_never_settles_breaks_a_settling_bound():
    """A move still outside the window at the end of its hold has no settling time:
    a settling bound is broken, not silently kept."""
    runner = run_move({'settling_ms': 50}, [0.0] * 118 + [5 * UM])
    assert math.isnan(runner.result().moves[0].settling_time)
    assert runner.result().errors == [
        'move 1: no settling within its window (it never '
        'settled), where at most 50 ms was expected'
    ]


@pytest.mark.parametrize(
    'expect, words',
    [
        ({'overshoot_mm': 1}, 'expect must map some of'),
        ([10], 'expect must map some of'),
        ({'overshoot_um': -1}, 'expected bounds must not be negative'),
        ({'settling_ms': 'fast'}, 'expect.settling_ms must be a finite number'),
        ({'overshoot_um': True}, 'expect.overshoot_um must be a finite number'),
        ({'position_rms_um': math.inf}, 'expect.position_rms_um must be a finite number'),
    ],
)
def test_parse_scenario_rejects_bad_expect(expect, words):
    """An unknown key, a negative bound or a non-number in expect is a ScenarioError
    naming the move."""
    document = {'moves': [{'by': 0.1, 'hold': 0.3}, {'by': 0.1, 'hold': 0.3, 'expect': expect}]}
    with pytest.raises(ScenarioError, match=f'scenario: move 2: {words}'):
        parse_scenario(document)
