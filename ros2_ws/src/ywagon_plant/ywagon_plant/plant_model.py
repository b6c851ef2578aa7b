"""The emulated rig as a plain class: amplifier, motor, wagon dynamics, encoder, faults.

Eq. 4.9 of the thesis, m x'' = F_motor(i) - F_fric(x') - F_cog(x) - F_dis, integrated
with the classical 4th-order Runge-Kutta method over a fixed number of sub-steps per
sample period.  (Fourth order, not Heun's second: the encoder quantises the position
at 0.5 um, and in a closed loop a count that flips at one sample changes the rest of
the run; RK4's error at 10 sub-steps, ~1e-11 m, makes that rare enough for the step
metrics not to depend on the sub-step, see test_plant_convergence.)  The current
reference is held over the period (zero-order hold, like the CMOT's DAC); with an
output delay the previous reference holds until the delay has passed, and the period
is integrated in two segments split exactly there (a delay of more than a period takes
its whole periods from a history of the references).

Stick-slip follows Karnopp: when the velocity reaches zero (or a small band around it)
and the force needed to hold the wagon is below breakaway, the wagon sticks, and it
stays exactly still until that force exceeds breakaway -- or, with a presliding
distance (ball guides' elastic micro-motion before they roll), a stuck wagon hangs on
a spring and damper to where it stuck, the spring holding the force it stuck with, and
slides when their force exceeds breakaway.  Sticking is decided per
sub-step, so it cannot chatter: a stuck wagon needs more than the breakaway force to
move, a sliding one must come to rest to stick.  Within a sliding sub-step no stage
velocity may pass zero against the motion (Coulomb friction cannot push back).

The sub-steps run in numba kernels (ywagon_plant.kernels).  They step the wagon alone
whenever no coupled body is modelled, else with a flexible payload on the wagon and a
moving frame (mass on a spring-damper, or a prescribed motion).  Coordinates: x is the
wagon against the frame (what the scale measures, and what the friction and cogging
see), q the payload against the wagon, s the frame against the floor.  With F the
force the frame exerts on the wagon (motor - friction - cogging - F_dis), P the
payload spring force and G the frame mount force:

    x'' = (F + P) / m_w + (F + G) / M - s_prescribed''
    q'' = -P / m_p - (F + P) / m_w
    s'' = -(F + G) / M

Forces known in advance for a period (motor force through the current loop, force
ripple along the predicted path, F_dis(t)) are sampled at the sub-step instants and
midpoints before the kernel runs; slowly varying ones (cable chain, pad contact) are
folded into the period's friction law.  A sub-model that is off does no work per
sub-step.

Step API: ``latch()`` reads the encoder at the current sample instant k; ``update(i)``
applies the reference of step k for one period and returns the truth at k+1.
``schedule_fault(step, kind, inject)`` injects or clears a fault at a sample instant.
"""

from __future__ import annotations

import bisect
import collections
import itertools
import math
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

from ywagon_plant.air_supply import AirSupply
from ywagon_plant.amplifier import Amplifier
from ywagon_plant.bearings import WagonYaw
from ywagon_plant.config import PlantConfig
from ywagon_plant.disturbances import Disturbances
from ywagon_plant.faults import FaultKind
from ywagon_plant.forces import MotorForce, cogging, force_ripple
from ywagon_plant.kernels import (
    FORCE_COLUMNS,
    FRAME_COLUMNS,
    State,
    advance_period,
    drive_array,
    entry_point,
    initial_state,
    model_array,
    segment_drive,
)
from ywagon_plant.noise import GaussianNoise

#: kernels.segment_drive's disturbance when the rig has no F_dis.
_NO_FORCES = np.zeros(0)


_ENCODER_FAULTS = frozenset((FaultKind.ENCODER_SIGNAL_LOST, FaultKind.ENCODER_FROZEN))


class LatchedInputs(NamedTuple):
    """What the CMOT latches at a sample instant: the encoder counter and its signal
    status, the amplifier's ready line and current monitor (A, the actual current at
    the instant: the end of the period that just passed) and, on a rig with one, the
    accelerometer (m/s^2, the mean over that period; NaN: none)."""

    step: int
    ticks: int
    signal_ok: bool = True
    amplifier_ready: bool = True
    current: float = 0.0
    acceleration: float = math.nan


