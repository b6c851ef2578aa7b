"""Tests of the servo control step (ywagon_servo.servo_core.ServoController), no rclpy.

The plant is a perfect double integrator simulated here: x and v advance exactly with
the ZOH current (plus an optional external force), and the encoder reports
floor(x / resolution).  Commands are accepted once the first control step has run (the
start position is the first encoder sample); ``running`` provides such a controller.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ywagon_common.parameters import ParameterError
from ywagon_servo import servo_core
from ywagon_servo.config import ServoConfig
from ywagon_servo.servo_core import (
    CommandResult,
    Fault,
    MotionState,
    MoveRequest,
    Profile,
    Reason,
    ServoController,
)

DEFAULT = ServoConfig()
NO_FRICTION = dataclasses.replace(DEFAULT, feedforward_friction=False)


class DoubleIntegrator:
    """m x'' = Kf i + F, advanced exactly over one period with i and F held constant."""

    def __init__(
        self,
        config: ServoConfig,
        position: float = 0.0,
        velocity: float = 0.0,
        mass: float | None = None,
        force_constant: float | None = None,
    ) -> None:
        self.h = config.sample_period
        self.mass = config.mass if mass is None else mass
        self.kf = config.force_constant if force_constant is None else force_constant
        self.resolution = config.encoder_resolution
        self.x, self.v = position, velocity

    def ticks(self) -> int:
        return math.floor(self.x / self.resolution)

    def step(self, current: float, force: float = 0.0) -> None:
        acc = (self.kf * current + force) / self.mass
        self.x += self.h * self.v + 0.5 * self.h * self.h * acc
        self.v += self.h * acc


def run(controller, plant, steps, first=0, force=0.0, on_step=None, air_pressure=None):
    """Close the loop for `steps` periods; returns the list of ServoCycle."""
    cycles = []
    for k in range(first, first + steps):
        if on_step is not None:
            on_step(k)
        cycle = controller.update(k, plant.ticks(), True, air_pressure)
        cycles.append(cycle)
        plant.step(cycle.current_command if cycle.amplifier_enable else 0.0, force)
    return cycles


def running(config=DEFAULT, position=0.0):
    """A controller that has run its first step (step 0) on a plant at position."""
    controller = ServoController(config)
    plant = DoubleIntegrator(config, position=position)
    cycle = controller.update(0, plant.ticks())
    plant.step(cycle.current_command)
    return controller, plant


def move(target, move_id=1, profile=Profile.POINT_TO_POINT, **kw):
    return MoveRequest(move_id=move_id, profile=int(profile), target_position=target, **kw)


def dedup(states):
    return [s for i, s in enumerate(states) if i == 0 or s != states[i - 1]]


# ----------------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    'request_',
    [
        move(math.nan),
        move(0.5, max_velocity=math.inf),
        move(0.5, max_jerk=-math.inf),
        move(0.5, window_end=math.nan),
        move(0.5, profile=Profile.CONSTANT_VELOCITY, cruise_velocity=math.nan),
    ],
    ids=['nan-target', 'inf-velocity', 'minus-inf-jerk', 'nan-window', 'nan-cruise'],
)
def test_non_finite_rejected(request_):
    """Any NaN/inf field is REJECTED with NOT_FINITE."""
    response = ServoController(DEFAULT).submit(request_)
    assert response.result is CommandResult.REJECTED
    assert response.reason is Reason.NOT_FINITE
    assert not response.accepted
    assert response.move_id == 1


@pytest.mark.parametrize('target', [1.3000001, -1e-9, 5.0])
def test_out_of_travel_rejected_with_travel_in_message(target):
    """A target outside [travel_min, travel_max] is OUT_OF_TRAVEL; the message names the travel."""
    response = running()[0].submit(move(target))
    assert response.result is CommandResult.REJECTED
    assert response.reason is Reason.OUT_OF_TRAVEL
    assert '[0.0, 1.3] m' in response.message


def test_out_of_travel_uses_configured_travel():
    """The travel check and its message follow travel_min/travel_max of the config."""
    controller, _ = running(
        dataclasses.replace(DEFAULT, travel_min=0.1, travel_max=0.9), position=0.5
    )
    response = controller.submit(move(0.05))
    assert response.reason is Reason.OUT_OF_TRAVEL
    assert '[0.1, 0.9]' in response.message
    assert controller.submit(move(0.9)).accepted
    assert controller.submit(move(0.1, move_id=2)).accepted


@pytest.mark.parametrize('field', ['max_velocity', 'max_acceleration', 'max_jerk'])
def test_negative_limit_rejected(field):
    """A negative velocity/acceleration/jerk limit is INVALID_LIMIT."""
    response = running()[0].submit(move(0.5, **{field: -1.0}))
    assert response.result is CommandResult.REJECTED
    assert response.reason is Reason.INVALID_LIMIT
    assert 'positive' in response.message


@pytest.mark.parametrize('number', [4, 17, -1])
def test_unknown_profile_rejected(number):
    """A profile number outside the enum is UNKNOWN_PROFILE, naming the number."""
    response = ServoController(DEFAULT).submit(move(0.5, profile=number))
    assert response.result is CommandResult.REJECTED
    assert response.reason is Reason.UNKNOWN_PROFILE
    assert f'unknown profile {number}' in response.message


def test_command_before_the_first_step_is_not_ready():
    """Before the first encoder sample the start position is unknown: NOT_READY."""
    response = ServoController(DEFAULT).submit(move(0.5))
    assert (response.result, response.reason) == (CommandResult.REJECTED, Reason.NOT_READY)


def test_constant_velocity_checks():
    """CONSTANT_VELOCITY needs a positive cruise velocity and a distance long enough for it."""
    controller, _ = running()
    response = controller.submit(move(0.5, profile=Profile.CONSTANT_VELOCITY))
    assert (response.result, response.reason) == (CommandResult.REJECTED, Reason.INVALID_LIMIT)
    response = controller.submit(
        move(0.01, profile=Profile.CONSTANT_VELOCITY, cruise_velocity=1.5)
    )
    assert (response.result, response.reason) == (CommandResult.REJECTED, Reason.INFEASIBLE)
    response = controller.submit(move(1.0, profile=Profile.CONSTANT_VELOCITY, cruise_velocity=1.5))
    assert response.accepted and response.reason is Reason.NONE


@pytest.mark.parametrize(
    'field, value, text',
    [
        ('max_velocity', 5.0, 'velocity 5 -> 2'),
        ('max_acceleration', 50.0, 'acceleration 50 -> 10'),
        ('max_jerk', 1e7, 'jerk 1e+07 -> 666.667'),
    ],
)
def test_limits_above_rig_maximum_are_capped(field, value, text):
    """Limits above the rig maximum: ACCEPTED with LIMIT_CAPPED, the message names the limit."""
    response = running()[0].submit(move(0.5, **{field: value}))
    assert response.result is CommandResult.ACCEPTED
    assert response.reason is Reason.LIMIT_CAPPED
    assert 'capped at the rig maximum' in response.message
    assert text in response.message


def test_capped_move_respects_rig_limits():
    """A move asking 5 m/s and 50 m/s^2 runs at exactly the rig's 2 m/s and 10 m/s^2."""
    controller, plant = running(NO_FRICTION)
    assert (
        controller.submit(move(0.6, max_velocity=5.0, max_acceleration=50.0)).reason
        is Reason.LIMIT_CAPPED
    )
    cycles = run(controller, plant, 1200, first=1)
    v = np.array([c.reference_velocity for c in cycles])
    a = np.array([c.reference_acceleration for c in cycles])
    assert np.max(np.abs(v)) == pytest.approx(2.0, rel=1e-12)
    assert np.max(np.abs(a)) == pytest.approx(10.0, rel=1e-12)
    assert np.max(np.abs(v)) <= 2.0 * (1 + 1e-12)


