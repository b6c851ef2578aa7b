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
observer's disturbance estimate when disturbance_compensation is on.

With output_delay_periods = 1 the servo knows that the current it computes from sample k
drives period k+1 (a CMOT that writes its DAC at the next interrupt): its estimator is
fed u(k-1), the current that drives period k, and the feedforward is that of the
reference at k+1 (its jerk-limited Taylor step, exact within a jerk segment); the
feedback stays on the errors at k.  (Predicting the state to k+1 for the feedback as
well does no better on the air rig and lets a stuck ball wagon rest outside the
settling window: the estimator's velocity, biased while the wagon sticks, would move the
predicted position onto the target.)  x_N integrates
-e_p exactly as the design model's third state does (ZOH, Eq. 5.3), so the implemented
loop has the designed poles; it is frozen while the output saturates (anti-windup).

Faults latch and are cleared by a STOP command.  A following-error, encoder or amplifier
fault switches the output off at once.  An air-pressure fault (the supply below
air_pressure_min: the pads are about to touch down) stops the wagon under control
instead, along the fastest stop the rig's limits allow from the reference at that
period, and keeps holding it; a following error during that stop switches the output off.

What the servo watches, and when it latches (latencies in sample periods):

* FOLLOWING_ERROR: |reference - measured| above following_error_limit, at that step
  (the encoder's position, also when the feedback acts on the estimate);
* ENCODER: the sample's status says the signal is lost (at that step); the counter
  frozen -- the reference has moved encoder_frozen_distance since the count last
  changed (one period at speed), or the count has not changed for encoder_frozen_time
  while the current asked, all along, for 1.5 times the force static friction and
  cogging can hold; no sample for encoder_timeout (a gap in the steps, or the node's
  wall-clock watchdog calling encoder_timeout());
* AMPLIFIER: the amplifier's ready line low, or its current monitor more than
  amplifier_current_tolerance outside the range of the commands that drove the last
  _MONITOR_PERIODS periods (the sample's applied_step and those before: the current
  loop's lag after a fast change is no fault), for amplifier_fault_periods consecutive
  samples while the output is on;
* AIR_PRESSURE: a reading below air_pressure_min, or the readings stopped.

Steps come from the plant's sample clock: in wall mode a sample can be lost, and the
next step then comes later than one period.  The planner's reference is a function of
the step, and the estimator coasts through the missed periods on its model with the
current held (what the plant does without a new reference); the integral state holds.

Commands form a timeline: each accepted command takes over the reference at its start
step (the next period when that has passed), planned from the reference state the
timeline has there, so a command during a move replans it without a jump in position,
velocity or acceleration.  Commands queued to start at or after a new command's start
are superseded by it; STOP clears every pending command.
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass, fields
from enum import IntEnum

from ywagon_common.parameters import parameter_fields
from ywagon_servo.config import BLEND_POINTS, ServoConfig, naming_parameter
from ywagon_servo.control_design import state_feedback_gains
from ywagon_servo.estimators import make_estimator
from ywagon_servo.feedforward import CoggingTable
from ywagon_servo.planner import (
    InfeasibleMove,
    JerkProfile,
    KinematicState,
    MotionLimits,
    cat_ear,
    constant_velocity,
    stop,
    to_rest,
)

#: Rounding allowed when a planned profile is checked against the travel, m.
_TRAVEL_SLACK = 1e-9

#: Parameters that cannot change while the servo runs (from their specs).
READ_ONLY_PARAMETERS = tuple(
    name for name, _, spec in parameter_fields(ServoConfig) if spec.read_only
)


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
    DUPLICATE_ID = 9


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
#: What drives the periods before the first command: 0 A, amplifier enabled.
_POWER_UP = (0.0, True)
#: Steps of sent commands kept for the current monitor's check (its applied_step can
#: lag while the plant holds a late answer).
_SENT_KEPT = 64
#: Periods whose driving currents the monitor is held against: a current loop that does
#: not overshoot ends a period between the current it started with and the command it
#: follows (the one before it, too, while the amplifier's own delay lasts), so after a
#: fast change it lags within the range of the last few commands.  Three periods leave
#: an older change e^(-2 h / tau) of itself: 0.4 % for the as-built rigs' 2.1 kHz loop
#: at 210 us.
_MONITOR_PERIODS = 3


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


#: The fields a MoveRequest and a ywagon_msgs/MoveCommand share (the command carries a
#: start_time where the request has a start_step).
COMMAND_FIELDS = tuple(field.name for field in fields(MoveRequest) if field.name != 'start_step')


def move_request(command, start_step: int) -> MoveRequest:
    """The request for a ywagon_msgs/MoveCommand (any object with its fields) starting at
    start_step (0: as soon as possible)."""
    return MoveRequest(
        start_step=start_step, **{name: getattr(command, name) for name in COMMAND_FIELDS}
    )


def command_fields(request: MoveRequest) -> dict:
    """The MoveCommand fields of a request (all but its start time), as plain numbers."""
    return {
        name: int(value) if name == 'profile' else value
        for name, value in ((name, getattr(request, name)) for name in COMMAND_FIELDS)
    }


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
    amplifier_ready: bool
    current_monitor: float
    applied_step: int
    acceleration: float
    in_position: bool
    fault: Fault
    target_position: float


class CommandRejected(Exception):
    """A command that cannot be carried out: the reason code and what to say."""

    def __init__(self, reason: Reason, message: str) -> None:
        super().__init__(message)
        self.reason, self.message = reason, message


@dataclass(frozen=True)
class MoveChecker:
    """What a command may ask of a rig, and its plan (no state: the scenario checks use it
    before anything runs, the servo for every command).

    limits: the rig's velocity, acceleration and jerk limits; travel: lowest and highest
    position (m); max_duration: longest reference trajectory (s).
    """

    limits: MotionLimits
    travel: tuple[float, float]
    max_duration: float

    @classmethod
    def of(cls, config: ServoConfig) -> 'MoveChecker':
        """The checker of a servo configuration."""
        return cls(
            MotionLimits(config.max_velocity, config.max_acceleration, config.max_jerk),
            (config.travel_min, config.travel_max),
            config.max_move_duration,
        )

    def check_fields(self, request: MoveRequest) -> Profile:
        """The request's profile; CommandRejected for a field no plan can take."""
        numbers = (
            request.target_position,
            request.max_velocity,
            request.max_acceleration,
            request.max_jerk,
            request.cruise_velocity,
            request.window_start,
            request.window_end,
        )
        if not all(math.isfinite(x) for x in numbers):
            raise CommandRejected(Reason.NOT_FINITE, 'a command field is NaN or infinite')
        try:
            profile = Profile(request.profile)
        except ValueError as err:
            raise CommandRejected(
                Reason.UNKNOWN_PROFILE, f'unknown profile {request.profile}'
            ) from err
        if any(
            x < 0.0 for x in (request.max_velocity, request.max_acceleration, request.max_jerk)
        ):
            raise CommandRejected(
                Reason.INVALID_LIMIT,
                'velocity, acceleration and jerk limits must be positive (0: rig maximum)',
            )
        return profile

    def limits_for(self, request: MoveRequest, profile: Profile) -> tuple[MotionLimits, list[str]]:
        """The limits of the move (0: the rig's; above it: capped) and what was capped."""
        wanted = [request.max_velocity, request.max_acceleration, request.max_jerk]
        if profile is Profile.CONSTANT_VELOCITY:
            wanted[0] = request.cruise_velocity
        limits, capped = [], []
        for name, value, maximum in zip(('velocity', 'acceleration', 'jerk'), wanted, self.limits):
            if value == 0.0:
                limits.append(maximum)
            elif value > maximum:
                limits.append(maximum)
                capped.append(f'{name} {value:g} -> {maximum:g}')
            else:
                limits.append(value)
        return MotionLimits(*limits), capped

    def plan(
        self, request: MoveRequest, profile: Profile, start: KinematicState, limits: MotionLimits
    ) -> JerkProfile:
        """The move from the reference state start; CommandRejected with the reason
        (outside the travel, a reversed window, infeasible, too long)."""
        low_travel, high_travel = self.travel
        travel = f'[{low_travel}, {high_travel}] m'
        target = request.target_position
        if not low_travel <= target <= high_travel:
            raise CommandRejected(
                Reason.OUT_OF_TRAVEL, f'target {target:.6f} m outside travel {travel}'
            )
        if (
            profile in (Profile.CONSTANT_VELOCITY, Profile.CAT_EAR)
            and request.cruise_velocity <= 0.0
        ):
            raise CommandRejected(Reason.INVALID_LIMIT, 'cruise_velocity must be positive')
        window = (request.window_start, request.window_end)
        if profile is Profile.CAT_EAR:
            if not all(low_travel <= x <= high_travel for x in window):
                raise CommandRejected(
                    Reason.OUT_OF_TRAVEL,
                    f'window [{min(window):.6f}, {max(window):.6f}] m outside travel {travel}',
                )
            if (window[1] - window[0]) * (target - start.position) <= 0.0:
                raise CommandRejected(
                    Reason.INFEASIBLE,
                    f'window_start {window[0]:.6f} m must '
                    f'come before window_end {window[1]:.6f} m along the '
                    f'move to {target:.6f} m',
                )
        try:
            if profile is Profile.POINT_TO_POINT:
                plan = to_rest(start, target, limits)
            elif profile is Profile.CONSTANT_VELOCITY:
                plan = constant_velocity(start, target, limits)
            else:
                plan = cat_ear(start, target, window, request.cruise_velocity, limits)
        except InfeasibleMove as err:
            raise CommandRejected(Reason.INFEASIBLE, str(err)) from err
        if plan.duration > self.max_duration:
            raise CommandRejected(
                Reason.INFEASIBLE,
                f'with these limits the move would take '
                f'{plan.duration:.4g} s, more than max_move_duration '
                f'{self.max_duration:g} s',
            )
        low, high = plan.position_range()
        if (
            low < min(low_travel, start.position) - _TRAVEL_SLACK
            or high > max(high_travel, start.position) + _TRAVEL_SLACK
        ):
            raise CommandRejected(
                Reason.OUT_OF_TRAVEL,
                f'from the current motion the move '
                f'would reach [{low:.6f}, {high:.6f}] m, outside travel '
                f'{travel}',
            )
        return plan


def blend_poles(moving: tuple, standstill: tuple) -> list[tuple[float, float, float]]:
    """BLEND_POINTS pole sets (Hz) from moving to standstill, each pole (sorted by speed)
    geometric in between: p_i(a) = p_i(0)^(1-a) p_i(1)^a, a = 0 .. 1."""
    fast, slow = sorted(moving), sorted(standstill)
    found = []
    for point in range(BLEND_POINTS):
        a = point / (BLEND_POINTS - 1)
        p1, p2, p3 = (-((-f) ** (1.0 - a)) * ((-s) ** a) for f, s in zip(fast, slow))
        found.append((p1, p2, p3))
    return found


def _gains_of(poles: tuple, period: float, config: ServoConfig) -> tuple[float, float, float]:
    """State-feedback gains (L1 A/m, L2 A s/m, L3 A/(m s)) placing poles (Hz) at period (s)
    for the believed Kf and mass."""
    l1, l2, l3 = (
        float(g) for g in state_feedback_gains(poles, period, config.force_constant, config.mass)
    )
    return l1, l2, l3


def _periods(duration: float, period: float) -> int:
    """Whole sample periods (at least one) that a duration (s) takes, to rounding."""
    return max(1, math.ceil(duration / period - 1e-9))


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
            self._gains = _gains_of(config.controller_poles_hz, self._h, config)
        #: standstill_poles_hz: the gains of the designed family from the moving poles
        #: (index 0) to the standstill poles (last), each pole geometric in between.
        self._gain_table: list[tuple[float, float, float]] | None = None
        if config.standstill_poles_hz:
            with naming_parameter('standstill_poles_hz', list(config.standstill_poles_hz)):
                self._gain_table = [self._gains] + [
                    _gains_of(poles, self._h, config)
                    for poles in blend_poles(
                        config.controller_poles_hz, config.standstill_poles_hz
                    )[1:]
                ]
        #: where in the family the servo is; periods it has stood in position; the
        #: periods before the blend starts and per point of the family during it
        self._schedule_index = 0
        self._standstill_steps = 0
        self._standstill_delay_steps = _periods(config.standstill_delay, self._h)
        self._blend_steps = max(
            1, _periods(config.standstill_blend_time, self._h) // (BLEND_POINTS - 1)
        )
        self._estimator = make_estimator(config)
        self._estimate = self._estimator.estimate_values
        self._advance = self._estimator.advance
        #: the estimator's accelerometer input (kalman_acceleration_noise), else None
        self._take_acceleration = (
            self._estimator.take_acceleration if self._estimator.fuses_acceleration else None
        )
        self._resolution = config.encoder_resolution
        self._force_constant = config.force_constant
        self._current_limit = config.current_limit
        #: Integral-state update of the design model: x_N -= h e_p + h^2/2 e_v + c u_fb.
        self._int_c = self._h**3 / 6.0 * config.force_constant / config.mass
        self._half_h2 = 0.5 * self._h * self._h
        self._delay = config.output_delay_periods
        self._position_feedback_estimated = config.position_feedback == 'estimated'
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
        # supervision of the inputs
        self._last_ticks: int | None = None
        self._reference_travel = 0.0  # m the reference moved since the count changed
        self._pushing_steps = 0  # samples since then with more current than holds
        self._last_reference = 0.0  # m
        self._last_command = 0.0  # A, computed at the previous step
        self._last_enable = False
        #: (command A, enable) sent at each of the last _SENT_KEPT steps, for the monitor.
        self._sent: dict[int, tuple[float, bool]] = {}
        self._last_model_current = 0.0  # A
        self._amplifier_off_samples = 0
        #: The currents that drove the last _MONITOR_PERIODS periods (A; 0 with the
        #: output off), as the monitor's applied_step names them.
        self._driven: collections.deque[float] = collections.deque(maxlen=_MONITOR_PERIODS)
        #: Sample periods that passed without a sample (wall clock), since start.
        self.missed_periods = 0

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
    def fault(self) -> Fault:
        """The latched fault (Fault.NONE without one)."""
        return self._fault

    @property
    def fault_message(self) -> str:
        """What the latched fault is and what the servo does about it ('' without one)."""
        return self._fault_message

    def describe(self) -> dict:
        """The active configuration and the fault record, flat, for diagnostics."""
        config = self._config
        values: dict = {
            'sample_period_us': round(self._h * 1e6, 3),
            'controller_poles_hz': list(config.controller_poles_hz),
            'gains': list(self._gains),
        }
        if self._gain_table is not None:
            values.update(
                {
                    'standstill_poles_hz': list(config.standstill_poles_hz),
                    'gains': list(self._gain_table[0]),
                    'standstill_gains': list(self._gain_table[-1]),
                }
            )
        for key, value in self._estimator.describe().items():
            values['estimator' if key == 'kind' else f'estimator.{key}'] = value
        if self._estimator.estimates_disturbance:
            values['estimator.disturbance_compensation'] = config.disturbance_compensation
        values.update(
            {
                'feedforward.acceleration': config.feedforward_acceleration,
                'feedforward.friction': config.feedforward_friction,
                'feedforward.cogging': config.feedforward_cogging,
            }
        )
        if config.feedforward_cogging:
            values.update(
                {
                    'feedforward.cogging_amplitudes': list(config.cogging_amplitudes),
                    'feedforward.cogging_harmonics': list(config.cogging_harmonics),
                    'feedforward.cogging_phases': list(config.cogging_phases),
                    'feedforward.cogging_table_size': config.cogging_table_size,
                }
            )
        values['air_pressure_min'] = config.air_pressure_min
        values['missed_periods'] = self.missed_periods
        last_fault, last_fault_step = self._last_fault or (Fault.NONE, -1)
        values.update(
            {
                'fault': self._fault.name.lower(),
                'faults_since_start': self._fault_count,
                'last_fault': last_fault.name.lower(),
                'last_fault_step': last_fault_step,
            }
        )
        return values

    def _apply_writable(self, config: ServoConfig) -> None:
        """Take the writable values the control step reads into attributes."""
        self._checker = MoveChecker.of(config)
        self._rig_limits = self._checker.limits
        self._following_error_limit = config.following_error_limit
        self._air_pressure_min = config.air_pressure_min
        self._in_position_window = config.in_position_window
        self._acc_gain = (
            config.mass / config.force_constant if config.feedforward_acceleration else 0.0
        )
        #: Coulomb (N) and viscous (N s/m) friction for v > 0, then for v < 0; None: off.
        self._friction = (
            (
                config.friction_coulomb_positive,
                config.friction_viscous_positive,
                config.friction_coulomb_negative,
                config.friction_viscous_negative,
            )
            if config.feedforward_friction
            else None
        )
        #: Cogging force (N) at a position (m); None: no cogging feedforward.
        self._cogging_force = None
        if config.feedforward_cogging:
            self._cogging_force = CoggingTable(
                config.cogging_amplitudes,
                config.cogging_harmonics,
                config.cogging_phases,
                config.electrical_cycle,
                config.cogging_table_size,
            ).force
        self._compensate = (
            config.disturbance_compensation and self._estimator.estimates_disturbance
        )
        self._window_steps = _periods(config.in_position_time, self._h)
        self._frozen_distance = config.encoder_frozen_distance
        self._frozen_steps = _periods(config.encoder_frozen_time, self._h)
        #: |current| (A) a resting wagon cannot hold against: 1.5 x static friction and
        #: the cogging the servo believes in.
        self._unexplained_current = (
            1.5 * (config.static_friction + sum(config.cogging_amplitudes)) / config.force_constant
        )
        self._timeout_steps = _periods(config.encoder_timeout, self._h)
        self._amplifier_tolerance = config.amplifier_current_tolerance
        self._amplifier_periods = config.amplifier_fault_periods

    def reconfigure(self, config: ServoConfig) -> None:
        """Swap in a new snapshot whose read-only fields are unchanged (between periods)."""
        changed = [
            name
            for name in READ_ONLY_PARAMETERS
            if getattr(config, name) != getattr(self._config, name)
        ]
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
        try:
            profile = self._checker.check_fields(request)
            if self._last_step is None:
                raise CommandRejected(
                    Reason.NOT_READY, 'no encoder sample yet: the servo is not running'
                )
            if self._fault is not Fault.NONE and profile is not Profile.STOP:
                raise CommandRejected(
                    Reason.FAULT_ACTIVE,
                    f'servo in fault ({self._fault.name}); send STOP to clear it',
                )
            now = self._last_step if current_step is None else current_step
            start_step = max(request.start_step, self._last_step + 1)
            limits, capped = self._checker.limits_for(request, profile)
            messages = []
            if capped:
                messages.append('capped at the rig maximum: ' + ', '.join(capped))
            if 0 < request.start_step <= now:
                messages.append(
                    f'start step {request.start_step} already passed (now {now}); starts late'
                )
            if profile is Profile.STOP:
                return self._submit_stop(request, start_step, limits, messages)
            if request.move_id in [m.request.move_id for m in self._queue] or (
                self._move is not None and request.move_id == self._move_id
            ):
                raise CommandRejected(
                    Reason.DUPLICATE_ID,
                    f'move_id {request.move_id} is '
                    'already active or queued: give each command its own id',
                )
            kept = [m for m in self._queue if m.start_step < start_step]
            start = self._reference_at(start_step, kept)
            plan = self._checker.plan(request, profile, start, limits)
        except CommandRejected as rejected:
            return CommandResponse(
                request.move_id, CommandResult.REJECTED, rejected.reason, rejected.message
            )
        superseded = [m.request.move_id for m in self._queue if m.start_step >= start_step]
        if superseded:
            messages.append(f'supersedes queued moves {superseded}')
        if start.velocity != 0.0 or start.acceleration != 0.0:
            messages.append(
                f'replanned from {start.velocity:.6g} m/s, {start.acceleration:.6g} m/s^2'
            )
        self._queue = kept + [_PlannedMove(request, plan, start_step)]
        return self._accepted(request, capped, messages)

    def _submit_stop(
        self, request: MoveRequest, start_step: int, limits: MotionLimits, messages: list[str]
    ) -> CommandResponse:
        self._queue.clear()
        messages.insert(0, 'pending moves cleared')
        if self._fault is not Fault.NONE:
            self._fault_clear_requested = True
            messages.append(
                'the fault clears at the next period (and latches again if its cause persists)'
            )
        else:
            start = self._reference_at(start_step, [])
            if start.velocity != 0.0 or start.acceleration != 0.0:
                plan = stop(start, limits)
                self._queue.append(_PlannedMove(request, plan, start_step))
                messages.append(
                    f'stopping from {start.velocity:.6g} m/s in '
                    f'{plan.duration * 1e3:.1f} ms at {plan.final_position:.6f} m'
                )
        return self._accepted(request, [], messages)

    @staticmethod
    def _accepted(request: MoveRequest, capped: list[str], messages: list[str]) -> CommandResponse:
        reason = Reason.LIMIT_CAPPED if capped else Reason.NONE
        return CommandResponse(
            request.move_id, CommandResult.ACCEPTED, reason, '; '.join(messages)
        )

    def _reference_at(self, step: int, queued: list[_PlannedMove]) -> KinematicState:
        """The reference state at a step (this one or a later), given the moves queued
        before it."""
        move = queued[-1] if queued else self._move
        if move is None:
            return KinematicState(self._hold_position)
        position, velocity, acceleration, _ = move.profile.sample(
            (step - move.start_step) * self._h
        )
        return KinematicState(position, velocity, acceleration)

    # ---------------------------------------------------------------- control step
    def update(
        self,
        step: int,
        encoder_ticks: int,
        encoder_ok: bool = True,
        air_pressure: float | None = None,
        amplifier_ready: bool = True,
        current_monitor: float | None = None,
        applied_step: int = -1,
        acceleration: float | None = None,
    ) -> ServoCycle:
        """Run the control step of sample period ``step`` from the latched inputs.

        encoder_ticks, encoder_ok: the counter and its signal status.  air_pressure: the
        supply pressure in force (Pa absolute); NaN: its readings were lost (treated as
        below air_pressure_min); None: no such sensor.  amplifier_ready, current_monitor:
        the amplifier's ready line and current monitor (A) at the sample instant, the end
        of the previous period; None: not wired (no check).  applied_step: the step whose
        command drove that period (-1: none yet, 0 A enabled), which the monitor is held
        against.  acceleration: the wagon's accelerometer (m/s^2, the mean over the period
        just ended); NaN or None: none -- which a servo that fuses it
        (kalman_acceleration_noise) takes as a lost sensor signal.  Steps must increase; a
        gap is periods without a sample (see the module docstring).
        """
        measured = encoder_ticks * self._resolution
        last_step = self._last_step
        if last_step is None or step != last_step + 1 or self._fault_clear_requested:
            self._advance_time_base(step, measured)
        self._last_step = step
        take_acceleration = self._take_acceleration
        sensed = True
        if take_acceleration is not None:
            sensed = acceleration is not None and math.isfinite(acceleration)
            take_acceleration(acceleration if sensed else None)
        driving = self._supervise_inputs(
            step, encoder_ok, air_pressure, amplifier_ready, current_monitor, applied_step, sensed
        )
        p_ref, v_ref, a_ref, j_ref = self._reference(step)
        self._watch_counter(encoder_ticks, p_ref)
        if self._gain_table is not None:
            self._schedule(driving)
        estimated_position, estimated_velocity, disturbance = self._estimate(measured)
        e_p = (estimated_position if self._position_feedback_estimated else measured) - p_ref
        e_v = estimated_velocity - v_ref
        i_acc, i_fric, i_cog = self._feedforward(p_ref, v_ref, a_ref, j_ref)
        i_ff = i_acc + i_fric + i_cog
        # Supervision first, so that the period that detects a fault outputs nothing.  The
        # output stays on without a fault and during an air-pressure fault's stop.  The
        # following error is the encoder's, whatever position the feedback acts on.
        following_error = measured - p_ref
        if driving and (
            abs(following_error) > self._following_error_limit
            or self._reference_travel > self._frozen_distance
            or self._pushing_steps >= self._frozen_steps
        ):
            self._supervision_fault(step, following_error)
            driving = False
        if driving:
            i_fb, i_comp, command, saturated = self._feedback(e_p, e_v, i_ff, disturbance)
        else:
            i_fb, i_comp, command, saturated = 0.0, 0.0, 0.0, False
        self._output(step, measured, command, driving, command - i_fric - i_cog)
        target, in_position = self._in_position(measured)
        return ServoCycle(
            step,
            self._move_id,
            self._state,
            p_ref,
            v_ref,
            a_ref,
            j_ref,
            measured,
            estimated_position,
            estimated_velocity,
            disturbance,
            -e_p,
            -e_v,
            self._integral,
            i_acc,
            i_fric,
            i_cog,
            i_comp,
            i_fb,
            command,
            saturated,
            driving,
            encoder_ticks,
            encoder_ok,
            amplifier_ready,
            math.nan if current_monitor is None else current_monitor,
            applied_step,
            math.nan if acceleration is None else acceleration,
            in_position,
            self._fault,
            target,
        )

    def _advance_time_base(self, step: int, measured: float) -> None:
        """The rare cases of the time base: the first step starts the estimator at the
        measured position (m), a gap coasts over the missed periods, a fault-clear
        request is served."""
        last_step = self._last_step
        if last_step is None:
            self._hold_position = measured
            self._estimator.reset(measured)
        elif step != last_step + 1:
            if step <= last_step:
                raise ValueError(f'servo steps must increase: {last_step} -> {step}')
            self._coast(step, step - last_step - 1)
        if self._fault_clear_requested:
            if self._fault is not _NO_FAULT:
                self._clear_fault(measured)
            self._fault_clear_requested = False

    def _supervise_inputs(
        self,
        step: int,
        encoder_ok: bool,
        air_pressure: float | None,
        amplifier_ready: bool,
        current_monitor: float | None,
        applied_step: int,
        accelerometer_ok: bool = True,
    ) -> bool:
        """Check the encoder signal (and the accelerometer's, where it is fused), the
        amplifier against what was sent and the air supply; latch what they show.
        Returns whether the output drives this period."""
        driving = self._fault is _NO_FAULT or self._fault is _AIR_PRESSURE
        if not encoder_ok and driving:
            self._enter_fault(Fault.ENCODER, step, 'encoder signal lost: output off')
            driving = False
        if not accelerometer_ok and driving:
            self._enter_fault(
                Fault.ENCODER, step, 'no accelerometer reading (it is fused): output off'
            )
            driving = False
        if current_monitor is not None and driving:
            sent = _POWER_UP if applied_step < 0 else self._sent.get(applied_step)
            driven = self._driven
            if sent is not None:
                driven.append(sent[0] if sent[1] else 0.0)
            if sent is not None and sent[1]:  # (the monitor shows a period we drove)
                tolerance = self._amplifier_tolerance
                if (
                    amplifier_ready
                    and min(driven) - tolerance <= current_monitor <= max(driven) + tolerance
                ):
                    self._amplifier_off_samples = 0
                else:
                    self._amplifier_off_samples += 1
                    if self._amplifier_off_samples >= self._amplifier_periods:
                        self._amplifier_fault(step, amplifier_ready, current_monitor, sent[0])
                        driving = False
        if (
            air_pressure is not None
            and not air_pressure >= self._air_pressure_min
            and self._air_pressure_min > 0.0
            and self._fault is _NO_FAULT
        ):
            self._stop_for_air_pressure(step, air_pressure)
        return driving

    def _reference(self, step: int) -> tuple[float, float, float, float]:
        """The reference position, velocity, acceleration and jerk at step (m, m/s, m/s^2,
        m/s^3): a queued move takes over at its start step; a finished one holds."""
        queue = self._queue
        if queue and queue[0].start_step <= step and self._fault is _NO_FAULT:
            self._move = queue.pop(0)
            self._move_id = self._move.request.move_id
            self._state = MotionState.MOVING
        move = self._move
        if move is None:
            return self._hold_position, 0.0, 0.0, 0.0
        profile = move.profile
        t = (step - move.start_step) * self._h
        reference = profile.sample_values(t)
        if t >= profile.duration:
            self._hold_position = profile.final_position
            self._move = None
            if self._fault is _NO_FAULT:
                self._state = MotionState.SETTLING
        return reference

    def _watch_counter(self, encoder_ticks: int, p_ref: float) -> None:
        """Frozen counter: how far the reference moved since the count last changed, and
        for how many samples since then the current pushed harder than the wagon holds."""
        if encoder_ticks != self._last_ticks:
            self._last_ticks = encoder_ticks
            self._reference_travel = 0.0
            self._pushing_steps = 0
        else:
            self._reference_travel += abs(p_ref - self._last_reference)
            if abs(self._last_command) > self._unexplained_current:
                self._pushing_steps += 1
            else:
                self._pushing_steps = 0
        self._last_reference = p_ref

    def _schedule(self, driving: bool) -> None:
        """standstill_poles_hz: once the servo has stood in position for
        standstill_delay, walk through the family to the standstill set over
        standstill_blend_time (whole periods per set, at least one: the walk takes up to
        BLEND_POINTS - 1 periods less); a move (or a fault) goes back to the moving set
        at once.
        The integral state is rescaled at each change so that its current is unchanged
        (bumpless); the estimator takes the same point of its own family."""
        if self._state is _STANDSTILL:
            self._standstill_steps += 1
            blended = self._standstill_steps - self._standstill_delay_steps
            index = (
                0
                if blended <= 0
                else min(BLEND_POINTS - 1, 1 + (blended - 1) // self._blend_steps)
            )
        else:
            self._standstill_steps = index = 0
        if index == self._schedule_index:
            return
        assert self._gain_table is not None  # (update calls this only with one)
        new = self._gain_table[index]
        if driving:
            self._integral *= self._gains[2] / new[2]
        self._gains = new
        self._estimator.schedule(index / (BLEND_POINTS - 1))
        self._schedule_index = index

    def _feedforward(
        self, p_ref: float, v_ref: float, a_ref: float, j_ref: float
    ) -> tuple[float, float, float]:
        """Acceleration, friction and cogging feedforward (A) for the period the current
        will drive: with the output delay that is k+1, so the reference moves on one."""
        if self._delay:
            h = self._h
            p_ff = p_ref + h * (v_ref + h * (0.5 * a_ref + h * j_ref / 6.0))
            v_ff = v_ref + h * (a_ref + 0.5 * h * j_ref)
            a_ff = a_ref + h * j_ref
        else:
            p_ff, v_ff, a_ff = p_ref, v_ref, a_ref
        force_constant = self._force_constant
        i_fric = 0.0
        if v_ff != 0.0 and self._friction is not None:
            coulomb_positive, viscous_positive, coulomb_negative, viscous_negative = self._friction
            if v_ff > 0.0:
                force = coulomb_positive + viscous_positive * v_ff
            else:
                force = -coulomb_negative + viscous_negative * v_ff
            i_fric = force / force_constant
        i_cog = 0.0
        if self._cogging_force is not None:
            i_cog = self._cogging_force(p_ff) / force_constant
        return self._acc_gain * a_ff, i_fric, i_cog

    def _feedback(
        self, e_p: float, e_v: float, i_ff: float, disturbance: float
    ) -> tuple[float, float, float, bool]:
        """State feedback with integral action, disturbance compensation and saturation:
        (feedback A, compensation A, command A, saturated).  The integral winds only while
        the command is not saturated."""
        integral = self._integral
        l1, l2, l3 = self._gains
        i_fb = -(l1 * e_p + l2 * e_v + l3 * integral)
        total = i_ff + i_fb
        i_comp = 0.0
        if self._compensate:
            i_comp = disturbance / self._force_constant
            total += i_comp
            i_fb += i_comp
        limit = self._current_limit
        if abs(total) > limit:
            return i_fb, i_comp, math.copysign(limit, total), True
        self._integral = integral - (
            self._h * e_p + self._half_h2 * e_v + self._int_c * (total - i_ff - i_comp)
        )
        return i_fb, i_comp, total, False

    def _output(
        self, step: int, measured: float, command: float, driving: bool, model_current: float
    ) -> None:
        """Send the command: the estimator takes the measurement (m) and the model current
        (A) of the period it now knows; the monitor keeps what was sent."""
        self._advance(measured, self._last_model_current if self._delay else model_current)
        sent = self._sent
        sent[step] = (command, driving)
        sent.pop(step - _SENT_KEPT, None)
        self._last_command, self._last_enable = command, driving
        self._last_model_current = model_current

    def _in_position(self, measured: float) -> tuple[float, bool]:
        """The target (m) and whether the wagon has been within in_position_window of it
        for in_position_time; a settling move ends there."""
        target = self._hold_position if self._move is None else self._move.profile.final_position
        if abs(target - measured) <= self._in_position_window:
            self._in_position_steps += 1
        else:
            self._in_position_steps = 0
        in_position = self._in_position_steps >= self._window_steps
        if in_position and self._state is _SETTLING:
            self._state = _STANDSTILL
        return target, in_position

    def encoder_timeout(self, periods: int) -> bool:
        """No encoder sample for periods sample periods (the node's wall-clock watchdog):
        latch the encoder fault, output off, if periods reach encoder_timeout.  Returns
        True when the fault latched now; the caller then switches the output off."""
        if periods < self._timeout_steps or not (
            self._fault is _NO_FAULT or self._fault is _AIR_PRESSURE
        ):
            return False
        self._enter_fault(
            Fault.ENCODER,
            (self._last_step or 0) + periods,
            f'no encoder sample for {periods} periods '
            f'({periods * self._h * 1e3:.1f} ms): output off',
        )
        self._last_command, self._last_enable = 0.0, False
        return True

    def _coast(self, step: int, missed: int) -> None:
        """Periods without a sample before step: the estimator predicts them with the
        current held; as many as encoder_timeout are an encoder fault."""
        self.missed_periods += missed
        self._estimator.coast(self._last_model_current, missed)
        if missed >= self._timeout_steps and (
            self._fault is _NO_FAULT or self._fault is _AIR_PRESSURE
        ):
            self._enter_fault(
                Fault.ENCODER,
                step,
                f'no encoder sample for {missed} periods '
                f'({missed * self._h * 1e3:.1f} ms): output off',
            )

    def _amplifier_fault(self, step: int, ready: bool, monitor: float, expected: float) -> None:
        cause = (
            'the amplifier is not ready'
            if not ready
            else f'the current monitor reads {monitor:.3g} A where {expected:.3g} A was '
            'commanded'
        )
        self._enter_fault(
            Fault.AMPLIFIER,
            step,
            f'{cause} for {self._amplifier_off_samples} periods: output off',
        )

    def _supervision_fault(self, step: int, e_p: float) -> None:
        """The following-error or frozen-counter fault this step's values show."""
        if abs(e_p) > self._following_error_limit:
            self._enter_fault(
                Fault.FOLLOWING_ERROR,
                step,
                f'|position error| {abs(e_p):.3g} m above following_error_limit '
                f'{self._following_error_limit:g} m: output off',
            )
        elif self._reference_travel > self._frozen_distance:
            self._enter_fault(
                Fault.ENCODER,
                step,
                f'encoder counter frozen: the reference moved '
                f'{self._reference_travel * 1e6:.1f} um since the count last '
                'changed: output off',
            )
        else:
            self._enter_fault(
                Fault.ENCODER,
                step,
                f'encoder counter frozen: no count for {self._pushing_steps} '
                f'periods while the current ({self._last_command:.3g} A now) '
                'asked for more force than static friction and cogging hold: '
                'output off',
            )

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
        cause = (
            'the air-pressure readings stopped'
            if math.isnan(air_pressure)
            else f'air supply {air_pressure:.0f} Pa below air_pressure_min '
            f'{self._air_pressure_min:.0f} Pa'
        )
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
        self._hold_position = self._last_reference = measured  # no jump counts as travel
        self._integral = 0.0
        self._driven.clear()
