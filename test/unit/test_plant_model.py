"""Unit tests of the emulated rig (ywagon_plant): force laws, integrator, encoder, stick-slip.

Pure Python, no rclpy.  Expected values come from the physics (thesis Eq. 4.9 and the
rig data), never from the code under test.  The sub-models (amplifier, payload, frame,
bearings, air supply, faults) and the sub-step convergence have test_plant_*.py files
of their own.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import brentq

from tpsys_host.rigs import load_rig, rig_file
from ywagon_plant.config import PlantConfig
from ywagon_plant.forces import (
    HarmonicSeries,
    MotorForce,
    cogging,
    friction_coefficients,
    sliding_friction,
    sliding_law,
)
from ywagon_plant.plant_model import LatchedInputs, WagonPlant

KF = 38.3  # N/A
I_CONTINUOUS = 7.9  # A
I_PEAK = 25.0  # A
F_PEAK = 738.0  # N
RESOLUTION = 0.5e-6  # m per count
EC = 0.06  # m
PERIOD = 420e-6  # s

NO_COGGING = {'cogging_amplitudes': (), 'cogging_harmonics': (), 'cogging_phases': ()}
NO_CABLE_CHAIN = {
    'cable_chain_forces_positive': (),
    'cable_chain_positions_positive': (),
    'cable_chain_forces_negative': (),
    'cable_chain_positions_negative': (),
}
NO_FRICTION = {
    'friction_model': 'smooth',
    'friction_coulomb_positive': 0.0,
    'friction_coulomb_negative': 0.0,
    'friction_viscous_positive': 0.0,
    'friction_viscous_negative': 0.0,
    **NO_CABLE_CHAIN,
}
MOTOR = {
    'force_constant': KF,
    'continuous_current': I_CONTINUOUS,
    'peak_current': I_PEAK,
    'peak_force': F_PEAK,
}

#: Air rig motor and mass, no friction, no cogging.
FRICTIONLESS = replace(
    PlantConfig(),
    mass=30.0,
    sample_period=PERIOD,
    encoder_resolution=RESOLUTION,
    **MOTOR,
    **NO_COGGING,
    **NO_FRICTION,
)
#: Air rig friction (Eq. 4.13) without cogging.
AIR_FRICTION = {
    'friction_model': 'smooth',
    'friction_coulomb_positive': 7.39,
    'friction_coulomb_negative': 9.74,
    'friction_viscous_positive': 2.56,
    'friction_viscous_negative': 4.54,
    'friction_smoothing_velocity': 0.005,
}
AIR_NO_COGGING = replace(FRICTIONLESS, **AIR_FRICTION)
#: Ball rig (Sec. 4.3.1) without cogging.
BALL = replace(
    FRICTIONLESS,
    mass=40.0,
    friction_model='stick_slip',
    friction_breakaway=40.0,
    friction_coulomb_positive=27.92,
    friction_coulomb_negative=26.34,
    friction_viscous_positive=10.91,
    friction_viscous_negative=9.87,
    friction_stribeck_velocity=0.01,
    friction_stick_velocity=1e-5,
)


def run(plant: WagonPlant, current: float, periods: int) -> list:
    """Apply a constant current for a number of periods; return the samples."""
    return [plant.update(current) for _ in range(periods)]


# --- integrator --------------------------------------------------------------------------


def test_constant_current_gives_exact_constant_acceleration():
    """Without friction and cogging RK4 reproduces x0 + a t^2/2 and a t exactly."""
    current = 5.0
    acceleration = KF * current / 30.0
    x0 = FRICTIONLESS.initial_position
    plant = WagonPlant(FRICTIONLESS)
    for n in range(1, 201):
        sample = plant.update(current)
        t = n * PERIOD
        assert sample.step == n
        assert sample.position == pytest.approx(x0 + 0.5 * acceleration * t * t, abs=1e-12)
        assert sample.velocity == pytest.approx(acceleration * t, abs=1e-12)
        assert sample.acceleration == pytest.approx(acceleration, rel=1e-9)
        assert sample.motor_force == pytest.approx(KF * current, rel=1e-12)


def _viscous_errors(substeps: int) -> tuple[float, float]:
    """Velocity and position error after one period of m v' = F - D v against exp."""
    mass, viscous, current = 1.0, 1000.0, 2.0
    config = replace(
        FRICTIONLESS,
        mass=mass,
        substeps=substeps,
        friction_viscous_positive=viscous,
        friction_viscous_negative=viscous,
    )
    sample = WagonPlant(config).update(current)
    force, rate = KF * current, viscous / mass
    decay = 1.0 - math.exp(-rate * PERIOD)
    v_exact = force / viscous * decay
    x_exact = config.initial_position + force / viscous * (PERIOD - decay / rate)
    return sample.velocity - v_exact, sample.position - x_exact