def test_rejected_commands_change_nothing():
    """Rejected commands at any time leave every update() output identical to a clean run."""
    clean, dirty = ServoController(NO_FRICTION), ServoController(NO_FRICTION)
    bad = [
        move(math.nan, move_id=90),
        move(2.0, move_id=91),
        move(0.3, move_id=92, max_acceleration=-2.0),
        move(0.3, move_id=93, profile=9),
        move(0.3, move_id=94, profile=Profile.CAT_EAR),  # no cruise velocity
        move(
            0.3,
            move_id=95,
            profile=Profile.CAT_EAR,
            cruise_velocity=1.0,
            window_start=0.01,
            window_end=0.02,
        ),  # no room to speed up
        move(
            0.3,
            move_id=96,
            profile=Profile.CAT_EAR,
            cruise_velocity=1.0,
            window_start=0.2,
            window_end=1.4,
        ),  # window outside travel
        move(0.0201, move_id=97, profile=Profile.CONSTANT_VELOCITY, cruise_velocity=2.0),
        move(0.3, move_id=98, profile=Profile.CONSTANT_VELOCITY),
    ]
    plant = DoubleIntegrator(NO_FRICTION, position=0.0)
    rejected = 0
    for k in range(900):
        ticks = plant.ticks()
        if k in (5, 60, 400):  # moving, moving, settled
            for request in bad:
                response = dirty.submit(request, current_step=k - 1)
                assert response.result is CommandResult.REJECTED, request
                rejected += 1
        a, b = clean.update(k, ticks), dirty.update(k, ticks)
        assert a == b, k
        if k == 0:
            for c in (clean, dirty):
                assert c.submit(move(0.02, move_id=1)).accepted
        plant.step(a.current_command)
    assert rejected == 3 * len(bad)
    assert a.state is MotionState.STANDSTILL and a.reference_position == 0.02


# ----------------------------------------------------------------------------- closed loop
def test_ten_millimetre_move_closed_loop():
    """A 10 mm move: reference ends exactly at target, MOVING -> SETTLING -> STANDSTILL."""
    controller, plant = running(NO_FRICTION)
    assert controller.submit(move(0.010, move_id=7)).accepted
    cycles = run(controller, plant, 700, first=1)
    states = [c.state for c in cycles]
    assert dedup(states) == [MotionState.MOVING, MotionState.SETTLING, MotionState.STANDSTILL]
    first_settling = states.index(MotionState.SETTLING)
    for c in cycles[first_settling:]:
        assert (
            c.reference_position,
            c.reference_velocity,
            c.reference_acceleration,
            c.reference_jerk,
        ) == (0.010, 0.0, 0.0, 0.0)
    last = cycles[-1]
    assert last.in_position and last.amplifier_enable and last.fault is Fault.NONE
    assert last.move_id == 7 and last.target_position == 0.010
    assert abs(plant.x - 0.010) <= NO_FRICTION.in_position_window
    # With exact acceleration feedforward the tracking error stays at encoder level.
    assert max(abs(c.position_error) for c in cycles) <= 2 * NO_FRICTION.encoder_resolution
    # in_position only after the window time of consecutive in-window samples.
    standstill = states.index(MotionState.STANDSTILL)
    assert all(c.in_position is False for c in cycles[: first_settling - 20])
    assert cycles[standstill].in_position


