"""The plant phenomena the as-built rigs add: current and encoder noise, a delay longer
than a period, a compliant bearing mounting, the ball guides' presliding.

Pure Python.  Expected values from elementary statistics and mechanics (a series spring,
a mass on a spring, the standard normal's moments), not from the code under test.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from plant_support import FREE, KF, PERIOD
from ywagon_plant.bearings import bearing_modes
from ywagon_plant.config import PlantConfig
from ywagon_plant.noise import GaussianNoise
from ywagon_plant.plant_model import WagonPlant

NO_COGGING = {'cogging_amplitudes': (), 'cogging_harmonics': (), 'cogging_phases': ()}
#: Ball rig friction (Sec. 4.3.1) without cogging, its wagon presliding 5 um at breakaway.
BALL = replace(
    PlantConfig(),
    mass=40.0,
    friction_model='stick_slip',
    friction_breakaway=40.0,
    friction_coulomb_positive=27.92,
    friction_coulomb_negative=26.34,
    friction_viscous_positive=10.91,
    friction_viscous_negative=9.87,
    air_bearings=False,
    cable_chain_forces_positive=(),
    cable_chain_positions_positive=(),
    cable_chain_forces_negative=(),
    cable_chain_positions_negative=(),
    friction_presliding_distance=5e-6,
    **NO_COGGING,
)


# ----------------------------------------------------------------------------- noise
def test_gaussian_noise_has_its_rms_and_repeats_with_its_seed():
    """10^5 draws: mean 0 and RMS sigma within their standard errors; the same seed and
    stream give the same values, another stream other values."""
    noise = GaussianNoise(0.03, 7, 'current')
    values = np.array([noise.sample() for _ in range(100_000)])
    assert abs(values.mean()) < 4 * 0.03 / math.sqrt(values.size)
    assert values.std() == pytest.approx(0.03, rel=4 / math.sqrt(2 * values.size))
    again = GaussianNoise(0.03, 7, 'current')
    assert [again.sample() for _ in range(5)] == values[:5].tolist()
    other = GaussianNoise(0.03, 7, 'encoder')
    assert [other.sample() for _ in range(5)] != values[:5].tolist()
    assert not GaussianNoise(0.0, 7, 'current')


def test_current_noise_drives_the_motor_and_is_reproducible():
    """A held zero reference: the current the amplifier drives has the noise's RMS, the
    same run twice gives the same truth, and without noise the current is zero."""
    config = replace(FREE, current_noise=0.05, noise_seed=3)
    runs = []
    for _ in range(2):
        plant = WagonPlant(config)
        runs.append([plant.update(0.0) for _ in range(20_000)])
    currents = np.array([sample.current for sample in runs[0]])
    assert np.sqrt(np.mean(currents**2)) == pytest.approx(0.05, rel=0.03)
    assert [s.position for s in runs[0]] == [s.position for s in runs[1]]
    forces = np.array([sample.motor_force for sample in runs[0]])
    assert forces == pytest.approx(KF * currents, rel=1e-12)
    quiet = WagonPlant(FREE)
    assert all(quiet.update(0.0).current == 0.0 for _ in range(100))


def test_encoder_noise_jitters_the_count_of_a_wagon_at_rest():
    """A wagon at rest a quarter count above a count boundary, read-head jitter of one
    count RMS: the count falls below the boundary with probability
    Phi(-0.25) = 0.401, and without jitter never."""
    resolution = FREE.encoder_resolution
    start = 0.2 + 0.25 * resolution - math.fmod(0.2, resolution)
    config = replace(FREE, initial_position=start, encoder_noise=resolution, noise_seed=5)
    plant = WagonPlant(config)
    boundary = math.floor(start / resolution)
    below = 0
    draws = 20_000
    for _ in range(draws):
        plant.update(0.0)
        below += plant.latch().ticks < boundary
    probability = 0.5 * math.erfc(0.25 / math.sqrt(2.0))
    assert below / draws == pytest.approx(probability, abs=4 * math.sqrt(0.25 / draws))
    quiet = WagonPlant(replace(config, encoder_noise=0.0))
    for _ in range(100):
        quiet.update(0.0)
        assert quiet.latch().ticks == boundary


# ----------------------------------------------------------------------------- delay
@pytest.mark.parametrize('delay', [PERIOD, 2.5 * PERIOD])
def test_output_delay_longer_than_a_period_takes_whole_periods_from_the_history(delay):
    """A 5 A pulse of one period: it drives the wagon from delay after its period starts
    for exactly one period, so the velocity gained is Kf 5 A h / m, and none of it comes
    before the delay has passed."""
    plant = WagonPlant(replace(FREE, output_delay=delay))
    samples = [plant.update(5.0)] + [plant.update(0.0) for _ in range(5)]
    instants = PERIOD * np.arange(1, 7)
    gained = KF * 5.0 * PERIOD / FREE.mass
    for instant, sample in zip(instants, samples):
        driven = min(max(instant - delay, 0.0), PERIOD)
        assert sample.velocity == pytest.approx(gained * driven / PERIOD, rel=1e-9, abs=1e-15)


# ----------------------------------------------------------------------------- mounting
def test_bearing_mount_in_series_with_the_pads_sets_the_lateral_and_yaw_modes():
    """k_x = 1 / (1 / (k sin 40 deg) + 1 / k_m) per pad: the lateral mode 4 k_x on the
    mass, the yaw mode 4 k_x r_b^2 on J = m (L^2 + W^2) / 12, both damped at the mounting's
    ratio; without a mounting the pads' own modes."""
    config = replace(PlantConfig(), bearing_mount_stiffness=2e5, bearing_mount_damping_ratio=0.04)
    pad = config.bearing_stiffness * math.sin(config.bearing_pad_angle)
    per_pad = 1.0 / (1.0 / pad + 1.0 / 2e5)
    modes = bearing_modes(config)
    assert modes.lateral.stiffness == pytest.approx(4 * per_pad, rel=1e-12)
    inertia = config.mass * (config.wagon_length**2 + config.wagon_width**2) / 12
    assert modes.yaw.mass == pytest.approx(inertia, rel=1e-12)
    assert modes.yaw.stiffness == pytest.approx(
        4 * per_pad * config.bearing_lever_arm**2, rel=1e-12
    )
    assert modes.lateral.damping_ratio == pytest.approx(0.04, rel=1e-12)
    assert modes.yaw.damping_ratio == pytest.approx(0.04, rel=1e-12)
    # 100 N sideways moves the wagon 1 / (4 k_x) per newton: about 0.125 mm here (the
    # pads add 0.7 um)
    assert 100.0 * modes.lateral.static_compliance == pytest.approx(0.125e-3, rel=1e-2)
    rigid = bearing_modes(PlantConfig())
    assert rigid.lateral.stiffness == pytest.approx(4 * pad, rel=1e-12)