def test_viscous_step_matches_exponential_solution():
    """One period of m v' = F - D v at the default sub-steps is close to the exact solution."""
    v_error, x_error = _viscous_errors(PlantConfig().substeps)
    v_final = KF * 2.0 / 1000.0 * (1.0 - math.exp(-1000.0 * PERIOD))
    assert abs(v_error) < 1e-7 * v_final
    assert abs(x_error) < 1e-12


def test_runge_kutta_converges_with_order_four():
    """Doubling the sub-steps cuts the one-period error by about 16 (4th order)."""
    errors = [_viscous_errors(n) for n in (2, 4, 8)]
    for (v_coarse, x_coarse), (v_fine, x_fine) in zip(errors, errors[1:]):
        assert 14.0 < v_coarse / v_fine < 18.0
        assert 14.0 < x_coarse / x_fine < 18.0


def test_sample_fields_satisfy_force_balance():
    """m * acceleration ~ motor - friction - cogging for the air rig in motion."""
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(5):
        config = replace(PlantConfig(), initial_position=float(rng.uniform(0.1, 0.5)))
        plant = WagonPlant(config)
        base = float(rng.choice([-1.0, 1.0]) * rng.uniform(2.0, 4.0))
        run(plant, base, 50)
        for _ in range(40):
            sample = plant.update(base + float(rng.uniform(-0.5, 0.5)))
            residual = config.mass * sample.acceleration - (
                sample.motor_force - sample.friction_force - sample.cogging_force
            )
            worst = max(worst, abs(residual))
            # friction opposes the motion (Eq. 4.9 sign convention)
            assert sample.friction_force * sample.velocity > 0.0
    assert worst < 0.25


# --- motor -------------------------------------------------------------------------------


def test_motor_force_at_knee_and_peak():
    """Kf * i up to the continuous current; 738 N at the 25 A peak."""
    motor = MotorForce(replace(PlantConfig(), **MOTOR))
    assert motor.force(I_CONTINUOUS) == pytest.approx(KF * I_CONTINUOUS, rel=1e-12)
    assert motor.force(I_PEAK) == pytest.approx(F_PEAK, rel=1e-12)
    assert motor.force(I_PEAK) / I_PEAK == pytest.approx(29.52, abs=0.01)  # 77 % of Kf
    for current in np.linspace(0.0, I_CONTINUOUS, 9):
        assert motor.force(float(current)) == pytest.approx(KF * current, rel=1e-12, abs=1e-12)


def test_force_constant_falls_off_smoothly_above_the_knee():
    """Above 7.9 A: F = Kf i - b (i - 7.9)^2 through (25 A, 738 N); slope continuous, positive."""
    motor = MotorForce(replace(PlantConfig(), **MOTOR))
    fall_off = (KF * I_PEAK - F_PEAK) / (I_PEAK - I_CONTINUOUS) ** 2
    for current in np.linspace(I_CONTINUOUS, I_PEAK, 13):
        expected = KF * current - fall_off * (current - I_CONTINUOUS) ** 2
        assert motor.force(float(current)) == pytest.approx(expected, rel=1e-12)
    step = 1e-6
    slope_below = (motor.force(I_CONTINUOUS) - motor.force(I_CONTINUOUS - step)) / step
    slope_above = (motor.force(I_CONTINUOUS + step) - motor.force(I_CONTINUOUS)) / step
    assert slope_below == pytest.approx(KF, rel=1e-6)
    assert slope_above == pytest.approx(KF, rel=1e-4)  # no kink at the knee
    ratios = [motor.force(float(i)) / i for i in np.linspace(I_CONTINUOUS, I_PEAK, 50)]
    assert all(b < a for a, b in zip(ratios, ratios[1:]))  # the force constant falls
    forces = [motor.force(float(i)) for i in np.linspace(I_CONTINUOUS, I_PEAK, 50)]
    assert all(b > a for a, b in zip(forces, forces[1:]))  # the force still rises