def test_long_move_tracks_closely_with_exact_model():
    """0.5 m at full limits, exact model, fine encoder: tracking error < 0.6 um, 5e-4 m/s."""
    # The residual error comes from the ZOH acceleration feedforward holding a_ref(k) over
    # a period in which the reference acceleration still changes by j h (~0.28 m/s^2).
    config = dataclasses.replace(NO_FRICTION, encoder_resolution=1e-12)
    controller, plant = running(config, position=0.1)
    assert controller.submit(move(0.6)).accepted
    cycles = run(controller, plant, 1500, first=1)
    assert max(abs(c.position_error) for c in cycles) < 0.6e-6
    assert max(abs(c.velocity_error) for c in cycles) < 5e-4
    assert not any(c.saturated for c in cycles)
    assert cycles[-1].state is MotionState.STANDSTILL
    assert max(c.reference_velocity for c in cycles) == pytest.approx(2.0, rel=1e-12)


def _offset_response(config, offset, steps=400):
    controller = ServoController(config)
    plant = DoubleIntegrator(config, position=0.2)
    hold = controller.update(0, plant.ticks()).measured_position
    plant.step(0.0)
    plant.x += offset  # the wagon is knocked away after step 0
    cycles = run(controller, plant, steps, first=1)
    return cycles, np.array([c.measured_position - hold for c in cycles])


def _mode_fit_residual(response, h, controller_hz, observer_hz):
    n = np.arange(len(response))
    z = np.exp(2.0 * np.pi * np.asarray(controller_hz) * h)
    zo = math.exp(2.0 * math.pi * observer_hz * h)
    basis = np.column_stack([z[0] ** n, z[1] ** n, z[2] ** n, zo**n, n * zo**n])
    coef, *_ = np.linalg.lstsq(basis, response, rcond=None)
    return np.max(np.abs(basis @ coef - response))


def test_offset_response_has_the_designed_poles():
    """Linearised loop (1e-12 m encoder): the response to an offset is a sum of designed modes."""
    config = dataclasses.replace(NO_FRICTION, encoder_resolution=1e-12)
    cycles, e = _offset_response(config, 20e-6)
    assert not any(c.saturated for c in cycles)
    assert all(c.state is MotionState.STANDSTILL for c in cycles)
    h = config.sample_period
    # Controller poles (-70, -50, -40) Hz and the double observer pole -100 Hz (z^n, n z^n).
    residual = _mode_fit_residual(e, h, (-70.0, -50.0, -40.0), -100.0)
    assert residual < 1e-10  # 2e-5 m signal, 1e-12 m quantisation
    # The fit discriminates: a pole 1 Hz off leaves a residual two orders larger.
    assert _mode_fit_residual(e, h, (-70.0, -50.0, -41.0), -100.0) > 1e-8
    assert _mode_fit_residual(e, h, (-70.0, -50.0, -40.0), -105.0) > 1e-8
    # It decays to the 1e-12 m quantisation floor within 400 periods (slowest |z| = 0.8998).
    assert abs(e[0]) == pytest.approx(20e-6, rel=1e-6)
    assert np.max(np.abs(e[-50:])) <= 2 * config.encoder_resolution
    assert abs(cycles[-1].estimated_velocity) < 1e-9  # K2 * 1e-12 m quantisation noise


def test_offset_response_scales_linearly():
    """Twice the offset gives twice the response (the small-signal loop is linear)."""
    config = dataclasses.replace(NO_FRICTION, encoder_resolution=1e-12)
    _, e1 = _offset_response(config, 10e-6, steps=200)
    _, e2 = _offset_response(config, 20e-6, steps=200)
    np.testing.assert_allclose(e2, 2.0 * e1, atol=5e-12)


# ----------------------------------------------------------------------------- saturation
def test_saturation_clips_at_current_limit():
    """A huge feedforward (500 kg belief, 10 m/s^2) is clipped at +-current_limit."""
    config = dataclasses.replace(NO_FRICTION, mass=500.0)
    controller, plant = running(config)
    assert controller.submit(move(0.5)).accepted
    cycles = []
    for k in range(1, 300):
        c = controller.update(k, plant.ticks())
        cycles.append(c)
        plant.step(c.current_command if c.amplifier_enable else 0.0)
        if c.fault is not Fault.NONE:
            break
    limit = config.current_limit
    assert max(c.current_feedforward_acceleration for c in cycles) > 4 * limit
    saturated = [c for c in cycles if c.saturated]
    assert len(saturated) > 10
    for c in cycles:
        total = (
            c.current_feedforward_acceleration
            + c.current_feedforward_friction
            + c.current_feedforward_cogging
            + c.current_feedback
        )
        assert abs(c.current_command) <= limit
        if c.saturated:
            assert abs(total) > limit
            assert c.current_command == math.copysign(limit, total)
        elif c.amplifier_enable:
            assert c.current_command == pytest.approx(total, rel=1e-12, abs=1e-12)
    # The integral state is frozen while the output saturates (anti-windup).
    for prev, c in zip(cycles, cycles[1:]):
        if c.saturated and c.fault is Fault.NONE:
            assert c.integral_error == prev.integral_error


# ----------------------------------------------------------------------------- faults
def _pushed_into_fault():
    """Hold at 0.1 m, then push the wagon with 3000 N (> 25 A * 38.3 N/A) until it faults."""
    controller = ServoController(NO_FRICTION)
    plant = DoubleIntegrator(NO_FRICTION, position=0.1)
    cycles = run(controller, plant, 20)
    for k in range(20, 400):
        c = controller.update(k, plant.ticks())
        cycles.append(c)
        plant.step(c.current_command if c.amplifier_enable else 0.0, force=3000.0)
        if c.fault is not Fault.NONE:
            return controller, plant, cycles, k
    raise AssertionError('no fault')


