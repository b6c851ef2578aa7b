"""The CMOT's control step as a plain class: planner, estimator, feedback, feedforward.

One call of :meth:`ServoController.update` is one sample period: it takes the latched
encoder count of step k and returns the current reference for the period that starts
at step k, with every intermediate term (the per-cycle log).  Commands are checked and
planned by :meth:`ServoController.submit`, which answers with an explicit result and
reason; the control step itself only samples the planned profiles.

Control law (thesis Sec. 5.1-5.3, Figs. 2.6 and 5.5), with e_p = y - p_ref and
e_v = v^ - v_ref:

    i_fb = -(L1 e_p + L2 e_v + L3 x_N),   i = sat(i_ff + i_fb + d^ / Kf)

i_ff is the acceleration, friction and cogging feedforward; d^ / Kf compensates the dual
observer's disturbance estimate when disturbance_compensation is on.  x_N integrates
-e_p exactly as the design model's third state does (ZOH, Eq. 5.3), so the implemented
loop has the designed poles; it is frozen while the output saturates (anti-windup).

Faults latch and are cleared by a STOP command.  A following-error or encoder fault
switches the output off at once.  An air-pressure fault (the supply below
air_pressure_min: the pads are about to touch down) stops the wagon under control
instead, along the fastest stop the rig's limits allow from the reference at that
period, and keeps holding it; a following error during that stop switches the output off.

Commands form a timeline: each accepted command takes over the reference at its start
step (the next period when that has passed), planned from the reference state the
timeline has there, so a command during a move replans it without a jump in position,
velocity or acceleration.  Commands queued to start at or after a new command's start
are superseded by it; STOP clears every pending command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

from ywagon_common.parameters import parameter_fields
from ywagon_servo.config import ServoConfig, naming_parameter
from ywagon_servo.control_design import state_feedback_gains
from ywagon_servo.estimators import make_estimator
from ywagon_servo.feedforward import CoggingTable
from ywagon_servo.planner import InfeasibleMove, JerkProfile, KinematicState, MotionLimits, \
    cat_ear, constant_velocity, stop, to_rest

#: Rounding allowed when a planned profile is checked against the travel, m.
_TRAVEL_SLACK = 1e-9

#: Parameters that cannot change while the servo runs (from their specs).
READ_ONLY_PARAMETERS = tuple(name for name, _, spec in parameter_fields(ServoConfig)
                             if spec.read_only)


class MotionState(IntEnum):
    """Servo state; values equal ywagon_msgs/ServoStatus STATE_*."""

    STANDSTILL = 0
    MOVING = 1
    SETTLING = 2
    FAULT = 3


class Profile(IntEnum):
    """Move profile; values equal ywagon_msgs/MoveCommand PROFILE_*."""

    POINT_TO_POINT = 0
    CONSTANT_VELOCITY = 1
    CAT_EAR = 2
    STOP = 3


class CommandResult(IntEnum):
    """Answer to a command; values equal ywagon_msgs/ServoStatus COMMAND_*."""

    NONE = 0
    ACCEPTED = 1
    REJECTED = 2


class Reason(IntEnum):
    """Why a command was rejected or modified; values equal ServoStatus REASON_*."""

    NONE = 0
    NOT_FINITE = 1
    INVALID_LIMIT = 2
    OUT_OF_TRAVEL = 3
    UNKNOWN_PROFILE = 4
    INFEASIBLE = 5
    FAULT_ACTIVE = 6
    LIMIT_CAPPED = 7
    NOT_READY = 8


class Fault(IntEnum):
    """Latched fault; values equal ServoStatus FAULT_*."""

    NONE = 0
    FOLLOWING_ERROR = 1
    ENCODER = 2
    AIR_PRESSURE = 3
    AMPLIFIER = 4


# The members the control step tests every period, as module constants: looking a
# member up on its enum class costs about 0.2 us in Python 3.11.
_NO_FAULT = Fault.NONE
_AIR_PRESSURE = Fault.AIR_PRESSURE
_SETTLING = MotionState.SETTLING
_STANDSTILL = MotionState.STANDSTILL


@dataclass(frozen=True)
class MoveRequest:
    """A move command as the core sees it (SI units; limits of 0 mean the rig maximum)."""

    move_id: int
    profile: int
    target_position: float
    start_step: int = 0
    max_velocity: float = 0.0
    max_acceleration: float = 0.0
    max_jerk: float = 0.0
    cruise_velocity: float = 0.0
    window_start: float = 0.0
    window_end: float = 0.0


def move_request(command, start_step: int) -> MoveRequest:
    """The request for a ywagon_msgs/MoveCommand (any object with its fields) starting at
    start_step (0: as soon as possible)."""
    return MoveRequest(move_id=command.move_id, profile=command.profile,
                       target_position=command.target_position, start_step=start_step,
                       max_velocity=command.max_velocity,
                       max_acceleration=command.max_acceleration, max_jerk=command.max_jerk,
                       cruise_velocity=command.cruise_velocity,
                       window_start=command.window_start, window_end=command.window_end)


@dataclass(frozen=True)
class CommandResponse:
    """The servo's answer to one command."""

    move_id: int
    result: CommandResult
    reason: Reason
    message: str

    @property
    def accepted(self) -> bool:
        """True if the command will be (or was) executed."""
        return self.result is CommandResult.ACCEPTED