@pytest.mark.parametrize('current', [0.3, 5.0, 7.9, 10.0, 16.45, 25.0])
def test_motor_force_is_odd(current):
    """F(-i) == -F(i)."""
    motor = MotorForce(replace(PlantConfig(), **MOTOR))
    assert motor.force(-current) == -motor.force(current)
    assert motor.force(current) > 0.0


@pytest.mark.parametrize('sign', [1.0, -1.0])
def test_current_is_clipped_at_peak(sign):
    """A 100 A reference drives the 25 A peak current and gives the 738 N peak force."""
    sample = WagonPlant(FRICTIONLESS).update(sign * 100.0)
    assert sample.current == sign * I_PEAK
    assert sample.motor_force == pytest.approx(sign * F_PEAK, rel=1e-12)
    assert sample.acceleration == pytest.approx(sign * F_PEAK / 30.0, rel=1e-9)


def test_amplifier_disabled_gives_no_force():
    """amplifier_enable=False: zero current, zero force, the wagon stays at rest."""
    plant = WagonPlant(FRICTIONLESS)
    for _ in range(10):
        sample = plant.update(10.0, amplifier_enable=False)
        assert sample.current == 0.0
        assert sample.motor_force == 0.0
        assert sample.velocity == 0.0
        assert sample.position == FRICTIONLESS.initial_position


# --- encoder -----------------------------------------------------------------------------


@given(
    count=st.integers(min_value=-19_999, max_value=2_619_998),
    fraction=st.floats(min_value=0.05, max_value=0.95),
)
def test_encoder_counts_whole_half_micrometres(count, fraction):
    """A wagon at (k + f) * 0.5 um reads k counts (floor, also for negative positions)."""
    position = (count + fraction) * RESOLUTION
    plant = WagonPlant(replace(FRICTIONLESS, initial_position=position))
    assert plant.latch() == LatchedInputs(0, count, True, True, 0.0)


@pytest.mark.parametrize(
    'position, ticks',
    [
        (-0.25e-6, -1),
        (-1.25e-6, -3),
        (-0.75e-6, -2),
        (0.25e-6, 0),
        (1.25e-6, 2),
        (-0.005 - 0.25e-6, -10_001),
    ],
)
def test_encoder_floors_negative_positions(position, ticks):
    """Negative positions round down (floor), not toward zero."""
    plant = WagonPlant(replace(FRICTIONLESS, initial_position=position))
    assert plant.latch().ticks == ticks


def test_encoder_counts_consecutively_when_moving_slowly():
    """Coasting at ~0.14 count per period: every count appears, edges at multiples of 0.5 um."""
    x0 = 0.2 + 0.25 * RESOLUTION
    plant = WagonPlant(replace(FRICTIONLESS, initial_position=x0))
    velocity = 0.137 * RESOLUTION / PERIOD
    plant.update(velocity / PERIOD * 30.0 / KF)  # one period of push, then coast
    readings, positions = [], []
    for _ in range(300):
        sample = plant.update(0.0)
        reading = plant.latch()
        assert reading.step == sample.step == plant.step
        readings.append(reading.ticks)
        positions.append(sample.position)
    assert positions[-1] - positions[0] == pytest.approx(299 * velocity * PERIOD, rel=1e-6)
    steps = np.diff(readings)
    assert set(steps.tolist()) == {0, 1}
    assert readings == sorted(readings)
    assert set(readings) == set(range(readings[0], readings[-1] + 1))
    assert readings[-1] - readings[0] >= 40
    slack = 1e-16
    for k in range(1, len(readings)):
        if readings[k] != readings[k - 1]:
            edge = readings[k] * RESOLUTION
            assert positions[k - 1] < edge + slack
            assert positions[k] >= edge - slack