@dataclass(slots=True)
class PlantSample:
    """The rig's true state at a sample instant (SI units).

    A slotted class rather than a named tuple: the host reads every field of every
    sample, and slot reads are about twice as fast as a named tuple's.  Treat it as
    immutable: the plant keeps the sample it returned as its state at that instant.
    """

    step: int
    position: float
    velocity: float
    acceleration: float
    current: float
    motor_force: float
    friction_force: float
    cogging_force: float
    disturbance_force: float
    payload_displacement: float
    scale_displacement: float
    encoder_offset: float
    stuck: bool
    reference_late: bool = False


@dataclass(frozen=True)
class _Segment:
    """Part of a sample period under one reference: substeps of dt, from start (s)."""

    substeps: int
    dt: float
    start: float
    new_reference: bool

    @cached_property
    def offset_times(self) -> tuple[float, ...]:
        """Times of the sub-step starts, midpoints and ends after the sample instant (s)."""
        return tuple(self.start + 0.5 * self.dt * k for k in range(2 * self.substeps + 1))

    @cached_property
    def offsets(self) -> np.ndarray:
        """offset_times as the drive kernel reads them."""
        return np.array(self.offset_times)


def delay_split(config: PlantConfig) -> tuple[int, float]:
    """output_delay as (whole sample periods, the rest within a period, s)."""
    whole = math.floor(config.output_delay / config.sample_period)
    rest = config.output_delay - whole * config.sample_period
    if rest < 1e-12 * config.sample_period:
        rest = 0.0
    return whole, rest


def _segments(config: PlantConfig) -> tuple[_Segment, ...]:
    """The period split where the delayed reference changes, the sub-steps shared in
    proportion."""
    period, substeps = config.sample_period, config.substeps
    _, delay = delay_split(config)
    if delay == 0.0:
        return (_Segment(substeps, period / substeps, 0.0, True),)
    before = max(1, round(substeps * delay / period))
    after = max(1, substeps - before)
    return (
        _Segment(before, delay / before, 0.0, False),
        _Segment(after, (period - delay) / after, delay, True),
    )


def _sub_step_triples(samples: list[float]) -> list[tuple[float, float, float]]:
    """(start, midpoint, end) of each sub-step from samples at every half sub-step."""
    return list(zip(samples[0:-1:2], samples[1::2], samples[2::2]))