def test_following_error_faults_and_disables_amplifier():
    """Pushed beyond following_error_limit: FAULT, amplifier off, current 0 afterwards."""
    controller, plant, cycles, k = _pushed_into_fault()
    fault_cycle = cycles[-1]
    assert all(c.fault is Fault.NONE for c in cycles[:-1])
    assert abs(cycles[-2].position_error) <= NO_FRICTION.following_error_limit
    assert abs(fault_cycle.position_error) > NO_FRICTION.following_error_limit
    assert fault_cycle.state is MotionState.FAULT
    assert fault_cycle.fault is Fault.FOLLOWING_ERROR
    assert fault_cycle.amplifier_enable is False
    for j in range(k + 1, k + 30):
        c = controller.update(j, plant.ticks())
        plant.step(0.0, force=0.0)
        assert c.state is MotionState.FAULT and c.fault is Fault.FOLLOWING_ERROR
        assert c.amplifier_enable is False
        assert c.current_command == 0.0 and c.current_feedback == 0.0
        assert not c.saturated
    # While in fault, moves are refused.
    response = controller.submit(move(0.1, move_id=5))
    assert (response.result, response.reason) == (CommandResult.REJECTED, Reason.FAULT_ACTIVE)


def test_fault_cycle_reports_zero_current():
    """The cycle that disables the amplifier reports a zero current command."""
    _, _, cycles, _ = _pushed_into_fault()
    fault_cycle = cycles[-1]
    assert fault_cycle.amplifier_enable is False
    assert fault_cycle.current_command == 0.0


def test_stop_clears_fault_on_next_update():
    """STOP while in fault is accepted and the next update clears the fault and holds there."""
    controller, plant, _, k = _pushed_into_fault()
    plant.v = 0.0  # the push is over; the wagon comes to rest where it is
    step = k + 1
    c = controller.update(step, plant.ticks())
    assert c.fault is Fault.FOLLOWING_ERROR
    response = controller.submit(move(0.0, move_id=8, profile=Profile.STOP))
    assert response.accepted
    assert controller.state is MotionState.FAULT  # nothing changes before the next update
    step += 1
    c = controller.update(step, plant.ticks())
    assert c.fault is Fault.NONE and c.state is MotionState.STANDSTILL
    assert c.amplifier_enable is True
    assert c.reference_position == c.measured_position  # holds where it stands
    cycles = run(controller, plant, 200, first=step + 1)
    assert all(x.fault is Fault.NONE and x.amplifier_enable for x in cycles)
    assert controller.submit(move(0.1, move_id=9)).accepted


def test_stop_while_moving_comes_to_rest_as_fast_as_the_limits_allow():
    """STOP at full speed: the reference brakes at once, time-optimally, without a jump,
    and the wagon settles where the reference stops."""
    controller, plant = running(NO_FRICTION, position=0.1)
    assert controller.submit(move(1.2, move_id=1)).accepted
    cycles = run(controller, plant, 700, first=1)
    assert controller.state is MotionState.MOVING
    assert cycles[-1].reference_velocity == pytest.approx(2.0)
    response = controller.submit(move(0.0, move_id=2, profile=Profile.STOP))
    assert response.accepted and 'stopping from 2 m/s' in response.message
    after = run(controller, plant, 1200, first=701)
    assert after[0].move_id == 2
    _check_continuous(cycles[-1], after[0], NO_FRICTION)
    velocities = [c.reference_velocity for c in after]
    stopped = next(i for i, v in enumerate(velocities) if v == 0.0)
    # v/a + a/j = 0.215 s to rest from 2 m/s, within one period.
    h = NO_FRICTION.sample_period
    assert stopped * h == pytest.approx(0.215, abs=h)
    assert all(v >= 0.0 for v in velocities)
    assert after[-1].state is MotionState.STANDSTILL
    assert after[-1].target_position == after[stopped].reference_position
    assert abs(plant.x - after[-1].target_position) <= NO_FRICTION.in_position_window


AIR = dataclasses.replace(NO_FRICTION, air_pressure_min=6.0e5)
LOW, NORMAL = 5.9e5, 7.0e5  # Pa, below and above AIR's limit


def test_air_pressure_loss_stops_the_wagon_under_control_and_holds_it():
    """The supply drops below air_pressure_min at full speed: the fault latches, the
    output stays on, the reference brakes as a STOP does (no jump, 0.215 s to rest from
    2 m/s) and the wagon is held where it stops; moves are refused meanwhile."""
    controller, plant = running(AIR, position=0.1)
    assert controller.submit(move(1.2, move_id=1)).accepted
    cycles = run(controller, plant, 700, first=1, air_pressure=NORMAL)
    assert cycles[-1].fault is Fault.NONE
    assert cycles[-1].reference_velocity == pytest.approx(2.0)
    after = run(controller, plant, 1200, first=701, air_pressure=LOW)
    first = after[0]
    assert first.fault is Fault.AIR_PRESSURE and first.state is MotionState.FAULT
    assert 'air_pressure_min' in controller.fault_message
    _check_continuous(cycles[-1], first, AIR)
    assert all(c.amplifier_enable and c.fault is Fault.AIR_PRESSURE for c in after)
    velocities = [c.reference_velocity for c in after]
    stopped = next(i for i, v in enumerate(velocities) if v == 0.0)
    h = AIR.sample_period
    assert stopped * h == pytest.approx(0.215, abs=h)
    assert all(v >= 0.0 for v in velocities)
    assert all(c.state is MotionState.FAULT for c in after)
    assert abs(plant.x - after[-1].target_position) <= AIR.in_position_window
    response = controller.submit(move(0.5, move_id=2))
    assert (response.result, response.reason) == (CommandResult.REJECTED, Reason.FAULT_ACTIVE)