def test_compliant_mounting_turns_the_read_head_and_rings_at_the_yaw_frequency():
    """A constant motor force r_F off the centre of mass: the read head's offset rings at
    the yaw mode's damped frequency about r_enc sin(F r_F / k_yaw)."""
    config = replace(
        FREE,
        mass=500.0,
        bearing_mount_stiffness=2e5,
        bearing_mount_damping_ratio=0.02,
        motor_force_offset=0.03,
    )
    yaw = bearing_modes(config).yaw
    plant = WagonPlant(config)
    offsets = np.array([plant.update(5.0).encoder_offset for _ in range(4000)])
    static = config.encoder_lever_arm * math.sin(KF * 5.0 * 0.03 / yaw.stiffness)
    assert offsets[-1000:].mean() == pytest.approx(static, rel=0.05)
    assert offsets.max() == pytest.approx(
        static * (1 + math.exp(-math.pi * 0.02 / math.sqrt(1 - 0.02**2))), rel=0.02
    )
    crossings = np.flatnonzero(np.diff(np.sign(offsets - static)) > 0)
    measured = (crossings[-1] - crossings[0]) / (crossings.size - 1) * PERIOD
    natural = math.sqrt(yaw.stiffness / yaw.mass)
    assert 1.0 / measured == pytest.approx(
        natural * math.sqrt(1 - 0.02**2) / (2 * math.pi), rel=0.02
    )


# ----------------------------------------------------------------------------- presliding
@pytest.mark.parametrize('force', [10.0, -30.0])
def test_stuck_ball_wagon_presslides_force_over_stiffness_below_breakaway(force):
    """Below breakaway the wagon stays stuck and comes to rest force / k off where it
    stuck, k = breakaway / presliding distance: 1.25 um for 10 N at 40 N / 5 um."""
    plant = WagonPlant(BALL)
    for _ in range(5000):
        sample = plant.update(force / KF)
    stiffness = 40.0 / 5e-6
    assert sample.stuck
    assert sample.position - BALL.initial_position == pytest.approx(force / stiffness, rel=1e-6)
    assert abs(sample.velocity) < 1e-12
    assert sample.friction_force == pytest.approx(force, rel=1e-6)


def test_presliding_wagon_slides_above_breakaway_and_sticks_where_the_spring_holds():
    """41 N breaks it away; then 10 N lets it stop, and it sticks holding the 10 N with
    the spring relaxed at the rest position (it does not jump back)."""
    plant = WagonPlant(BALL)
    for _ in range(200):
        moving = plant.update(41.0 / KF)
    assert not moving.stuck and moving.velocity > 0.0
    for _ in range(3000):
        stopped = plant.update(10.0 / KF)
    assert stopped.stuck
    rest = stopped.position
    for _ in range(3000):
        held = plant.update(10.0 / KF)
    assert held.position == pytest.approx(rest, abs=1e-9)
    assert held.friction_force == pytest.approx(10.0, rel=1e-6)


def test_without_presliding_distance_the_stuck_wagon_does_not_move_at_all():
    """friction_presliding_distance 0: the Karnopp lock, exactly still."""
    plant = WagonPlant(replace(BALL, friction_presliding_distance=0.0))
    for _ in range(2000):
        sample = plant.update(30.0 / KF)
    assert sample.position == BALL.initial_position and sample.velocity == 0.0