# --- stick-slip (ball bearings) ----------------------------------------------------------


@pytest.mark.parametrize('sign', [1.0, -1.0])
def test_stick_slip_below_breakaway_stays_stuck(sign):
    """35 N (< 40 N breakaway) leaves the wagon exactly at rest, held by static friction."""
    plant = WagonPlant(BALL)
    assert plant.truth().stuck
    for sample in run(plant, sign * 35.0 / KF, 300):
        assert sample.stuck
        assert sample.velocity == 0.0
        assert sample.position == BALL.initial_position
        assert sample.acceleration == 0.0
        assert sample.friction_force == pytest.approx(sign * 35.0, rel=1e-12)


@pytest.mark.parametrize('sign', [1.0, -1.0])
def test_stick_slip_above_breakaway_slips(sign):
    """45 N (> 40 N breakaway) breaks the wagon loose in the direction of the force."""
    plant = WagonPlant(BALL)
    samples = run(plant, sign * 45.0 / KF, 30)
    assert not any(sample.stuck for sample in samples)
    assert all(sign * sample.velocity > 0.0 for sample in samples)
    travel = [sign * (s.position - BALL.initial_position) for s in samples]
    assert travel == sorted(travel) and travel[-1] > 1e-6
    # just after breakaway the Stribeck friction is close to the breakaway force
    assert abs(samples[0].friction_force) == pytest.approx(40.0, abs=0.5)


def test_stick_slip_sticks_again_when_current_removed():
    """After a slip, zero current makes the wagon stop and stick within a few periods."""
    plant = WagonPlant(BALL)
    start = run(plant, 45.0 / KF, 50)[-1]
    # Friction is at least the 27.92 N Coulomb force: it stops within v0 / (27.92 / 40).
    stop_periods = start.velocity / (27.92 / 40.0) / PERIOD
    assert stop_periods < 20
    samples = run(plant, 0.0, 50)
    assert samples[-1].stuck
    assert samples[-1].velocity == 0.0


@pytest.mark.parametrize('holding_force', [25.0, -20.0])
def test_stick_slip_stops_and_holds_without_chattering(holding_force):
    """After a slip a force below Coulomb friction stops the wagon; it then stays exactly still."""
    plant = WagonPlant(BALL)
    run(plant, 45.0 / KF, 50)
    samples = run(plant, holding_force / KF, 100)
    stopped = next(k for k, s in enumerate(samples) if s.stuck)
    assert all(s.velocity > 0.0 for s in samples[:stopped])  # no reversal before stopping
    held = samples[stopped:] + run(plant, holding_force / KF, 500)
    rest = held[0].position
    for sample in held:
        assert sample.stuck
        assert sample.velocity == 0.0
        assert sample.position == rest
        assert sample.friction_force == pytest.approx(holding_force, rel=1e-12)


@pytest.mark.parametrize('sign', [1.0, -1.0])
def test_stick_slip_breakaway_on_a_force_ramp(sign):
    """A 0.05 N-per-period force ramp breaks loose at 40 N +- one increment."""
    increment = 0.05
    plant = WagonPlant(BALL)
    previous = plant.truth()
    for k in range(1, 2000):
        sample = plant.update(sign * k * increment / KF)
        if not sample.stuck:
            break
        previous = sample
    else:
        pytest.fail('never broke loose')
    assert previous.stuck and abs(previous.motor_force) <= 40.0
    assert 40.0 < abs(sample.motor_force) <= 40.0 + increment + 1e-9
    assert sign * sample.velocity > 0.0


# --- smooth friction (air bearings) ------------------------------------------------------


def test_smooth_friction_never_sticks():
    """The air rig (with cogging) never reports stuck, whatever the current."""
    plant = WagonPlant(PlantConfig())
    assert not plant.truth().stuck
    rng = np.random.default_rng(11)
    currents = np.repeat(rng.uniform(-1.0, 1.0, 20), 25)
    currents[::3] = 0.0
    for current in currents:
        assert not plant.update(float(current)).stuck