def test_air_pressure_fault_clears_with_stop_only_once_the_pressure_is_back():
    """STOP while the supply is still low: the fault latches again at once and the wagon
    stays held; with the pressure back, STOP clears it and the hold goes on unchanged."""
    controller, plant = running(AIR, position=0.3)
    held = run(controller, plant, 100, first=1, air_pressure=LOW)[-1]
    assert held.fault is Fault.AIR_PRESSURE and held.amplifier_enable
    assert controller.submit(move(0.0, move_id=3, profile=Profile.STOP)).accepted
    again = run(controller, plant, 10, first=101, air_pressure=LOW)
    assert all(c.fault is Fault.AIR_PRESSURE for c in again)
    assert all(c.reference_position == held.reference_position for c in again)
    assert controller.submit(move(0.0, move_id=4, profile=Profile.STOP)).accepted
    back = run(controller, plant, 10, first=111, air_pressure=NORMAL)
    assert all(c.fault is Fault.NONE and c.amplifier_enable for c in back)
    assert back[0].state is MotionState.STANDSTILL and controller.fault_message == ''
    assert all(c.reference_position == held.reference_position for c in back)
    assert controller.submit(move(0.4, move_id=5)).accepted


def test_a_following_error_while_held_for_air_pressure_switches_the_output_off():
    """Pushed hard while held after an air-pressure fault: following-error fault, output off."""
    controller, plant = running(AIR, position=0.1)
    run(controller, plant, 20, first=1, air_pressure=LOW)
    for k in range(21, 400):
        c = controller.update(k, plant.ticks(), True, LOW)
        plant.step(c.current_command if c.amplifier_enable else 0.0, force=3000.0)
        if c.fault is not Fault.AIR_PRESSURE:
            break
    assert c.fault is Fault.FOLLOWING_ERROR and not c.amplifier_enable
    assert c.current_command == 0.0


def test_an_encoder_loss_during_the_air_pressure_stop_switches_the_output_off():
    """Braking for an air-pressure fault when the encoder signal goes: encoder fault,
    output off and no current from that period on."""
    controller, plant = running(AIR, position=0.1)
    assert controller.submit(move(1.2, move_id=1)).accepted
    run(controller, plant, 700, first=1, air_pressure=NORMAL)
    braking = run(controller, plant, 50, first=701, air_pressure=LOW)[-1]
    assert braking.fault is Fault.AIR_PRESSURE and braking.reference_velocity > 0.5
    lost = controller.update(751, plant.ticks(), False, LOW)
    assert lost.fault is Fault.ENCODER and not lost.amplifier_enable
    assert lost.current_command == 0.0 and 'encoder' in controller.fault_message


def test_stop_with_the_pressure_back_during_the_air_pressure_stop_lets_the_stop_run_on():
    """The fault clears mid-stop: the stop goes on as a move (MOVING), without a jump, and
    settles to STANDSTILL where it ends."""
    controller, plant = running(AIR, position=0.1)
    assert controller.submit(move(1.2, move_id=1)).accepted
    run(controller, plant, 700, first=1, air_pressure=NORMAL)
    braking = run(controller, plant, 50, first=701, air_pressure=LOW)[-1]
    assert controller.submit(move(0.0, move_id=2, profile=Profile.STOP)).accepted
    cleared = run(controller, plant, 1000, first=751, air_pressure=NORMAL)
    assert cleared[0].fault is Fault.NONE and cleared[0].state is MotionState.MOVING
    _check_continuous(braking, cleared[0], AIR)
    assert all(c.amplifier_enable for c in cleared)
    assert cleared[-1].state is MotionState.STANDSTILL and cleared[-1].reference_velocity == 0.0


def test_lost_air_pressure_readings_stop_the_wagon_like_a_low_pressure():
    """A NaN reading (SampledInput: the readings stopped) is an air-pressure fault that
    says so; without a limit it is ignored."""
    controller, plant = running(AIR, position=0.1)
    cycle = run(controller, plant, 5, first=1, air_pressure=math.nan)[-1]
    assert cycle.fault is Fault.AIR_PRESSURE and cycle.amplifier_enable
    assert 'readings stopped' in controller.fault_message
    controller, plant = running(NO_FRICTION, position=0.1)
    assert run(controller, plant, 5, first=1, air_pressure=math.nan)[-1].fault is Fault.NONE


@pytest.mark.parametrize(
    'config, pressure', [(NO_FRICTION, 0.0), (AIR, None)], ids=['no_limit', 'no_reading']
)
def test_no_air_pressure_fault_without_a_limit_or_a_reading(config, pressure):
    """air_pressure_min 0 (the default, ball rigs) never faults, nor does a missing reading."""
    controller, plant = running(config, position=0.1)
    cycles = run(controller, plant, 50, first=1, air_pressure=pressure)
    assert all(c.fault is Fault.NONE and c.amplifier_enable for c in cycles)


def _check_continuous(before, after, config):
    """Reference position, velocity and acceleration continuous across one period."""
    h = config.sample_period
    a_max, j_max = config.max_acceleration, config.max_jerk
    assert abs(after.reference_acceleration - before.reference_acceleration) <= j_max * h * 1.001
    assert abs(after.reference_velocity - before.reference_velocity) <= a_max * h * 1.001
    assert (
        abs(after.reference_position - before.reference_position)
        <= config.max_velocity * h * 1.001
    )