@dataclass(slots=True)
class ServoCycle:
    """Everything computed in one sample period (SI units; currents in A).

    current_feedback is the state feedback plus the disturbance compensation, so that
    the feedforward currents and current_feedback add up to the command (before
    saturation); current_disturbance_compensation is the compensation part alone.
    estimated_disturbance is in N with the sign of a resisting force (m x'' = Kf i - d).
    """

    step: int
    move_id: int
    state: MotionState
    reference_position: float
    reference_velocity: float
    reference_acceleration: float
    reference_jerk: float
    measured_position: float
    estimated_position: float
    estimated_velocity: float
    estimated_disturbance: float
    position_error: float
    velocity_error: float
    integral_error: float
    current_feedforward_acceleration: float
    current_feedforward_friction: float
    current_feedforward_cogging: float
    current_disturbance_compensation: float
    current_feedback: float
    current_command: float
    saturated: bool
    amplifier_enable: bool
    encoder_ticks: int
    encoder_ok: bool
    in_position: bool
    fault: Fault
    target_position: float


@dataclass(frozen=True)
class _PlannedMove:
    request: MoveRequest
    profile: JerkProfile
    start_step: int


class ServoController:
    """State feedback with integral action, estimator and feedforward at a fixed period.

    The period is config.sample_period, fixed at construction.  Call update() once per
    period with consecutive steps, and submit() for each command once the first update
    has run (the start position is the first encoder sample).

    Raises ParameterError (naming the parameter) when the configuration cannot be
    designed, e.g. an unstable estimator.
    """

    def __init__(self, config: ServoConfig) -> None:
        self._config = config
        self._h = config.sample_period
        with naming_parameter('controller_poles_hz', list(config.controller_poles_hz)):
            gains = state_feedback_gains(config.controller_poles_hz, self._h,
                                         config.force_constant, config.mass)
        self._gains: tuple[float, float, float] = tuple(float(g) for g in gains)
        self._estimator = make_estimator(config)
        self._estimate = self._estimator.estimate_values
        self._advance = self._estimator.advance
        self._resolution = config.encoder_resolution
        self._force_constant = config.force_constant
        self._current_limit = config.current_limit
        #: Integral-state update of the design model: x_N -= h e_p + h^2/2 e_v + c u_fb.
        self._int_c = self._h ** 3 / 6.0 * config.force_constant / config.mass
        self._half_h2 = 0.5 * self._h * self._h
        self._apply_writable(config)
        self._queue: list[_PlannedMove] = []
        self._move: _PlannedMove | None = None
        self._state = MotionState.STANDSTILL
        self._fault = Fault.NONE
        self._fault_message = ''
        self._fault_count = 0
        self._last_fault: tuple[Fault, int] | None = None
        self._hold_position = 0.0
        self._move_id = 0
        self._integral = 0.0
        self._in_position_steps = 0
        self._last_step: int | None = None
        self._fault_clear_requested = False

    @property
    def config(self) -> ServoConfig:
        """The configuration snapshot in use."""
        return self._config

    @property
    def gains(self) -> tuple[float, float, float]:
        """State-feedback gains (L1 A/m, L2 A s/m, L3 A/(m s))."""
        return self._gains

    @property
    def state(self) -> MotionState:
        """Current motion state."""
        return self._state

    @property
    def fault_message(self) -> str:
        """What the latched fault is and what the servo does about it ('' without one)."""
        return self._fault_message

    def describe(self) -> dict:
        """The active configuration and the fault record, flat, for diagnostics."""
        config = self._config
        values: dict = {'sample_period_us': round(self._h * 1e6, 3),
                        'controller_poles_hz': list(config.controller_poles_hz),
                        'gains': list(self._gains)}
        for key, value in self._estimator.describe().items():
            values['estimator' if key == 'kind' else f'estimator.{key}'] = value
        if config.velocity_estimator == 'dual_observer':
            values['estimator.disturbance_compensation'] = config.disturbance_compensation
        values.update({'feedforward.acceleration': config.feedforward_acceleration,
                       'feedforward.friction': config.feedforward_friction,
                       'feedforward.cogging': config.feedforward_cogging})
        if config.feedforward_cogging:
            values.update({'feedforward.cogging_amplitudes': list(config.cogging_amplitudes),
                           'feedforward.cogging_harmonics': list(config.cogging_harmonics),
                           'feedforward.cogging_phases': list(config.cogging_phases),
                           'feedforward.cogging_table_size': config.cogging_table_size})
        values['air_pressure_min'] = config.air_pressure_min
        last_fault, last_fault_step = self._last_fault or (Fault.NONE, -1)
        values.update({'fault': self._fault.name.lower(),
                       'faults_since_start': self._fault_count,
                       'last_fault': last_fault.name.lower(),
                       'last_fault_step': last_fault_step})
        return values

    def _apply_writable(self, config: ServoConfig) -> None:
        """Take the writable values the control step reads into attributes."""
        self._rig_limits = MotionLimits(config.max_velocity, config.max_acceleration,
                                        config.max_jerk)
        self._following_error_limit = config.following_error_limit
        self._air_pressure_min = config.air_pressure_min
        self._in_position_window = config.in_position_window
        self._acc_gain = (config.mass / config.force_constant
                          if config.feedforward_acceleration else 0.0)
        #: Coulomb (N) and viscous (N s/m) friction for v > 0, then for v < 0; None: off.
        self._friction = ((config.friction_coulomb_positive, config.friction_viscous_positive,
                           config.friction_coulomb_negative, config.friction_viscous_negative)
                          if config.feedforward_friction else None)
        #: Cogging force (N) at a position (m); None: no cogging feedforward.
        self._cogging_force = None
        if config.feedforward_cogging:
            self._cogging_force = CoggingTable(
                config.cogging_amplitudes, config.cogging_harmonics, config.cogging_phases,
                config.electrical_cycle, config.cogging_table_size).force
        self._compensate = (config.disturbance_compensation
                            and config.velocity_estimator == 'dual_observer')
        self._window_steps = max(1, math.ceil(config.in_position_time / self._h - 1e-9))

    def reconfigure(self, config: ServoConfig) -> None:
        """Swap in a new snapshot whose read-only fields are unchanged (between periods)."""
        changed = [name for name in READ_ONLY_PARAMETERS
                   if getattr(config, name) != getattr(self._config, name)]
        if changed:
            raise ValueError(f'read-only servo parameters cannot change at run time: {changed}')
        self._config = config
        self._apply_writable(config)

    # ---------------------------------------------------------------- commands
    def submit(self, request: MoveRequest, current_step: int | None = None) -> CommandResponse:
        """Check and plan a command; queue it if acceptable.  A rejection changes nothing.

        current_step is the step of the last update (default: the controller's own); it
        only words the message about a start step that has already passed.
        """
        def reject(reason: Reason, message: str) -> CommandResponse:
            return CommandResponse(request.move_id, CommandResult.REJECTED, reason, message)

        numbers = (request.target_position, request.max_velocity, request.max_acceleration,
                   request.max_jerk, request.cruise_velocity, request.window_start,
                   request.window_end)
        if not all(math.isfinite(x) for x in numbers):
            return reject(Reason.NOT_FINITE, 'a command field is NaN or infinite')
        try:
            profile = Profile(request.profile)
        except ValueError:
            return reject(Reason.UNKNOWN_PROFILE, f'unknown profile {request.profile}')
        if self._last_step is None:
            return reject(Reason.NOT_READY, 'no encoder sample yet: the servo is not running')
        if self._fault is not Fault.NONE and profile is not Profile.STOP:
            return reject(Reason.FAULT_ACTIVE,
                          f'servo in fault ({self._fault.name}); send STOP to clear it')
        if any(x < 0.0 for x in (request.max_velocity, request.max_acceleration,
                                 request.max_jerk)):
            return reject(Reason.INVALID_LIMIT, 'velocity, acceleration and jerk limits '
                          'must be positive (0: rig maximum)')
        now = self._last_step if current_step is None else current_step
        start_step = max(request.start_step, self._last_step + 1)
        limits, capped = self._limits_for(request, profile)
        messages = []
        if capped:
            messages.append('capped at the rig maximum: ' + ', '.join(capped))
        if 0 < request.start_step <= now:
            messages.append(f'start step {request.start_step} already passed '
                            f'(now {now}); starts late')
        if profile is Profile.STOP:
            return self._submit_stop(request, start_step, limits, messages)

        config = self._config
        travel = f'[{config.travel_min}, {config.travel_max}] m'
        if not config.travel_min <= request.target_position <= config.travel_max:
            return reject(Reason.OUT_OF_TRAVEL,
                          f'target {request.target_position:.6f} m outside travel {travel}')
        if profile in (Profile.CONSTANT_VELOCITY, Profile.CAT_EAR) \
                and request.cruise_velocity <= 0.0:
            return reject(Reason.INVALID_LIMIT, 'cruise_velocity must be positive')
        window = (request.window_start, request.window_end)
        if profile is Profile.CAT_EAR and not all(
                config.travel_min <= x <= config.travel_max for x in window):
            return reject(Reason.OUT_OF_TRAVEL,
                          f'window [{min(window):.6f}, {max(window):.6f}] m outside '
                          f'travel {travel}')
        kept = [m for m in self._queue if m.start_step < start_step]
        start = self._reference_at(start_step, kept)
        target = request.target_position
        try:
            if profile is Profile.POINT_TO_POINT:
                plan = to_rest(start, target, limits)
            elif profile is Profile.CONSTANT_VELOCITY:
                plan = constant_velocity(start, target, limits)
            else:
                plan = cat_ear(start, target, window, request.cruise_velocity, limits)
        except InfeasibleMove as err:
            return reject(Reason.INFEASIBLE, str(err))
        low, high = plan.position_range()
        if low < min(config.travel_min, start.position) - _TRAVEL_SLACK \
                or high > max(config.travel_max, start.position) + _TRAVEL_SLACK:
            return reject(Reason.OUT_OF_TRAVEL,
                          f'from the current motion the move would reach '
                          f'[{low:.6f}, {high:.6f}] m, outside travel {travel}')
        superseded = [m.request.move_id for m in self._queue if m.start_step >= start_step]
        if superseded:
            messages.append(f'supersedes queued moves {superseded}')
        if start.velocity != 0.0 or start.acceleration != 0.0:
            messages.append(f'replanned from {start.velocity:.6g} m/s, '
                            f'{start.acceleration:.6g} m/s^2')
        self._queue = kept + [_PlannedMove(request, plan, start_step)]
        return self._accepted(request, capped, messages)

    def _submit_stop(self, request: MoveRequest, start_step: int, limits: MotionLimits,
                     messages: list[str]) -> CommandResponse:
        self._queue.clear()
        messages.insert(0, 'pending moves cleared')
        if self._fault is not Fault.NONE:
            self._fault_clear_requested = True
            messages.append('the fault clears at the next period (and latches again if '
                            'its cause persists)')
        else:
            start = self._reference_at(start_step, [])
            if start.velocity != 0.0 or start.acceleration != 0.0:
                plan = stop(start, limits)
                self._queue.append(_PlannedMove(request, plan, start_step))
                messages.append(f'stopping from {start.velocity:.6g} m/s in '
                                f'{plan.duration * 1e3:.1f} ms at {plan.final_position:.6f} m')
        return self._accepted(request, [], messages)

    @staticmethod
    def _accepted(request: MoveRequest, capped: list[str],
                  messages: list[str]) -> CommandResponse:
        reason = Reason.LIMIT_CAPPED if capped else Reason.NONE
        return CommandResponse(request.move_id, CommandResult.ACCEPTED, reason,
                               '; '.join(messages))

    def _reference_at(self, step: int, queued: list[_PlannedMove]) -> KinematicState:
        """The reference state at a step (this one or a later), given the moves queued
        before it."""
        move = queued[-1] if queued else self._move
        if move is None:
            return KinematicState(self._hold_position)
        position, velocity, acceleration, _ = move.profile.sample(
            (step - move.start_step) * self._h)
        return KinematicState(position, velocity, acceleration)

    def _limits_for(self, request: MoveRequest, profile: Profile) -> tuple[MotionLimits, list[str]]:
        rig = self._rig_limits
        wanted = [request.max_velocity, request.max_acceleration, request.max_jerk]
        if profile is Profile.CONSTANT_VELOCITY:
            wanted[0] = request.cruise_velocity
        names = ('velocity', 'acceleration', 'jerk')
        limits, capped = [], []
        for name, value, maximum in zip(names, wanted, rig):
            if value == 0.0:
                limits.append(maximum)
            elif value > maximum:
                limits.append(maximum)
                capped.append(f'{name} {value:g} -> {maximum:g}')
            else:
                limits.append(value)
        return MotionLimits(*limits), capped

    # ---------------------------------------------------------------- control step
    def update(self, step: int, encoder_ticks: int, encoder_ok: bool = True,
               air_pressure: float | None = None) -> ServoCycle:
        """Run the control step of sample period ``step`` from the latched encoder count.

        air_pressure: the supply pressure in force (Pa absolute); NaN: its readings were
        lost (treated as below air_pressure_min); None: no such sensor.
        """
        measured = encoder_ticks * self._resolution
        last_step = self._last_step
        if last_step is None:
            self._hold_position = measured
            self._estimator.reset(measured)
        elif step != last_step + 1:
            raise ValueError(f'servo steps must be consecutive: {last_step} -> {step}')
        self._last_step = step

        if self._fault_clear_requested:
            if self._fault is not _NO_FAULT:
                self._clear_fault(measured)
            self._fault_clear_requested = False
        if not encoder_ok and (self._fault is _NO_FAULT or self._fault is _AIR_PRESSURE):
            self._enter_fault(Fault.ENCODER, step, 'encoder signal lost: output off')
        if air_pressure is not None and not air_pressure >= self._air_pressure_min \
                and self._air_pressure_min > 0.0 and self._fault is _NO_FAULT:
            self._stop_for_air_pressure(step, air_pressure)

        # Reference: a queued move takes over at its start step.
        queue = self._queue
        if queue and queue[0].start_step <= step and self._fault is _NO_FAULT:
            self._move = queue.pop(0)
            self._move_id = self._move.request.move_id
            self._state = MotionState.MOVING
        move = self._move
        if move is not None:
            profile = move.profile
            t = (step - move.start_step) * self._h
            p_ref, v_ref, a_ref, j_ref = profile.sample_values(t)
            if t >= profile.duration:
                self._hold_position = profile.final_position
                self._move = None
                if self._fault is _NO_FAULT:
                    self._state = MotionState.SETTLING
        else:
            p_ref, v_ref, a_ref, j_ref = self._hold_position, 0.0, 0.0, 0.0

        estimated_position, estimated_velocity, disturbance = self._estimate(measured)
        e_p = measured - p_ref
        e_v = estimated_velocity - v_ref

        # Feedforward (A).
        force_constant = self._force_constant
        i_acc = self._acc_gain * a_ref
        i_fric = 0.0
        if v_ref != 0.0 and self._friction is not None:
            coulomb_positive, viscous_positive, coulomb_negative, viscous_negative = \
                self._friction
            if v_ref > 0.0:
                force = coulomb_positive + viscous_positive * v_ref
            else:
                force = -coulomb_negative + viscous_negative * v_ref
            i_fric = force / force_constant
        i_cog = 0.0
        if self._cogging_force is not None:
            i_cog = self._cogging_force(p_ref) / force_constant
        i_ff = i_acc + i_fric + i_cog

        # Supervision first, so that the period that detects a fault outputs nothing.  The
        # output stays on without a fault and during an air-pressure fault's stop.
        driving = self._fault is _NO_FAULT or self._fault is _AIR_PRESSURE
        if driving and abs(e_p) > self._following_error_limit:
            self._enter_fault(Fault.FOLLOWING_ERROR, step,
                              f'|position error| {abs(e_p):.3g} m above following_error_limit '
                              f'{self._following_error_limit:g} m: output off')
            driving = False

        # Feedback, disturbance compensation and saturation (A).
        i_comp = 0.0
        if driving:
            integral = self._integral
            l1, l2, l3 = self._gains
            i_fb = -(l1 * e_p + l2 * e_v + l3 * integral)
            total = i_ff + i_fb
            if self._compensate:
                i_comp = disturbance / force_constant
                total += i_comp
                i_fb += i_comp
            limit = self._current_limit
            saturated = abs(total) > limit
            if saturated:
                command = math.copysign(limit, total)
            else:
                command = total
                self._integral = integral - (self._h * e_p + self._half_h2 * e_v
                                             + self._int_c * (command - i_ff - i_comp))
        else:
            i_fb = 0.0
            command = 0.0
            saturated = False
        self._advance(measured, command - i_fric - i_cog)

        target = self._hold_position if self._move is None else self._move.profile.final_position
        if abs(target - measured) <= self._in_position_window:
            self._in_position_steps += 1
        else:
            self._in_position_steps = 0
        in_position = self._in_position_steps >= self._window_steps
        if in_position and self._state is _SETTLING:
            self._state = _STANDSTILL

        return ServoCycle(step, self._move_id, self._state, p_ref, v_ref, a_ref, j_ref,
                          measured, estimated_position, estimated_velocity, disturbance,
                          -e_p, -e_v, self._integral, i_acc, i_fric, i_cog, i_comp, i_fb,
                          command, saturated, driving, encoder_ticks, encoder_ok, in_position,
                          self._fault, target)

    def _latch(self, fault: Fault, step: int, message: str) -> None:
        self._fault = fault
        self._fault_message = message
        self._fault_count += 1
        self._last_fault = (fault, step)
        self._state = MotionState.FAULT
        self._queue.clear()

    def _enter_fault(self, fault: Fault, step: int, message: str) -> None:
        """Latch a fault that switches the output off."""
        self._latch(fault, step, message)
        self._move = None
        self._integral = 0.0

    def _stop_for_air_pressure(self, step: int, air_pressure: float) -> None:
        """Latch the air-pressure fault and replace the reference by a stop from its state
        at this step (nothing to plan when it is at rest: the servo holds it)."""
        start = self._reference_at(step, [])
        cause = ('the air-pressure readings stopped' if math.isnan(air_pressure) else
                 f'air supply {air_pressure:.0f} Pa below air_pressure_min '
                 f'{self._air_pressure_min:.0f} Pa')
        self._latch(Fault.AIR_PRESSURE, step, cause + ': stopping and holding the wagon')
        if self._move is not None:
            self._hold_position = start.position
            self._move = None
        if start.velocity != 0.0 or start.acceleration != 0.0:
            plan = stop(start, self._rig_limits)
            request = MoveRequest(self._move_id, Profile.STOP, plan.final_position, step)
            self._move = _PlannedMove(request, plan, step)

    def _clear_fault(self, measured: float) -> None:
        """Back to normal operation.  After an air-pressure fault the loop never stopped:
        its stop (or hold) goes on.  After the others it restarts where the wagon is."""
        was_driving = self._fault is _AIR_PRESSURE
        self._fault = Fault.NONE
        self._fault_message = ''
        if was_driving:  # in position, SETTLING turns STANDSTILL in this same period
            self._state = MotionState.SETTLING if self._move is None else MotionState.MOVING
            return
        self._state = MotionState.STANDSTILL
        self._hold_position = measured
        self._integral = 0.0
