"""The seed's comparisons of estimators, feedforward and sample period, on the emulated rig.

The servo core (ServoController) closes the loop with the plant core
(ywagon_plant.plant_model.WagonPlant) in this process, no ROS.  Each test reruns one of
the thesis's comparisons by changing servo parameters only, and asserts the seed's
qualitative effect with a margin; the figures measured when the tests were written are
in each docstring.  Error sources the seed names but the plant does not model by default
are emulated in the harness: an external disturbance force (a current added before
plant.update) and the CMOT's computation and output delay (the current applied a
number of periods late).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tpsys_host.rigs import load_rig, rig_file
from ywagon_plant.config import PlantConfig
from ywagon_plant.plant_model import WagonPlant
from ywagon_servo.config import ServoConfig
from ywagon_servo.estimators import make_estimator
from ywagon_servo.servo_core import MotionState, MoveRequest, Profile, ServoController

H = 420e-6
START = 0.2  # m, where the wagon rests at step 0
#: The air-bearing physics and the seed's first controller: the configs' defaults (air_y.yaml
#: adds a one-period output delay, the dual observer and cogging feedforward; the tests
#: choose the estimator, the feedforward and the delay themselves).
AIR_PLANT = PlantConfig(initial_position=START)
AIR_SERVO = ServoConfig()
#: The ball-bearing rig, thesis Sec. 4.3.1 and 6, as the rig file ball_y gives it.
BALL = load_rig(rig_file('ball_y'))
BALL_PLANT = dataclasses.replace(BALL.plant, initial_position=START)
BALL_SERVO = BALL.servo


@dataclasses.dataclass
class Run:
    """Per-period signals of a closed-loop run (arrays, SI units)."""

    period: float
    reference_position: np.ndarray
    reference_velocity: np.ndarray
    reference_acceleration: np.ndarray
    measured_position: np.ndarray
    estimated_velocity: np.ndarray
    estimated_disturbance: np.ndarray
    current: np.ndarray
    state: np.ndarray
    true_position: np.ndarray
    true_velocity: np.ndarray

    def window(self, first: float) -> slice:
        """The periods from a time (s) on."""
        return slice(round(first / self.period), None)


def closed_loop(
    plant_config: PlantConfig,
    servo_config: ServoConfig,
    duration: float,
    command: MoveRequest | None = None,
    disturbance_current: float = 0.0,
    delay_periods: int = 0,
) -> Run:
    """Run the loop for duration (s); the command is submitted after step 0.

    disturbance_current (A) is added to the motor current from 0.1 s on: an external
    force of Kf times it.  delay_periods: the current computed at step k is applied from
    step k + delay_periods (computation and output delay).
    """
    h = servo_config.sample_period
    plant_config = dataclasses.replace(plant_config, sample_period=h)
    plant, servo = WagonPlant(plant_config), ServoController(servo_config)
    pending = [0.0] * delay_periods
    columns: dict[str, list] = {
        name: []
        for name in (
            'reference_position',
            'reference_velocity',
            'reference_acceleration',
            'measured_position',
            'estimated_velocity',
            'estimated_disturbance',
            'current',
            'state',
            'true_position',
            'true_velocity',
        )
    }
    for k in range(round(duration / h)):
        reading = plant.latch()
        truth = plant.truth()
        cycle = servo.update(k, reading.ticks, reading.signal_ok)
        if k == 0 and command is not None:
            assert servo.submit(command).accepted
        for name in columns:
            if name == 'current':
                columns[name].append(cycle.current_command)
            elif name.startswith('true_'):
                columns[name].append(getattr(truth, name[5:]))
            else:
                columns[name].append(float(getattr(cycle, name)))
        current = cycle.current_command
        if delay_periods:
            pending.append(current)
            current = pending.pop(0)
        if k * h >= 0.1:
            current += disturbance_current
        plant.update(current, cycle.amplifier_enable)
    return Run(**{name: np.array(values) for name, values in columns.items()}, period=h)


def step(
    servo_config: ServoConfig,
    distance: float,
    delay_periods: int = 0,
    plant_config: PlantConfig = AIR_PLANT,
) -> tuple[float, float, Run]:
    """Undershoot and overshoot (um) after the reference of a step ends (Sec. 6.1)."""
    run = closed_loop(
        plant_config,
        servo_config,
        0.45,
        MoveRequest(
            1,
            int(Profile.POINT_TO_POINT),
            START + distance,
            start_step=round(0.02 / servo_config.sample_period),
        ),
        delay_periods=delay_periods,
    )
    ended = np.flatnonzero(
        (run.state != int(MotionState.MOVING))
        & (np.arange(run.state.size) > round(0.02 / run.period))
    )[0]
    after = math.copysign(1.0, distance) * (run.measured_position[ended:] - START - distance)
    return max(0.0, -after.min()) * 1e6, max(0.0, after.max()) * 1e6, run


def cruise(run: Run, velocity: float, skip: float = 0.1) -> np.ndarray:
    """Indices where the reference cruises at velocity, after skip (s) of cruising."""
    indices = np.flatnonzero(
        (run.reference_acceleration == 0.0) & (np.abs(run.reference_velocity - velocity) < 1e-9)
    )
    return indices[round(skip / run.period) :]


def rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(values))))


# ----------------------------------------------------------------------------- Figs. 5.2, 5.3
def test_raw_velocity_removes_the_observer_undershoot():
    """Figs. 5.2/5.3: with a model error (Kf believed sqrt 2 too high: a motor weaker than
    the servo assumes, as the as-built air rig's at its raised flying height) the
    observer's velocity lags at the stop and the wagon undershoots; the raw
    differentiated velocity removes it, at the price of a noisy current.
    Measured: 10 mm step, undershoot 29.5 um (luenberger) vs 4.5 um (raw_difference);
    current spread at standstill 0.016 A vs 0.098 A."""
    wrong_kf = dataclasses.replace(AIR_SERVO, force_constant=38.3 * math.sqrt(2.0))
    under_observer, _, observer_run = step(wrong_kf, 0.01)
    under_raw, _, raw_run = step(
        dataclasses.replace(wrong_kf, velocity_estimator='raw_difference'), 0.01
    )
    assert under_observer > 20.0
    assert under_raw < under_observer / 3.0
    standstill = observer_run.window(0.35)
    assert np.std(raw_run.current[standstill]) > 3.0 * np.std(observer_run.current[standstill])


def test_filtered_velocity_settles_without_the_undershoot_and_quieter_than_raw():
    """Sec. 5.6.1 / Fig. 5.4: the speed-dependent window keeps the raw velocity's step
    response with a quieter current.  Measured (wrong Kf as above): undershoot 4.5 um,
    current spread at standstill 0.048 A vs 0.098 A raw."""
    wrong_kf = dataclasses.replace(AIR_SERVO, force_constant=38.3 * math.sqrt(2.0))
    under_observer, _, _ = step(wrong_kf, 0.01)
    under, over, run = step(
        dataclasses.replace(wrong_kf, velocity_estimator='filtered_difference'), 0.01
    )
    _, _, raw_run = step(dataclasses.replace(wrong_kf, velocity_estimator='raw_difference'), 0.01)
    assert under < under_observer / 3.0 and over < 10.0
    standstill = run.window(0.35)
    assert np.std(run.current[standstill]) < 0.7 * np.std(raw_run.current[standstill])


# ----------------------------------------------------------------------------- Fig. 5.6
def test_dual_observer_removes_the_velocity_bias_of_a_wrong_friction():
    """Fig. 5.6: ball rig, static friction set too high in the servo (40 N, the breakaway
    value, for 27.9/26.3 N), constant 0.3 m/s.  The state observer's velocity is biased,
    the dual observer's is not, and it estimates the excess as a -12 N disturbance.
    Measured: bias -1.01 vs +0.01 mm/s; RMS position error 0.65 vs 0.35 um (thesis: 0.59
    vs 0.47 um)."""
    too_high = dataclasses.replace(
        BALL_SERVO, friction_coulomb_positive=40.0, friction_coulomb_negative=40.0
    )
    command = MoveRequest(1, int(Profile.CONSTANT_VELOCITY), 0.8, cruise_velocity=0.3)
    results = {}
    for estimator in ('luenberger', 'dual_observer'):
        run = closed_loop(
            BALL_PLANT, dataclasses.replace(too_high, velocity_estimator=estimator), 2.2, command
        )
        steady = cruise(run, 0.3)
        assert steady.size * H > 1.5
        results[estimator] = (
            np.mean(run.estimated_velocity[steady] - run.true_velocity[steady]),
            rms(run.reference_position[steady] - run.measured_position[steady]),
            np.mean(run.estimated_disturbance[steady]),
        )
    bias_state, error_state, _ = results['luenberger']
    bias_dual, error_dual, disturbance = results['dual_observer']
    assert bias_state < -0.5e-3
    assert abs(bias_dual) < 0.1 * abs(bias_state)
    assert error_dual < 0.8 * error_state
    assert disturbance == pytest.approx(27.92 - 40.0, abs=1.0)


# ----------------------------------------------------------------------------- Table 5.2
def test_cogging_feedforward_lowers_the_tracking_error_at_half_a_metre_per_second():
    """Table 5.2: air rig at 0.5 m/s, cogging feedforward with the thesis's belief (Eq.
    5.5: 2 and 4 N against the plant's 5 and 6 N).  Measured RMS / peak position error
    1.94 / 3.5 um without, 0.79 / 1.5 um with (thesis 2.2 / 5 and 1.4 / 2 um)."""
    command = MoveRequest(1, int(Profile.CONSTANT_VELOCITY), 1.25, cruise_velocity=0.5)
    errors = {}
    for cogging in (False, True):
        run = closed_loop(
            AIR_PLANT, dataclasses.replace(AIR_SERVO, feedforward_cogging=cogging), 2.7, command
        )
        steady = cruise(run, 0.5)
        assert steady.size * H > 1.5
        error = run.reference_position[steady] - run.measured_position[steady]
        errors[cogging] = rms(error), np.max(np.abs(error))
    assert errors[True][0] < 0.6 * errors[False][0]
    assert errors[True][1] < errors[False][1]


# ----------------------------------------------------------------------------- Table 5.4
def test_integral_observer_lowers_the_standstill_error():
    """Table 5.4: standstill on the air rig with an external force (5 N from 0.1 s on).
    Measured RMS position error 0.33 um (luenberger) vs 0.07 um (integral_observer);
    thesis 0.69 vs 0.37 um."""
    errors = {}
    for estimator in ('luenberger', 'integral_observer'):
        run = closed_loop(
            AIR_PLANT,
            dataclasses.replace(AIR_SERVO, velocity_estimator=estimator),
            1.6,
            disturbance_current=5.0 / 38.3,
        )
        still = run.window(0.2)
        errors[estimator] = rms(run.reference_position[still] - run.measured_position[still])
    assert errors['integral_observer'] < 0.6 * errors['luenberger']


# ----------------------------------------------------------------------------- Sec. 8.2
@pytest.mark.parametrize('distance', [0.01, 0.001])
def test_halving_the_sample_period_lowers_the_overshoot(distance):
    """Sec. 8.2: halving h (same continuous poles, gains recomputed) cut the overshoot.
    With a computation and output delay of two periods, the largest deviation from the
    target after the reference ends, measured: 10 mm 5.0 -> 2.5 um, 1 mm 13.0 -> 4.5 um."""
    deviation = {}
    for period in (420e-6, 210e-6):
        config = dataclasses.replace(AIR_SERVO, sample_period=period)
        under, over, _ = step(config, distance, delay_periods=2)
        deviation[period] = max(under, over)
    assert deviation[420e-6] >= 4.0
    assert deviation[210e-6] <= 0.6 * deviation[420e-6]


# ----------------------------------------------------------------------------- convergence
@pytest.mark.parametrize('estimator', ['luenberger', 'dual_observer', 'integral_observer'])
def test_model_based_estimators_converge_on_the_rig(estimator):
    """Open loop on the air rig (a known current, friction and cogging unmodelled), from
    a start 1 mm and 50 mm/s wrong: every model-based estimator converges; the dual and
    integral observers also remove the bias the unmodelled friction gives the state
    observer, and report it as a force.  Measured velocity error RMS / mean after 0.2 s:
    1.06 / 0.86 mm/s (luenberger), 0.42 / 0.02 (dual), 0.44 / 0.02 (integral)."""
    config = dataclasses.replace(AIR_SERVO, velocity_estimator=estimator)
    plant = WagonPlant(AIR_PLANT)
    observer = make_estimator(config)
    observer.reset(START + 1e-3, 0.05)
    errors, forces, friction = [], [], []
    for k in range(round(1.0 / H)):
        y = plant.latch().ticks * config.encoder_resolution
        truth = plant.truth()
        estimate = observer.estimate(y)
        errors.append((estimate.position - truth.position, estimate.velocity - truth.velocity))
        forces.append(estimate.disturbance)
        friction.append(truth.friction_force + truth.cogging_force)
        current = 3.0 * math.sin(2 * math.pi * 3.0 * k * H) + 0.3
        observer.advance(y, current)
        plant.update(current)
    errors = np.array(errors)
    settled = slice(round(0.2 / H), None)
    assert abs(errors[0, 1]) == pytest.approx(0.05, rel=0.01)
    assert rms(errors[settled, 0]) < 1.5e-6
    assert rms(errors[settled, 1]) < 1.5e-3
    bias = abs(np.mean(errors[settled, 1]))
    if estimator == 'luenberger':
        assert bias > 0.5e-3
    else:
        assert bias < 0.1e-3
        assert np.mean(forces[settled]) == pytest.approx(np.mean(friction[settled]), abs=0.5)


# ----------------------------------------------------------------------------- profiles
def test_cat_ear_keeps_the_wagon_within_the_camera_tolerance():
    """Sec. 2.5.1 req. 3c on an X-axis-like rig (20 kg, 4.5 m/s, 35 m/s^2): the true
    velocity stays within 1.8 +- 0.1 m/s over the window.  Measured: within 7.4 mm/s, RMS
    2.2 mm/s (Table 6.1, air rig at a constant 1.8 m/s: 6 and 1.4 mm/s)."""
    plant = dataclasses.replace(AIR_PLANT, mass=20.0, initial_position=0.1)
    servo = dataclasses.replace(
        AIR_SERVO, mass=20.0, max_velocity=4.5, max_acceleration=35.0, max_jerk=35.0 / 0.015
    )
    run = closed_loop(
        plant,
        servo,
        0.8,
        MoveRequest(
            1, int(Profile.CAT_EAR), 1.2, cruise_velocity=1.8, window_start=0.5, window_end=0.7
        ),
    )
    over_camera = (run.true_position >= 0.5) & (run.true_position <= 0.7)
    assert over_camera.sum() * H > 0.1
    assert np.max(np.abs(run.true_velocity[over_camera] - 1.8)) < 0.1
    assert np.max(run.true_velocity) > 3.5
    assert abs(run.measured_position[-1] - 1.2) < 2e-6


def test_constant_velocity_at_20_mm_per_s_on_the_rig():
    """Sec. 2.5.2: 20 mm/s, fewer than 17 encoder counts per period.  Measured on the air
    rig: true velocity error RMS 0.023 mm/s, mean 1e-4 mm/s; position error RMS 0.22 um."""
    run = closed_loop(
        AIR_PLANT,
        AIR_SERVO,
        2.8,
        MoveRequest(1, int(Profile.CONSTANT_VELOCITY), START + 0.05, cruise_velocity=0.02),
    )
    steady = cruise(run, 0.02)
    assert steady.size * H > 2.0
    velocity_error = run.true_velocity[steady] - 0.02
    assert abs(np.mean(velocity_error)) < 0.02e-3
    assert rms(velocity_error) < 0.2e-3
    assert rms(run.reference_position[steady] - run.measured_position[steady]) < 1e-6
