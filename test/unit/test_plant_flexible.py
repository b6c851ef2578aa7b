"""Error sources of Sec. 5.5, 6.3 and 8.1: flexible payload, moving frame, disturbances.

Pure Python (the full-stroke frame test runs the in-process loop without ROS).
Expected values come from the mechanics of the models (modal frequency and damping,
static deflections, impulse and momentum), not from the code under test.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from plant_support import FREE, KF, PERIOD
from tpsys_host.rigs import load_rig, rig_file
from tpsys_host.scenario import parse_scenario
from tpsys_host.simulation import simulate
from ywagon_common.parameters import ParameterError
from ywagon_plant.config import PlantConfig
from ywagon_plant.plant_model import WagonPlant

BALL_NO_COGGING = replace(
    FREE,
    mass=40.0,
    friction_model='stick_slip',
    friction_breakaway=40.0,
    friction_coulomb_positive=27.92,
    friction_coulomb_negative=26.34,
    air_bearings=False,
)


def _crossings(signal: np.ndarray) -> np.ndarray:
    """Interpolated sample indices where the signal changes sign."""
    index = np.flatnonzero(np.sign(signal[:-1]) * np.sign(signal[1:]) < 0)
    return index + signal[index] / (signal[index] - signal[index + 1])


def _peaks(signal: np.ndarray) -> np.ndarray:
    """|peak| of each half-wave, refined by a parabola through the three highest samples."""
    magnitude = np.abs(signal)
    middle = magnitude[1:-1]
    index = np.flatnonzero((middle > magnitude[:-2]) & (middle >= magnitude[2:])) + 1
    a, b, c = magnitude[index - 1], magnitude[index], magnitude[index + 1]
    return b + 0.125 * (a - c) ** 2 / (2.0 * b - a - c)


@pytest.mark.parametrize('frequency, damping_ratio', [(40.0, 0.03), (25.0, 0.08)])
def test_flexible_payload_mode_shows_in_the_step_response(frequency, damping_ratio):
    """A force step excites the wagon-payload mode: its measured f_d and zeta are the set ones."""
    config = replace(
        FREE,
        mass=30.0,
        payload_mass=20.0,
        payload_frequency=frequency,
        payload_damping_ratio=damping_ratio,
    )
    plant = WagonPlant(config)
    force = KF * 5.0
    samples = [plant.update(5.0) for _ in range(int(0.5 / PERIOD))]
    # what the wagon feels beyond the rigid-body acceleration F / m
    ringing = np.array([s.acceleration for s in samples]) - force / config.mass
    crossings = _crossings(ringing)
    measured_frequency = 1.0 / (2.0 * np.mean(np.diff(crossings[:20])) * PERIOD)
    expected_frequency = frequency * math.sqrt(1.0 - damping_ratio**2)
    assert measured_frequency == pytest.approx(expected_frequency, rel=2e-3)
    peaks = _peaks(ringing)[1:21]  # successive half-waves
    decrement = np.log(peaks[0] / peaks[-1]) / ((len(peaks) - 1) / 2.0)  # per full cycle
    measured_ratio = decrement / math.sqrt(4.0 * math.pi**2 + decrement**2)
    assert measured_ratio == pytest.approx(damping_ratio, rel=0.03)


def test_payload_and_frame_settle_to_their_static_deflections():
    """Constant motor force: the frame yields F / k_f back, the payload lags m_p a / k_p."""
    config = replace(
        FREE,
        payload_mass=20.0,
        payload_frequency=40.0,
        payload_damping_ratio=0.3,
        frame_mass=100.0,
        frame_damping_ratio=0.5,
    )
    plant = WagonPlant(config)
    force = KF * 3.0
    for _ in range(int(0.3 / PERIOD)):
        sample = plant.update(3.0)
    assert sample.scale_displacement == pytest.approx(-force / config.frame_stiffness, rel=1e-4)
    wagon = config.mass - config.payload_mass
    reduced = wagon * config.payload_mass / config.mass
    payload_stiffness = reduced * (2.0 * math.pi * config.payload_frequency) ** 2
    acceleration = force / config.mass
    assert sample.acceleration == pytest.approx(acceleration, rel=1e-4)
    assert sample.payload_displacement == pytest.approx(
        -config.payload_mass * acceleration / payload_stiffness, rel=1e-4
    )


def _clamped_payload(clamp_force: float) -> PlantConfig:
    """A free 30 kg wagon, 20 kg of it a payload on a stiff, damped mount with a clamp."""
    return replace(
        FREE,
        mass=30.0,
        payload_mass=20.0,
        payload_frequency=1000.0,
        payload_damping_ratio=0.5,
        payload_clamp_force=clamp_force,
    )


def test_a_clamp_that_holds_leaves_the_payload_mode_as_it_was():
    """300 N on 30 kg asks 200 N of the mount: a clamp of 1000 N never slips, so the
    wagon moves exactly as with no clamp at all."""
    runs = []
    for clamp in (0.0, 1000.0):
        plant = WagonPlant(_clamped_payload(clamp))
        runs.append([plant.update(300.0 / KF) for _ in range(500)])
    assert [s.position for s in runs[0]] == [s.position for s in runs[1]]
    assert [s.payload_displacement for s in runs[0]] == [s.payload_displacement for s in runs[1]]


def test_a_clamp_that_slips_passes_its_friction_and_holds_again_once_the_slip_stops():
    """300 N with a 100 N clamp: the wagon (10 kg without its payload) accelerates at
    (300 - 100) / 10 and the 20 kg payload at 100 / 20 m/s^2, so after t = 0.1 s the
    payload has fallen back by (20 - 5) t^2 / 2 and lags by 15 t m/s.  With the force off
    the clamp's 100 N closes that at 10 + 5 m/s^2 in another 0.1 s, the payload falling
    back as far again, and then holds: both move on at the momentum's 300 N x t / 30 kg."""
    plant = WagonPlant(_clamped_payload(100.0))
    pushed = [plant.update(300.0 / KF) for _ in range(int(round(0.1 / PERIOD)))]
    later = pushed[len(pushed) // 2 :]
    assert np.mean([s.acceleration for s in later]) == pytest.approx(20.0, rel=1e-3)
    coasting = [plant.update(0.0) for _ in range(int(round(0.4 / PERIOD)))]
    elapsed = len(pushed) * PERIOD
    assert coasting[-1].payload_displacement == pytest.approx(-15.0 * elapsed**2, rel=1e-3)
    assert coasting[-1].velocity == pytest.approx(300.0 * elapsed / 30.0, rel=1e-3)
    # held again: over the last 0.2 s the payload no longer moves on the wagon
    assert coasting[-1].payload_displacement == pytest.approx(
        coasting[len(coasting) // 2].payload_displacement, abs=1e-9
    )


def test_a_clamp_without_a_payload_is_refused():
    with pytest.raises(ParameterError, match="'payload_clamp_force' = 50.0"):
        replace(FREE, payload_clamp_force=50.0)


def test_frame_moves_at_most_a_tenth_of_a_millimetre_on_a_full_stroke_move():
    """Sec. 4.1: the documented frame (100 kg, defaults) moves <= 0.1 mm on a 1.1 m ball move."""
    rig = load_rig(rig_file('ball_y'))
    rig = replace(rig, plant=replace(rig.plant, initial_position=0.1, frame_mass=100.0))
    scenario = parse_scenario({'name': 'full_stroke', 'moves': [{'target': 1.2, 'hold': 0.2}]})
    run = simulate(rig, scenario, keep_records=True)
    assert run.result.ok, run.result.errors
    frame = max(abs(truth.scale_displacement) for truth in run.truth_records)
    assert 0.08e-3 < frame <= 0.1e-3


def test_prescribed_frame_motion_moves_the_scale_under_a_free_wagon():
    """Shaking the frame 100 um at 3 Hz: a frictionless wagon stays put, the scale moves below."""
    # phase pi/2: the frame starts at rest (at +100 um), like the wagon on it
    amplitude = 100e-6
    shake = {
        'frame_motion_amplitudes': (amplitude,),
        'frame_motion_frequencies': (3.0,),
        'frame_motion_phases': (0.5 * math.pi,),
    }
    plant = WagonPlant(replace(FREE, **shake))
    x0 = FREE.initial_position
    samples = [plant.update(0.0) for _ in range(int(0.5 / PERIOD))]
    for sample in samples:
        t = sample.step * PERIOD
        assert sample.scale_displacement == pytest.approx(
            amplitude * math.cos(6.0 * math.pi * t), abs=1e-15
        )
        # the wagon stands still: its reading is minus the scale's motion since step 0
        assert sample.position + sample.scale_displacement - amplitude == pytest.approx(
            x0, abs=1e-12
        )
    assert max(abs(s.position - x0) for s in samples) > 1.99 * amplitude


def test_prescribed_frame_motion_carries_a_stuck_ball_wagon_along():
    """The same shake needs 40 kg (6 pi)^2 100 um = 1.4 N: the ball wagon stays stuck on it."""
    shake = {
        'frame_motion_amplitudes': (100e-6,),
        'frame_motion_frequencies': (3.0,),
        'frame_motion_phases': (0.5 * math.pi,),
    }
    plant = WagonPlant(replace(BALL_NO_COGGING, **shake))
    samples = [plant.update(0.0) for _ in range(int(0.5 / PERIOD))]
    assert all(s.stuck and s.position == BALL_NO_COGGING.initial_position for s in samples)
    assert max(abs(s.friction_force) for s in samples) == pytest.approx(
        40.0 * (6.0 * math.pi) ** 2 * 100e-6, rel=1e-3
    )


def test_sinusoidal_disturbance_force_acts_as_f_dis_of_eq_4_9():
    """F_dis = A sin(w t) on a free wagon: v = -A (1 - cos w t) / (m w); reported per instant."""
    amplitude, frequency = 20.0, 35.0
    omega = 2.0 * math.pi * frequency
    plant = WagonPlant(
        replace(
            FREE,
            disturbance_force_amplitudes=(amplitude,),
            disturbance_force_frequencies=(frequency,),
            disturbance_force_phases=(0.0,),
        )
    )
    for _ in range(500):
        sample = plant.update(0.0)
        t = sample.step * PERIOD
        expected = -amplitude * (1.0 - math.cos(omega * t)) / (FREE.mass * omega)
        assert sample.velocity == pytest.approx(expected, rel=1e-6, abs=1e-12)
        assert sample.disturbance_force == pytest.approx(amplitude * math.sin(omega * t), abs=1e-9)


def test_half_sine_impulse_changes_the_momentum_by_its_integral():
    """A 100 N, 2 ms half-sine pulse at 10 ms: v changes by -100 * 2 * 2 ms / (pi m), only then."""
    plant = WagonPlant(
        replace(
            FREE,
            disturbance_impulse_times=(0.01,),
            disturbance_impulse_forces=(100.0,),
            disturbance_impulse_duration=2e-3,
        )
    )
    samples = [plant.update(0.0) for _ in range(100)]
    before = [s for s in samples if s.step * PERIOD <= 0.01]
    after = [s for s in samples if s.step * PERIOD >= 0.012]
    assert all(s.velocity == 0.0 for s in before)
    impulse = 100.0 * 2.0 * 2e-3 / math.pi
    for sample in after:
        # the pulse's kinks at start and end fall inside sub-steps: 2nd-order error there
        assert sample.velocity == pytest.approx(-impulse / FREE.mass, rel=1e-3)