class WagonPlant:
    """Fixed-step emulation of one axis; deterministic for a given command sequence."""

    def __init__(self, config: PlantConfig) -> None:
        self._config = config
        self._period = config.sample_period
        self._segments = _segments(config)
        self._motor = MotorForce(config)
        self._amplifier = Amplifier(config, tuple(0.5 * s.dt for s in self._segments))
        self._cogging = cogging(config)
        self._ripple = force_ripple(config)
        self._disturbances = Disturbances(config)
        self._air = AirSupply(config) if config.air_bearings else None
        self._yaw = (
            WagonYaw(config, tuple(s.substeps * s.dt for s in self._segments))
            if config.motor_force_offset != 0.0
            else None
        )
        self._time_varying_drive = (
            not self._amplifier.ideal or bool(self._ripple) or self._disturbances.has_force
        )
        # one drive force for the whole period: the kernel then reads no drive rows
        self._constant_drive = (
            not self._time_varying_drive
            and len(self._segments) == 1
            and not self._disturbances.has_frame_motion
        )
        self._sampled_sub_models = (
            self._disturbances.has_frame_motion or self._disturbances.has_force
        )
        self._resolution = config.encoder_resolution
        self._current_noise = GaussianNoise(config.current_noise, config.noise_seed, 'current')
        self._encoder_noise = GaussianNoise(config.encoder_noise, config.noise_seed, 'encoder')
        self._accelerometer_noise = GaussianNoise(
            config.accelerometer_noise, config.noise_seed, 'accelerometer'
        )
        self._accelerometer = config.accelerometer
        self._accelerometer_bias = config.accelerometer_bias  # m/s^2
        self._inertial_velocity: float | None = None  # m/s, at the last instant
        self._accelerometer_sensitivity = 1.0 + config.accelerometer_scale_error
        #: the output filter's pole per period (0: no filter) and its output, m/s^2
        self._accelerometer_pole = (
            math.exp(-2.0 * math.pi * config.accelerometer_bandwidth * self._period)
            if config.accelerometer_bandwidth > 0.0
            else 0.0
        )
        self._filtered_acceleration = 0.0
        self._acceleration_reading = math.nan  # m/s^2, latched with the counter
        # the kernel's arrays (ywagon_plant.kernels)
        self._model = model_array(
            config, self._cogging, self._constant_drive, self._disturbances.has_frame_motion
        )
        self._drive = drive_array([s.dt for s in self._segments for _ in range(s.substeps)])
        self._state = initial_state(config.initial_position, self._model)
        self._advance_period = entry_point(
            advance_period, self._state, self._drive, self._model, 0.0, 0.0
        )
        # (the arguments stand for their types: the currents are a float array too)
        self._segment_kernel = entry_point(
            segment_drive,
            self._drive,
            0,
            self._segments[0].offsets,
            self._motor.law,
            self._ripple.terms,
            0.0,
            0.0,
            0.0,
            self._segments[0].offsets,
            _NO_FORCES,
        )
        self._step = 0
        # the references of the last periods, newest last: the period's new one is
        # whole delay periods old, the one before it holds until the rest has passed
        self._delay_periods = delay_split(config)[0]
        self._references = collections.deque(
            [0.0] * (self._delay_periods + 2), maxlen=self._delay_periods + 2
        )
        self._motor_force = 0.0
        # faults and encoder
        self._pending: list[tuple[int, int, FaultKind, bool]] = []
        self._sequence = itertools.count()
        self._active: set[FaultKind] = set()
        self._output_disabled = self._signal_lost = False
        self._watchdog_tripped = False
        self._reference_late = False
        self._held_ticks: int | None = None
        self._lost_ticks = 0
        self._encoder_offset = 0.0 if self._yaw is None else self._yaw.encoder_offset  # m
        self._enter_instant(
            config.initial_position,
            0.0,
            0.0,
            0.0,
            float(self._state[State.COGGING]),
            0.0,
            0.0,
            bool(self._state[State.STUCK]),
        )

    # --------------------------------------------------------------- read-out
    @property
    def config(self) -> PlantConfig:
        """The configuration in use."""
        return self._config

    @property
    def step(self) -> int:
        """Index of the current sample instant."""
        return self._step

    @property
    def faults(self) -> frozenset[FaultKind]:
        """The faults active at the current sample instant."""
        return frozenset(self._active)

    @property
    def air_pressure(self) -> float | None:
        """Absolute supply pressure of the air pads (Pa); None for a rig without them."""
        return None if self._air is None else self._air.pressure

    def truth(self) -> PlantSample:
        """True state at the current sample instant."""
        return self._truth

    def latch(self) -> LatchedInputs:
        """The encoder counter (its faults applied) and the amplifier's ready line and
        current monitor at the current sample instant.

        Without a hold the counter is the scale count shifted by the (signed) counts lost
        while an earlier encoder fault held it.  The amplifier is ready when its output
        is ready unless its output stage is held off (an AMPLIFIER_DISABLED fault, or the
        reference watchdog: see trip_reference_watchdog) -- whatever the enable line says.
        """
        held = self._held_ticks
        ticks = held if held is not None else self._scale_count + self._lost_ticks
        # tuple.__new__: a named tuple's own constructor costs twice as much
        return tuple.__new__(
            LatchedInputs,
            (
                self._step,
                ticks,
                not self._signal_lost,
                not self._output_disabled,
                self._amplifier.current,
                self._acceleration_reading,
            ),
        )

    def _enter_instant(
        self,
        position: float,
        velocity: float,
        acceleration: float,
        friction_force: float,
        cogging_force: float,
        payload_displacement: float,
        frame_displacement: float,
        stuck: bool,
    ) -> PlantSample:
        """Make the wagon state (SI units) that of instant self._step: scale, faults, truth.

        The scale count is floor((x + head offset + jitter) / resolution); frame_displacement is s
        without the prescribed frame motion, payload_displacement q (with what has slipped).
        """
        offset = self._encoder_offset
        jitter = self._encoder_noise.sample() if self._encoder_noise else 0.0
        self._scale_count = math.floor((position + offset + jitter) / self._resolution)
        if self._pending:
            self._apply_due_faults()
        step, disturbance = self._step, 0.0
        if self._sampled_sub_models:
            time, disturbances = step * self._period, self._disturbances
            if disturbances.has_frame_motion:
                frame_displacement += disturbances.frame_displacement(time)
            if disturbances.has_force:
                disturbance = disturbances.force(time)
        if self._accelerometer:
            self._acceleration_reading = self._read_accelerometer(velocity)
        self._truth = truth = PlantSample(
            step,
            position,
            velocity,
            acceleration,
            self._amplifier.current,
            self._motor_force,
            friction_force,
            cogging_force,
            disturbance,
            payload_displacement,
            frame_displacement,
            offset,
            stuck,
            self._reference_late,
        )
        return truth

    def _read_accelerometer(self, velocity: float) -> float:
        """The accelerometer at this instant (m/s^2): the wagon's mean inertial
        acceleration over the period just ended -- its velocity against the frame (m/s)
        plus the frame's against the floor, compliant and prescribed -- through the
        sensor's first-order filter (exact for a constant acceleration over the period;
        at rest before the first instant), times its sensitivity, with the bias and the
        noise.  At the first instant, with no period before it, the bias and noise."""
        inertial = velocity + float(self._state[State.U])
        if self._disturbances.has_frame_motion:
            inertial += self._disturbances.frame_velocity(self._step * self._period)
        previous, self._inertial_velocity = self._inertial_velocity, inertial
        reading = self._accelerometer_bias
        if previous is not None:
            mean = (inertial - previous) / self._period
            pole = self._accelerometer_pole
            self._filtered_acceleration = pole * self._filtered_acceleration + (1.0 - pole) * mean
            reading += self._accelerometer_sensitivity * self._filtered_acceleration
        if self._accelerometer_noise:
            reading += self._accelerometer_noise.sample()
        return reading

    # --------------------------------------------------------------- faults
    def schedule_fault(self, step: int, kind: FaultKind, inject: bool = True) -> None:
        """Inject (or clear) a fault at sample instant step; at once if step <= self.step.

        A fault at instant k shows in the latch at k and acts on the period from k on.
        Raises ValueError for an air-pressure fault on a rig without air bearings.
        """
        kind = FaultKind(kind)
        if kind is FaultKind.AIR_PRESSURE_LOSS and self._air is None:
            raise ValueError('this rig has no air bearings (air_bearings is false)')
        bisect.insort(self._pending, (step, next(self._sequence), kind, inject))
        self._apply_due_faults()

    def _apply_due_faults(self) -> None:
        while self._pending and self._pending[0][0] <= self._step:
            _, _, kind, inject = self._pending.pop(0)
            holding = bool(self._active & _ENCODER_FAULTS)
            if inject:
                self._active.add(kind)
            else:
                self._active.discard(kind)
            if kind is FaultKind.AIR_PRESSURE_LOSS:
                assert self._air is not None  # (schedule_fault refuses it without air)
                self._air.supply_on = not inject
            self._output_disabled = (
                FaultKind.AMPLIFIER_DISABLED in self._active or self._watchdog_tripped
            )
            self._signal_lost = FaultKind.ENCODER_SIGNAL_LOST in self._active
            if not holding and self._active & _ENCODER_FAULTS:
                self._held_ticks = self._scale_count + self._lost_ticks
            elif holding and not self._active & _ENCODER_FAULTS:
                assert self._held_ticks is not None  # (set when the holding began)
                self._lost_ticks = self._held_ticks - self._scale_count
                self._held_ticks = None

    def trip_reference_watchdog(self, tripped: bool) -> None:
        """The amplifier's watchdog: no current reference came for too long (tripped: the
        output stage off from this instant, the ready line low) or references came back."""
        self._watchdog_tripped = tripped
        self._output_disabled = tripped or FaultKind.AMPLIFIER_DISABLED in self._active

    @property
    def watchdog_tripped(self) -> bool:
        """True while the reference watchdog holds the output stage off."""
        return self._watchdog_tripped

    # --------------------------------------------------------------- one period
    def update(
        self, current_reference: float, amplifier_enable: bool = True, reference_late: bool = False
    ) -> PlantSample:
        """Apply the current reference (A) for one sample period; return the new truth.

        amplifier_enable false (the servo's enable line) or an AMPLIFIER_DISABLED fault
        switch the output stage off at once, for the whole period.  reference_late: the
        reference is the one held from an earlier period, its answer having come late
        (wall clock); it is noted in the truth of the period's end.
        """
        self._reference_late = reference_late
        references = self._references
        references.append(self._amplifier.reference(current_reference))
        delay = self._delay_periods
        reference, held = references[-1 - delay], references[-2 - delay]
        if self._current_noise:
            noise = self._current_noise.sample()
            reference, held = reference + noise, held + noise
        output_on = amplifier_enable and not self._output_disabled
        if self._constant_drive:
            force = self._motor.force(reference) if output_on else 0.0
            self._amplifier.current = reference if output_on else 0.0
            self._motor_force = force
            if self._yaw is not None:
                segment = self._segments[0]
                self._yaw.advance(force, segment.substeps * segment.dt)
        else:
            force = 0.0
            self._fill_drive(reference, held, output_on)
        if self._yaw is not None:
            self._encoder_offset = self._yaw.encoder_offset
        (
            position,
            velocity,
            friction_force,
            cogging_force,
            payload_displacement,
            frame_displacement,
            stuck,
        ) = self._advance_period(
            self._state,
            self._drive,
            self._model,
            0.0 if self._air is None else self._air.advance(),
            force,
        )
        self._step += 1
        return self._enter_instant(
            position,
            velocity,
            (velocity - self._truth.velocity) / self._period,
            friction_force,
            cogging_force,
            payload_displacement,
            frame_displacement,
            stuck,
        )

    def _fill_drive(self, reference: float, held: float, output_on: bool) -> None:
        """The drive rows of the period's sub-steps, segment by segment (held: the
        reference before the delay's rest has passed); advances the yaw."""
        x_start, v_start = self._truth.position, self._truth.velocity
        period_start = self._step * self._period
        row = 0
        for segment in self._segments:
            segment_reference = reference if segment.new_reference else held
            mean_motor_force = self._segment_drive(
                segment, row, segment_reference, output_on, period_start, x_start, v_start
            )
            if self._disturbances.has_frame_motion:
                self._drive[row : row + segment.substeps, FRAME_COLUMNS] = self._frame_drive(
                    segment, period_start
                )
            if self._yaw is not None:
                self._yaw.advance(mean_motor_force, segment.substeps * segment.dt)
            row += segment.substeps

    def _segment_drive(
        self,
        segment: _Segment,
        first_row: int,
        reference: float,
        output_on: bool,
        period_start: float,
        x_start: float,
        v_start: float,
    ) -> float:
        """Fill the segment's drive rows from first_row on (kernels.segment_drive); return
        the mean motor force over it (N).

        The drive is the motor force (with the force ripple along the path predicted from
        the period's start) minus F_dis: everything but friction and cogging.
        """
        if not self._time_varying_drive:
            force = self._motor.force(reference) if output_on else 0.0
            self._amplifier.current = reference if output_on else 0.0
            self._motor_force = force
            self._drive[first_row : first_row + segment.substeps, FORCE_COLUMNS] = force
            return force
        currents = self._amplifier.currents(
            reference, 2 * segment.substeps, 0.5 * segment.dt, v_start, output_on
        )
        disturbance = _NO_FORCES
        if self._disturbances.has_force:
            force_at = self._disturbances.force
            disturbance = np.array([force_at(period_start + t) for t in segment.offset_times])
        mean, self._motor_force = self._segment_kernel(
            self._drive,
            first_row,
            currents,
            self._motor.law,
            self._ripple.terms,
            x_start,
            v_start,
            0.5 * self._truth.acceleration,
            segment.offsets,
            disturbance,
        )
        return mean

    def _frame_drive(self, segment: _Segment, period_start: float) -> tuple | list:
        """(start, midpoint, end) prescribed frame acceleration of each sub-step (m/s^2)."""
        acceleration = self._disturbances.frame_acceleration
        return _sub_step_triples([acceleration(period_start + t) for t in segment.offset_times])