def test_smooth_friction_is_zero_at_standstill():
    """The smooth law gives no friction at v = 0 in either direction and never sticks."""
    law = sliding_law(friction_coefficients(AIR_NO_COGGING), 0.0, 0.0, 0.0)
    assert law.breakaway == 0.0
    assert sliding_friction(0.0, 1.0, law) == 0.0
    assert sliding_friction(0.0, -1.0, law) == 0.0
    assert WagonPlant(AIR_NO_COGGING).update(0.0).friction_force == 0.0


def test_smooth_friction_lets_a_tiny_force_creep():
    """0.05 N (far below the 7.39 N Coulomb level) still moves the air-bearing wagon."""
    plant = WagonPlant(AIR_NO_COGGING)
    samples = run(plant, 0.05 / KF, 600)
    positions = [s.position for s in samples]
    assert all(b > a for a, b in zip(positions, positions[1:]))
    # creep speed: F = C tanh(v / v_s) + D v
    expected = brentq(lambda v: 7.39 * math.tanh(v / 0.005) + 2.56 * v - 0.05, 0.0, 1.0)
    assert samples[-1].velocity == pytest.approx(expected, rel=1e-3)
    assert not any(s.stuck for s in samples)


@pytest.mark.parametrize('force', [5.0, 9.0, -5.0, -8.0, -11.0])
def test_smooth_friction_steady_state_velocity(force):
    """Steady speed under F solves F = C_dir tanh(v / v_s) + D_dir v, per direction."""
    if force > 0:
        c, d, bracket, x0 = 7.39, 2.56, (0.0, 10.0), 0.2
    else:
        c, d, bracket, x0 = 9.74, 4.54, (-10.0, 0.0), 1.0
    expected = brentq(lambda v: c * math.tanh(v / 0.005) + d * v - force, *bracket)
    plant = WagonPlant(replace(AIR_NO_COGGING, mass=0.1, initial_position=x0))
    samples = run(plant, force / KF, 2000)
    assert samples[-1].velocity == pytest.approx(expected, rel=1e-6)
    assert samples[-1].friction_force == pytest.approx(force, rel=1e-6)
    assert not any(s.stuck for s in samples)


# --- cogging -----------------------------------------------------------------------------


@pytest.fixture(scope='module')
def rig_plants():
    """The plant configurations of the installed air and ball rig files."""
    return {name: load_rig(rig_file(name)).plant for name in ('air_y', 'ball_y')}


def _harmonic(series: HarmonicSeries, n: int, samples: int = 240) -> tuple[float, float]:
    """Amplitude and phase of the n-th harmonic, A sin(2 pi n x / Ec + phi)."""
    x = np.arange(samples) * EC / samples
    force = np.array([series.value(float(p)) for p in x])
    theta = 2.0 * math.pi * n * x / EC
    b_sin = 2.0 / samples * float(np.sum(force * np.sin(theta)))  # A cos(phi)
    b_cos = 2.0 / samples * float(np.sum(force * np.cos(theta)))  # A sin(phi)
    return math.hypot(b_sin, b_cos), math.atan2(b_cos, b_sin)


@given(x=st.floats(min_value=-2.0, max_value=2.0))
def test_cogging_is_periodic_in_the_electrical_cycle(x):
    """F_cog(x) == F_cog(x + Ec) for both rigs' cogging laws."""
    for config in (
        PlantConfig(),
        replace(
            PlantConfig(),
            cogging_amplitudes=(10.0,),
            cogging_harmonics=(1.0,),
            cogging_phases=(0.5,),
        ),
    ):
        series = cogging(config)
        assert series.value(x) == pytest.approx(series.value(x + EC), abs=1e-9)


def test_cogging_is_not_periodic_in_half_a_cycle():
    """The air rig's fundamental makes F_cog(x) differ from F_cog(x + Ec / 2)."""
    series = cogging(PlantConfig())
    assert abs(series.value(0.0) - series.value(EC / 2)) > 1.0


