"""The wagon's accelerometer (beyond the thesis's rigs, issue 15): what it reads.

Expected values from the mechanics: a free wagon pushed by a constant force reads F / m,
one standing stuck on a shaken frame reads the frame's acceleration, a free one on it
reads nothing (its inertial acceleration is zero while the scale moves below it), one
on a compliant frame reads the sum; the bias and noise are the stated ones.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from plant_support import FREE, KF, PERIOD, without_friction_and_cogging
from tpsys_host.rigs import load_rig, rig_file
from ywagon_plant.plant_model import WagonPlant

WITH_ACCELEROMETER = replace(FREE, accelerometer=True)
#: Table 6.2's hand shake: 100 um at 3 Hz, from rest.
SHAKE = {
    'frame_motion_amplitudes': (100e-6,),
    'frame_motion_frequencies': (3.0,),
    'frame_motion_phases': (0.5 * math.pi,),
}


def _readings(plant: WagonPlant, current: float, periods: int) -> list[float]:
    readings = []
    for _ in range(periods):
        plant.update(current)
        readings.append(plant.latch().acceleration)
    return readings


def test_a_rig_without_an_accelerometer_latches_nan():
    plant = WagonPlant(FREE)
    assert math.isnan(plant.latch().acceleration)
    plant.update(1.0)
    assert math.isnan(plant.latch().acceleration)


def test_a_constant_force_reads_force_over_mass():
    plant = WagonPlant(WITH_ACCELEROMETER)
    assert plant.latch().acceleration == 0.0  # at rest, no period before
    readings = _readings(plant, 2.0, 200)
    # the amplifier's defaults are ideal: the force acts from the first period on
    assert readings == pytest.approx([KF * 2.0 / FREE.mass] * 200, rel=1e-9)


def test_a_free_wagon_on_a_shaken_frame_reads_nothing_while_the_scale_moves():
    plant = WagonPlant(replace(WITH_ACCELEROMETER, **SHAKE))
    readings, moved = [], 0.0
    for _ in range(int(0.4 / PERIOD)):
        sample = plant.update(0.0)
        readings.append(plant.latch().acceleration)
        moved = max(moved, abs(sample.position - FREE.initial_position))
    assert moved > 150e-6  # the encoder sees the shake
    assert max(abs(r) for r in readings) < 1e-9  # the wagon's inertial acceleration is 0


def test_a_stuck_wagon_on_a_shaken_frame_reads_the_frames_acceleration():
    ball = without_friction_and_cogging(load_rig(rig_file('ball_y')).plant)
    ball = replace(
        ball,
        friction_coulomb_positive=30.0,
        friction_coulomb_negative=30.0,
        accelerometer=True,
        **SHAKE,
    )
    plant = WagonPlant(ball)
    omega, amplitude = 6.0 * math.pi, 100e-6
    for _ in range(int(0.4 / ball.sample_period)):
        sample = plant.update(0.0)
        assert sample.stuck
        end = sample.step * ball.sample_period
        start = end - ball.sample_period
        # the mean of s'' over the period: the change of s' = -A w sin(w t) over it
        mean = -amplitude * omega * (math.sin(omega * end) - math.sin(omega * start))
        assert plant.latch().acceleration == pytest.approx(mean / ball.sample_period, abs=1e-9)


def test_on_a_compliant_frame_it_reads_the_motor_force_over_the_mass():
    """Pushing the wagon pushes the frame back (100 kg on its spring, ringing): against
    the frame the wagon's acceleration rings too, but the motor force is the only force
    on the frictionless wagon, so its inertial acceleration -- the reading -- is F / m."""
    config = replace(WITH_ACCELEROMETER, frame_mass=100.0, frame_damping_ratio=0.05)
    plant = WagonPlant(config)
    against_frame = []
    for _ in range(400):
        against_frame.append(plant.update(3.0).acceleration)
        assert plant.latch().acceleration == pytest.approx(KF * 3.0 / config.mass, rel=1e-9)
    assert np.ptp(against_frame) > 0.1 * KF * 3.0 / config.mass  # the frame rings


def test_bias_and_noise_are_the_stated_ones_and_seeded():
    config = replace(WITH_ACCELEROMETER, accelerometer_bias=0.1, accelerometer_noise=0.01)
    readings = np.array(_readings(WagonPlant(config), 0.0, 20_000))
    assert readings.mean() == pytest.approx(0.1, abs=3 * 0.01 / math.sqrt(20_000))
    assert readings.std() == pytest.approx(0.01, rel=0.03)
    assert _readings(WagonPlant(config), 0.0, 50) == readings[:50].tolist()
    other = np.array(_readings(WagonPlant(replace(config, noise_seed=2)), 0.0, 50))
    assert not np.array_equal(other, readings[:50])


def test_the_accelerometers_noise_leaves_the_encoder_noise_unchanged():
    jittery = replace(FREE, encoder_noise=0.3e-6)
    plain, fused = (
        WagonPlant(jittery),
        WagonPlant(replace(jittery, accelerometer=True, accelerometer_noise=0.01)),
    )
    for _ in range(500):
        plain.update(0.1)
        fused.update(0.1)
        assert plain.latch().ticks == fused.latch().ticks


def test_its_filter_answers_a_constant_force_like_a_first_order_lag():
    """From rest, a constant acceleration a through a first-order filter of corner f
    reads a (1 - exp(-2 pi f t)) at t = k h: the continuous step response, sampled."""
    corner = 300.0
    plant = WagonPlant(replace(WITH_ACCELEROMETER, accelerometer_bandwidth=corner))
    readings = _readings(plant, 2.0, 100)
    steady = KF * 2.0 / FREE.mass
    times = PERIOD * np.arange(1, 101)
    expected = steady * (1.0 - np.exp(-2.0 * math.pi * corner * times))
    assert readings == pytest.approx(expected.tolist(), rel=1e-9)


def test_its_filter_passes_half_the_power_at_its_corner():
    """A sinusoidal force at the corner frequency, well below the sample rate, reads
    1/sqrt(2) of its acceleration amplitude once the start has died out (the continuous
    filter's gain; the period's mean and the sampled input cost under 1 %)."""
    corner = 50.0
    plant = WagonPlant(replace(WITH_ACCELEROMETER, accelerometer_bandwidth=corner))
    periods = int(0.4 / PERIOD)
    readings = []
    for k in range(periods):
        plant.update(math.sin(2.0 * math.pi * corner * k * PERIOD))
        readings.append(plant.latch().acceleration)
    settled = np.array(readings[periods // 2 :])
    amplitude = 0.5 * np.ptp(settled)
    assert amplitude == pytest.approx(KF / FREE.mass / math.sqrt(2.0), rel=0.01)


def test_its_scale_error_scales_the_reading_not_the_bias():
    config = replace(WITH_ACCELEROMETER, accelerometer_scale_error=0.02, accelerometer_bias=0.1)
    readings = _readings(WagonPlant(config), 2.0, 50)
    assert readings == pytest.approx([0.1 + 1.02 * KF * 2.0 / FREE.mass] * 50, rel=1e-9)