def test_command_while_moving_replans_from_the_reference_state():
    """A new target during a move takes over at its start step from the reference state:
    no jump in position, velocity or acceleration, exact stop at the new target."""
    controller, plant = running(NO_FRICTION, position=0.1)
    assert controller.submit(move(0.9, move_id=1)).accepted
    cycles = run(controller, plant, 150, first=1)  # accelerating at 10 m/s^2
    assert cycles[-1].reference_acceleration == pytest.approx(10.0)
    response = controller.submit(move(0.12, move_id=2, start_step=160))
    assert response.accepted and 'replanned from' in response.message
    cycles += run(controller, plant, 1500, first=151)
    replan = next(i for i, c in enumerate(cycles) if c.move_id == 2)
    assert cycles[replan].step == 160
    for before, after in zip(cycles[:-1], cycles[1:]):
        _check_continuous(before, after, NO_FRICTION)
    assert 0.115 < cycles[replan].reference_position < 0.12
    peak = max(c.reference_position for c in cycles)
    assert peak > 0.125  # too fast: it brakes past 0.12 m
    assert cycles[-1].reference_position == 0.12 and cycles[-1].target_position == 0.12
    assert cycles[-1].state is MotionState.STANDSTILL
    assert max(abs(c.reference_velocity) for c in cycles) <= 2.0
    assert max(abs(c.reference_acceleration) for c in cycles) <= 10.0 * (1 + 1e-12)


def test_a_new_command_supersedes_later_queued_ones():
    """Commands queued to start at or after a new command's start are dropped."""
    controller, plant = running(NO_FRICTION, position=0.1)
    assert controller.submit(move(0.2, move_id=1, start_step=50)).accepted
    assert controller.submit(move(0.4, move_id=2, start_step=300)).accepted
    response = controller.submit(move(0.3, move_id=3, start_step=200))
    assert response.accepted and 'supersedes queued moves [2]' in response.message
    cycles = run(controller, plant, 1200, first=1)
    assert dedup([c.move_id for c in cycles]) == [0, 1, 3]
    assert cycles[-1].target_position == 0.3


def test_replan_leaving_the_travel_is_rejected():
    """A replan that would brake beyond travel_max is OUT_OF_TRAVEL, and changes nothing."""
    config = dataclasses.replace(NO_FRICTION, travel_max=1.0)
    controller, plant = running(config, position=0.1)
    assert controller.submit(move(1.0, move_id=1)).accepted
    run(controller, plant, 900, first=1)
    # Near the end at full speed, with a tiny acceleration: it cannot stop before 1.0 m.
    response = controller.submit(move(0.95, move_id=2, max_acceleration=0.5))
    assert (response.result, response.reason) == (CommandResult.REJECTED, Reason.OUT_OF_TRAVEL)
    assert 'would reach' in response.message


def test_stop_when_at_rest_only_clears_the_queue():
    """STOP with the reference at rest changes no move and clears pending commands."""
    controller, plant = running(NO_FRICTION, position=0.1)
    assert controller.submit(move(0.2, move_id=1, start_step=100)).accepted
    response = controller.submit(move(0.0, move_id=2, profile=Profile.STOP))
    assert response.accepted and response.message == 'pending moves cleared'
    cycles = run(controller, plant, 200, first=1)
    assert all(
        c.move_id == 0 and c.reference_position == cycles[0].reference_position for c in cycles
    )


def test_encoder_failure_faults():
    """encoder_ok False enters the ENCODER fault with the amplifier disabled."""
    controller = ServoController(NO_FRICTION)
    controller.update(0, 1000)
    c = controller.update(1, 1000, encoder_ok=False)
    assert c.fault is Fault.ENCODER and c.state is MotionState.FAULT
    assert c.amplifier_enable is False and c.current_command == 0.0


# ----------------------------------------------------------------------------- stepping
def test_a_repeated_or_earlier_step_raises():
    """update() with a repeated or an earlier step raises ValueError and changes nothing."""
    controller, reference = ServoController(NO_FRICTION), ServoController(NO_FRICTION)
    for k in (100, 101):
        assert controller.update(k, 2000 + k) == reference.update(k, 2000 + k)
    with pytest.raises(ValueError, match='must increase: 101 -> 101'):
        controller.update(101, 2101)
    with pytest.raises(ValueError, match='must increase: 101 -> 100'):
        controller.update(100, 2100)
    for k in range(102, 130):
        assert controller.update(k, 2000 + k) == reference.update(k, 2000 + k)


def test_gains_match_the_maple_closed_form():
    """The controller's gains are the Maple closed form for its configured poles."""
    h, m, kf = DEFAULT.sample_period, DEFAULT.mass, DEFAULT.force_constant
    p1, p2, p3 = (math.exp(2 * math.pi * p * h) for p in DEFAULT.controller_poles_hz)
    s1, s2, s3 = p1 + p2 + p3, p1 * p2 + p2 * p3 + p1 * p3, p1 * p2 * p3
    expected = (
        m * (2 + s3 - s1) / (h * h * kf),
        -m * (-11 + 2 * s3 + 2 * s1 + s2) / (6 * h * kf),
        m * (-1 + s3 + s1 - s2) / (h**3 * kf),
    )
    np.testing.assert_allclose(ServoController(DEFAULT).gains, expected, rtol=1e-9)


# ----------------------------------------------------------------------------- profiles
X_AXIS = dataclasses.replace(
    NO_FRICTION, mass=20.0, max_velocity=4.5, max_acceleration=35.0, max_jerk=35.0 / 0.015
)


def test_cat_ear_command_holds_the_slow_velocity_over_the_window():
    """CAT_EAR through submit(): 1.8 m/s reference over the window, fast elsewhere."""
    controller, plant = running(X_AXIS, position=0.1)
    response = controller.submit(
        move(1.2, profile=Profile.CAT_EAR, cruise_velocity=1.8, window_start=0.5, window_end=0.7)
    )
    assert response.accepted, response
    cycles = run(controller, plant, 1600, first=1)
    window = [c for c in cycles if 0.5 <= c.reference_position <= 0.7]
    assert len(window) > 200
    assert all(abs(c.reference_velocity - 1.8) < 1e-9 for c in window)
    assert max(c.reference_velocity for c in cycles) > 3.5
    assert cycles[-1].state is MotionState.STANDSTILL and cycles[-1].reference_position == 1.2