def test_air_rig_cogging_harmonics(rig_plants):
    """Air rig: 5 N at phase 1.8 (1st) and a true 2nd harmonic of 6 N at phase 2.0."""
    series = cogging(rig_plants['air_y'])
    amplitude, phase = _harmonic(series, 2)
    assert amplitude == pytest.approx(6.0, abs=1e-9)
    assert phase == pytest.approx(2.0, abs=1e-9)
    amplitude, phase = _harmonic(series, 1)
    assert amplitude == pytest.approx(5.0, abs=1e-9)
    assert phase == pytest.approx(1.8, abs=1e-9)
    assert _harmonic(series, 3)[0] < 1e-9


def test_ball_rig_cogging_harmonic(rig_plants):
    """Ball rig: a single 10 N fundamental at phase 0.5, no 2nd harmonic."""
    series = cogging(rig_plants['ball_y'])
    amplitude, phase = _harmonic(series, 1)
    assert amplitude == pytest.approx(10.0, abs=1e-9)
    assert phase == pytest.approx(0.5, abs=1e-9)
    assert _harmonic(series, 2)[0] < 1e-9


def test_cogging_force_pushes_against_its_sign():
    """Eq. 4.9 sign: with friction off, cogging alone accelerates the wagon by -F_cog / m."""
    x0 = 0.2
    f_cog = 10.0 * math.sin(2.0 * math.pi * x0 / EC + 0.5)
    assert abs(f_cog) > 1.0
    config = replace(
        FRICTIONLESS,
        mass=40.0,
        initial_position=x0,
        cogging_amplitudes=(10.0,),
        cogging_harmonics=(1.0,),
        cogging_phases=(0.5,),
    )
    plant = WagonPlant(config)
    assert plant.truth().cogging_force == pytest.approx(f_cog, rel=1e-12)
    sample = plant.update(0.0)
    assert sample.velocity == pytest.approx(-f_cog / 40.0 * PERIOD, rel=1e-3)


# --- end stops ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    'config', [AIR_NO_COGGING, PlantConfig(), BALL], ids=['air_no_cogging', 'air', 'ball']
)
def test_lower_end_stop_is_inelastic(config):
    """Driven into the lower stop the wagon rests at end_stop_min with v >= 0."""
    plant = WagonPlant(replace(config, initial_position=0.0))
    samples = run(plant, -10.0, 300)
    hit = next(k for k, s in enumerate(samples) if s.position <= config.end_stop_min)
    for sample in samples[hit:]:
        assert sample.position == config.end_stop_min
        assert sample.velocity >= 0.0


def test_upper_end_stop_is_inelastic():
    """Driven into the upper stop the wagon rests at end_stop_max with v <= 0."""
    config = replace(AIR_NO_COGGING, initial_position=1.3)
    samples = run(WagonPlant(config), 10.0, 300)
    hit = next(k for k, s in enumerate(samples) if s.position >= config.end_stop_max)
    for sample in samples[hit:]:
        assert sample.position == config.end_stop_max
        assert sample.velocity <= 0.0


# --- determinism -------------------------------------------------------------------------


@pytest.mark.parametrize('rig', ['air_y', 'ball_y'])
def test_same_commands_give_identical_samples(rig, rig_plants):
    """Two plants fed the same current sequence produce identical PlantSample sequences."""
    config = rig_plants[rig]
    rng = np.random.default_rng(5)
    currents = np.repeat(rng.uniform(-2.0, 2.0, 40), 10).tolist()
    first, second = WagonPlant(config), WagonPlant(config)
    samples_a = [first.update(i) for i in currents]
    samples_b = [second.update(i) for i in currents]
    assert samples_a == samples_b
    positions = [s.position for s in samples_a]
    assert max(positions) - min(positions) > 1e-5  # the sequence actually moves the wagon
    perturbed = list(currents)
    perturbed[200] += 1e-3
    third = WagonPlant(config)
    samples_c = [third.update(i) for i in perturbed]
    assert samples_c[:200] == samples_a[:200]
    assert samples_c[200:] != samples_a[200:]