@pytest.mark.parametrize(
    'window, text',
    [
        ((0.12, 0.7), 'cannot be at 1.8 m/s when the window begins'),
        ((0.5, 1.19), 'cannot stop from 1.8 m/s'),
    ],
)
def test_cat_ear_that_cannot_fit_is_infeasible_with_the_reason(window, text):
    """A window too close to the start or to the target: REJECTED, INFEASIBLE, why."""
    controller, _ = running(X_AXIS, position=0.1)
    response = controller.submit(
        move(
            1.2,
            profile=Profile.CAT_EAR,
            cruise_velocity=1.8,
            window_start=window[0],
            window_end=window[1],
        )
    )
    assert (response.result, response.reason) == (CommandResult.REJECTED, Reason.INFEASIBLE)
    assert text in response.message


def test_cat_ear_window_outside_travel_is_out_of_travel():
    """A window end outside the travel is OUT_OF_TRAVEL."""
    controller, _ = running(X_AXIS, position=0.1)
    response = controller.submit(
        move(1.2, profile=Profile.CAT_EAR, cruise_velocity=1.8, window_start=0.5, window_end=1.5)
    )
    assert response.reason is Reason.OUT_OF_TRAVEL and 'window' in response.message


def test_constant_velocity_20_mm_per_s_closed_loop():
    """20 mm/s over 50 mm: the reference cruises at 20 mm/s, the wagon follows it."""
    controller, plant = running(NO_FRICTION, position=0.2)
    assert controller.submit(
        move(0.25, profile=Profile.CONSTANT_VELOCITY, cruise_velocity=0.02)
    ).accepted
    cycles = run(controller, plant, 6500, first=1)
    cruise = [c for c in cycles if c.reference_acceleration == 0.0 and c.reference_velocity]
    assert len(cruise) * NO_FRICTION.sample_period > 2.4
    np.testing.assert_allclose([c.reference_velocity for c in cruise], 0.02, rtol=1e-12)
    assert max(abs(c.position_error) for c in cruise) <= 2 * NO_FRICTION.encoder_resolution
    assert cycles[-1].state is MotionState.STANDSTILL and cycles[-1].reference_position == 0.25


# ----------------------------------------------------------------------------- feedforward
def test_cogging_feedforward_is_the_table_at_the_reference_position():
    """feedforward_cogging: the current is F_cog(p_ref) / Kf with Eq. 5.5's belief."""
    config = dataclasses.replace(NO_FRICTION, feedforward_cogging=True)
    controller, plant = running(config, position=0.1)
    assert controller.submit(move(0.2)).accepted
    cycles = run(controller, plant, 600, first=1)
    ec, kf = config.electrical_cycle, config.force_constant
    for c in cycles[::7]:
        x = c.reference_position
        force = 2.0 * math.sin(2 * math.pi * x / ec + 1.8) + 4.0 * math.sin(
            4 * math.pi * x / ec + 2.0
        )
        assert c.current_feedforward_cogging == pytest.approx(force / kf, abs=1e-4 / kf)
        total = (
            c.current_feedforward_acceleration
            + c.current_feedforward_friction
            + c.current_feedforward_cogging
            + c.current_feedback
        )
        assert c.current_command == pytest.approx(total, abs=1e-12)


def test_feedforward_switches_change_at_run_time():
    """reconfigure() switches feedforward terms and the cogging table between periods."""
    controller, plant = running(NO_FRICTION, position=0.1)
    assert run(controller, plant, 1, first=1)[0].current_feedforward_cogging == 0.0
    on = dataclasses.replace(
        NO_FRICTION,
        feedforward_cogging=True,
        cogging_amplitudes=(3.0,),
        cogging_harmonics=(1.0,),
        cogging_phases=(0.0,),
    )
    controller.reconfigure(on)
    c = run(controller, plant, 1, first=2)[0]
    expected = 3.0 * math.sin(2 * math.pi * c.reference_position / 0.06) / 38.3
    assert c.current_feedforward_cogging == pytest.approx(expected, abs=1e-6)
    assert controller.describe()['feedforward.cogging'] is True
    with pytest.raises(ValueError, match="cannot change at run time: \\['velocity_estimator'\\]"):
        controller.reconfigure(dataclasses.replace(on, velocity_estimator='raw_difference'))


# ----------------------------------------------------------------------------- estimators
def test_dual_observer_compensates_its_disturbance_estimate():
    """dual_observer with compensation: a constant 20 N push is estimated (N, resisting
    sign) and 20 N / Kf is added to the current; switched off, the term is zero."""
    config = dataclasses.replace(NO_FRICTION, velocity_estimator='dual_observer')
    for compensate in (True, False):
        controller, plant = running(
            dataclasses.replace(config, disturbance_compensation=compensate), position=0.1
        )
        cycles = run(controller, plant, 1500, first=1, force=-20.0)
        last = cycles[-1]
        assert last.estimated_disturbance == pytest.approx(20.0, rel=0.02)
        if compensate:
            assert last.current_disturbance_compensation == pytest.approx(
                last.estimated_disturbance / config.force_constant
            )
            assert last.integral_error == pytest.approx(0.0, abs=1e-9)
        else:
            assert last.current_disturbance_compensation == 0.0
        assert last.current_command == pytest.approx(20.0 / config.force_constant, rel=0.02)
        assert last.current_command == pytest.approx(
            last.current_feedforward_acceleration
            + last.current_feedforward_friction
            + last.current_feedforward_cogging
            + last.current_feedback,
            abs=1e-12,
        )


@pytest.mark.parametrize(
    'estimator',
    ['luenberger', 'dual_observer', 'integral_observer', 'raw_difference', 'filtered_difference'],
)
def test_every_estimator_runs_a_move_with_every_term_filled(estimator):
    """Each estimator (with cogging feedforward) runs a 10 mm move to standstill; every
    field of every cycle is finite (but the current monitor and the accelerometer: not
    wired here, NaN)."""
    config = dataclasses.replace(DEFAULT, velocity_estimator=estimator, feedforward_cogging=True)
    controller, plant = running(config, position=0.1)
    assert controller.submit(move(0.11)).accepted
    cycles = run(controller, plant, 1200, first=1)
    for c in cycles:
        values = dataclasses.astuple(dataclasses.replace(c, current_monitor=0.0, acceleration=0.0))
        assert all(math.isfinite(v) for v in values if isinstance(v, float)), c
        assert math.isnan(c.current_monitor) and math.isnan(c.acceleration)
    assert any(c.current_feedforward_cogging != 0.0 for c in cycles)
    assert any(c.current_feedforward_friction != 0.0 for c in cycles)
    assert cycles[-1].state is MotionState.STANDSTILL
    assert controller.describe()['estimator'] == estimator


# ----------------------------------------------------------------------------- configuration
def test_sample_period_210_us_recomputes_the_gains():
    """At 210 us the gains are the Maple closed form for 210 us, not those of 420 us."""
    config = dataclasses.replace(DEFAULT, sample_period=210e-6)
    h, m, kf = 210e-6, config.mass, config.force_constant
    p1, p2, p3 = (math.exp(2 * math.pi * p * h) for p in config.controller_poles_hz)
    s1, s2, s3 = p1 + p2 + p3, p1 * p2 + p2 * p3 + p1 * p3, p1 * p2 * p3
    expected = (
        m * (2 + s3 - s1) / (h * h * kf),
        -m * (-11 + 2 * s3 + 2 * s1 + s2) / (6 * h * kf),
        m * (-1 + s3 + s1 - s2) / (h**3 * kf),
    )
    gains = ServoController(config).gains
    np.testing.assert_allclose(gains, expected, rtol=1e-9)
    assert gains[2] != pytest.approx(ServoController(DEFAULT).gains[2], rel=0.1)


@pytest.mark.parametrize(
    'changes, name',
    [
        (
            {'velocity_estimator': 'integral_observer', 'integral_observer_gains': (1.0, 100.0)},
            'integral_observer_gains',
        ),
        (
            {'velocity_estimator': 'dual_observer', 'disturbance_observer_cutoff': 400.0},
            'disturbance_observer_cutoff',
        ),
    ],
)
def test_unstable_estimator_is_a_parameter_error(changes, name):
    """An estimator whose error dynamics diverge is refused, naming the parameter."""
    with pytest.raises(ParameterError, match=f"parameter '{name}'.*unstable"):
        ServoController(dataclasses.replace(DEFAULT, **changes))


def test_pole_placement_failure_is_a_parameter_error(monkeypatch):
    """A ValueError of the pole placement reaches the caller as a ParameterError naming
    controller_poles_hz (the node turns it into a one-line configuration error)."""

    def unreachable(*_args):
        raise ValueError('the model is not reachable: its poles cannot be placed')

    monkeypatch.setattr(servo_core, 'state_feedback_gains', unreachable)
    with pytest.raises(ParameterError, match="'controller_poles_hz'.*not reachable"):
        ServoController(DEFAULT)


def test_describe_reports_the_active_configuration_and_faults():
    """describe(): estimator and its design, feedforward switches, poles, gains, faults."""
    config = dataclasses.replace(DEFAULT, velocity_estimator='dual_observer')
    controller, plant = running(config)
    values = controller.describe()
    assert values['estimator'] == 'dual_observer'
    assert values['estimator.observer_poles_hz'] == [-100.0, -100.0]
    assert values['estimator.disturbance_observer_cutoff_hz'] == 10.0
    assert values['estimator.disturbance_compensation'] is True
    assert len(values['estimator.observer_gains']) == 2
    assert values['controller_poles_hz'] == [-70.0, -50.0, -40.0]
    assert values['gains'] == list(controller.gains)
    assert values['feedforward.acceleration'] and values['feedforward.friction']
    assert values['fault'] == 'none' and values['faults_since_start'] == 0
    controller.update(1, 0, encoder_ok=False)
    values = controller.describe()
    assert (
        values['fault'],
        values['last_fault'],
        values['last_fault_step'],
        values['faults_since_start'],
    ) == ('encoder', 'encoder', 1, 1)


@pytest.mark.parametrize('distance', [1e-6, 1e-3, 0.01, 0.1, 1.1])
def test_move_lasts_the_time_optimal_duration_to_within_one_period(distance):
    """The reference moves for ceil(T / h) periods, T the closed-form time-optimal
    rest-to-rest duration (Biagiotti & Melchiorri), and then rests exactly at the target."""
    v, a, j = DEFAULT.max_velocity, DEFAULT.max_acceleration, DEFAULT.max_jerk
    if distance >= v * (v / a + a / j):
        optimal = distance / v + v / a + a / j
    elif distance >= 2.0 * a**3 / j**2:
        optimal = a / j + math.sqrt((a / j) ** 2 + 4.0 * distance / a)
    else:
        optimal = 4.0 * (distance / (2.0 * j)) ** (1.0 / 3.0)
    controller, plant = running(NO_FRICTION, position=0.1)
    assert controller.submit(move(0.1 + distance, start_step=1)).accepted
    h = NO_FRICTION.sample_period
    cycles = run(controller, plant, math.ceil(optimal / h) + 5, first=1)
    moving = sum(c.state is MotionState.MOVING for c in cycles)
    assert moving == math.ceil(optimal / h - 1e-9)
    assert cycles[moving].reference_position == 0.1 + distance
