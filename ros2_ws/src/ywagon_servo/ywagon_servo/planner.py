"""Third-order (jerk-limited) reference trajectories, as the CMOT's planner makes them.

A profile is a start state (position, velocity, acceleration) and a list of segments of
constant jerk; sampling it integrates the cubic polynomials exactly.  Units: m, m/s,
m/s^2, m/s^3, s.  The planners:

* :func:`rest_to_rest`: the time-optimal move between two rest states under velocity,
  acceleration and jerk limits, for any distance (short moves reach neither the velocity
  nor the acceleration limit); closed form.
* :func:`to_rest`: from any state (a move being replanned) to rest at a target.
* :func:`stop`: from any state to rest as fast as the limits allow, wherever that is.
* :func:`constant_velocity`: like :func:`to_rest`, but the move must cruise at its
  velocity limit.
* :func:`cat_ear`: fast, slow at a given velocity over a position window, fast again,
  stop (the X-axis passing the camera, thesis Sec. 2.5.1).

Method for a start in motion (Notes)
------------------------------------
Every profile is built from *velocity changes*: the time-optimal way from a velocity and
acceleration (v, a) to a velocity v1 at zero acceleration, ramping the acceleration at the
jerk limit to a peak (held at the acceleration limit when needed) and back to zero.  A
move from a state to rest at a target is a change to a peak velocity v_p, an optional
cruise at v_p, and a change from v_p to zero; when the start acceleration already brakes
toward the target, a "dented" direct change covers the distances in between (see
:func:`_cover`).  The distance covered is monotonic in the free parameter on each of
these pieces, so it is met by a bracketed root search (Illinois, about 15 evaluations,
some 0.1-0.2 ms in Python: done when a command is accepted, never in the control step).
From rest this is the time-optimal double-S profile.  Over thousands of random replans
the unit tests find the durations equal to Ruckig's time-optimal ones (to 1e-6; where
Ruckig starts exactly on its velocity limit it is sometimes slower); time-optimality is
not proven for every start.  A start outside the limits (a move replanned with lower
limits) comes back inside them as fast as the jerk limit allows; they hold from then on.

References: L. Biagiotti and C. Melchiorri, Trajectory Planning for Automatic Machines
and Robots, Springer 2008, section 3.4 (the "double S" profile).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, NamedTuple, Sequence

_EPS = 2.220446049250313e-16  # float64 machine epsilon


class InfeasibleMove(ValueError):
    """The move cannot be planned within the limits and distances; the message says why."""


class MotionLimits(NamedTuple):
    """Velocity (m/s), acceleration (m/s^2) and jerk (m/s^3) limits, all positive."""

    velocity: float
    acceleration: float
    jerk: float

    def validate(self) -> None:
        """Raise ValueError unless every limit is finite and positive."""
        for name, value in self._asdict().items():
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'{name} limit must be finite and positive, got {value!r}')


class KinematicState(NamedTuple):
    """Position (m), velocity (m/s), acceleration (m/s^2)."""

    position: float
    velocity: float = 0.0
    acceleration: float = 0.0


class ReferenceSample(NamedTuple):
    """One sample of a reference trajectory."""

    position: float
    velocity: float
    acceleration: float
    jerk: float


@dataclass(frozen=True)
class Segment:
    """A stretch of constant jerk: duration (s) and jerk (m/s^3)."""

    duration: float
    jerk: float


def _advance(state: KinematicState, duration: float, jerk: float) -> KinematicState:
    p, v, a = state
    t = duration
    return KinematicState(
        p + t * (v + t * (a / 2.0 + t * jerk / 6.0)), v + t * (a + t * jerk / 2.0), a + t * jerk
    )


class JerkProfile:
    """A piecewise-constant-jerk trajectory; after its end it rests at final_position.

    Sampling is exact polynomial evaluation from each segment's start state, so the
    result does not drift with the number of samples.  A zero-jerk segment after the
    first whose start acceleration is zero to rounding (64 eps of the largest
    acceleration so far) starts at exactly zero acceleration: ramps up and down cancel
    only to rounding, and a cruise must neither drift nor look accelerated.
    """

    def __init__(
        self,
        start: KinematicState,
        segments: Sequence[Segment],
        final_position: float | None = None,
    ) -> None:
        self.segments = tuple(s for s in segments if s.duration > 0.0)
        state = KinematicState(*start)
        t = 0.0
        acceleration_scale = abs(state.acceleration)
        #: (start time, position, velocity, acceleration, jerk) of each segment.
        self._segment_starts: list[tuple[float, float, float, float, float]] = []
        for segment in self.segments:
            if (
                t > 0.0
                and segment.jerk == 0.0
                and state.acceleration != 0.0
                and abs(state.acceleration) <= 64.0 * _EPS * acceleration_scale
            ):
                state = state._replace(acceleration=0.0)
            self._segment_starts.append((t, *state, segment.jerk))
            state = _advance(state, segment.duration, segment.jerk)
            acceleration_scale = max(acceleration_scale, abs(state.acceleration))
            t += segment.duration
        self.duration = t
        self.start = KinematicState(*start)
        #: The rest state after the end; exact, not the accumulated polynomial value.
        self.final_position = state.position if final_position is None else final_position
        self._cursor = 0

    def sample(self, t: float) -> ReferenceSample:
        """Reference at time t (s) since the start; t may go back and forth."""
        return ReferenceSample._make(self.sample_values(t))

    def sample_values(self, t: float) -> tuple[float, float, float, float]:
        """sample(t) as a plain tuple, for the control step (cheaper than a named tuple)."""
        if t >= self.duration:
            return self.final_position, 0.0, 0.0, 0.0
        starts = self._segment_starts
        if t <= 0.0 or not starts:
            p, v, a = self.start
            jerk = starts[0][4] if starts else 0.0
            return p, v, a, jerk if t == 0.0 else 0.0
        index = self._cursor
        if starts[index][0] > t:
            index = 0
        last = len(starts) - 1
        while index < last and starts[index + 1][0] <= t:
            index += 1
        self._cursor = index
        t0, p, v, a, jerk = starts[index]
        dt = t - t0
        return (
            p + dt * (v + dt * (a / 2.0 + dt * jerk / 6.0)),
            v + dt * (a + dt * jerk / 2.0),
            a + dt * jerk,
            jerk,
        )

    def peak(self) -> tuple[float, float, float]:
        """Largest |velocity|, |acceleration| and |jerk| over the profile."""
        v_peak = abs(self.start.velocity)
        a_peak = abs(self.start.acceleration)
        j_peak = 0.0
        state = self.start
        for segment in self.segments:
            p, v, a = state
            j = segment.jerk
            end = _advance(state, segment.duration, j)
            v_peak = max(v_peak, abs(end.velocity))
            a_peak = max(a_peak, abs(end.acceleration))
            j_peak = max(j_peak, abs(j))
            if j != 0.0:  # velocity extremum inside the segment where a(t) = 0
                t_star = -a / j
                if 0.0 < t_star < segment.duration:
                    v_peak = max(v_peak, abs(v + t_star * (a + t_star * j / 2.0)))
            state = end
        return v_peak, a_peak, j_peak

    def position_range(self) -> tuple[float, float]:
        """Lowest and highest position over the profile (m), its rest position included."""
        low = high = self.start.position
        state = self.start
        for segment in self.segments:
            p, v, a = state
            j = segment.jerk
            # Position extrema lie where v + a t + j t^2 / 2 = 0 inside the segment.
            if j != 0.0:
                discriminant = a * a - 2.0 * j * v
                roots = (
                    ()
                    if discriminant < 0.0
                    else tuple((-a + sign * math.sqrt(discriminant)) / j for sign in (1.0, -1.0))
                )
            else:
                roots = (-v / a,) if a != 0.0 else ()
            for t in roots:
                if 0.0 < t < segment.duration:
                    extremum = _advance(state, t, j).position
                    low, high = min(low, extremum), max(high, extremum)
            state = _advance(state, segment.duration, j)
            low, high = min(low, state.position), max(high, state.position)
        return min(low, self.final_position), max(high, self.final_position)


def _velocity_change(delta_v: float, limits: MotionLimits) -> tuple[float, float]:
    """Jerk time and constant-acceleration time of a rest-acceleration change by delta_v."""
    a_max, j_max = limits.acceleration, limits.jerk
    if delta_v * j_max >= a_max * a_max:
        t_jerk = a_max / j_max
        return t_jerk, max(0.0, delta_v / a_max - t_jerk)
    return math.sqrt(delta_v / j_max), 0.0


def rest_to_rest(start: float, target: float, limits: MotionLimits) -> JerkProfile:
    """Time-optimal third-order move from rest at start to rest at target (m).

    The peak velocity is the velocity limit when the distance allows it; otherwise the
    largest velocity whose acceleration and deceleration phases just cover the distance.
    """
    limits.validate()
    distance = abs(target - start)
    direction = 1.0 if target >= start else -1.0
    if distance == 0.0:
        return JerkProfile(KinematicState(start), (), final_position=target)
    v_max, a_max, j_max = limits
    t_jerk, t_acc = _velocity_change(v_max, limits)
    ramp_distance = v_max * (2.0 * t_jerk + t_acc)  # accelerate plus decelerate
    if ramp_distance <= distance:
        peak_velocity = v_max
        t_cruise = (distance - ramp_distance) / v_max
    else:
        t_cruise = 0.0
        knee = a_max * a_max / j_max  # peak velocity at which a_max is just reached
        peak_velocity = 0.5 * (-knee + math.sqrt(knee * knee + 4.0 * a_max * distance))
        if peak_velocity < knee:
            peak_velocity = (0.5 * distance * math.sqrt(j_max)) ** (2.0 / 3.0)
        t_jerk, t_acc = _velocity_change(peak_velocity, limits)
    j = direction * j_max
    segments = (
        Segment(t_jerk, j),
        Segment(t_acc, 0.0),
        Segment(t_jerk, -j),
        Segment(t_cruise, 0.0),
        Segment(t_jerk, -j),
        Segment(t_acc, 0.0),
        Segment(t_jerk, j),
    )
    return JerkProfile(KinematicState(start), segments, final_position=target)


# ----------------------------------------------------------------------------- moving starts
# Internally a stretch of constant jerk is a plain (duration, jerk) tuple: the root search
# below evaluates candidate profiles by the dozen, and these are cheap to build.


def _ramp(a_start: float, a_end: float, jerk_limit: float) -> tuple[float, float]:
    """The stretch taking the acceleration from a_start to a_end at the jerk limit."""
    return abs(a_end - a_start) / jerk_limit, (jerk_limit if a_end >= a_start else -jerk_limit)


def _coasting(velocity: float, acceleration: float, jerk_limit: float) -> float:
    """The velocity at which the acceleration, ramped straight to zero, arrives (m/s)."""
    return velocity + acceleration * abs(acceleration) / (2.0 * jerk_limit)


def _change(
    acceleration: float, sign: float, excess: float, limits: MotionLimits
) -> list[tuple[float, float]]:
    """Time-optimal stretches from an acceleration to zero acceleration, ending ``excess``
    (m/s, >= 0) beyond the coasting velocity in the direction ``sign`` (+-1).

    The acceleration ramps at the jerk limit to a peak, held at the acceleration limit
    when the change needs it, and back to zero; a start acceleration beyond the limit
    first ramps back to the limit.  Taking the excess rather than the end velocity keeps
    small changes exact: their duration grows with the square root of their size.
    """
    a_max, j_max = limits.acceleration, limits.jerk
    a0 = sign * acceleration  # mirrored: the change is upward
    peak_squared = j_max * excess + max(a0, 0.0) ** 2
    if peak_squared <= a_max * a_max:
        peak = math.sqrt(peak_squared)
        stretches = [_ramp(a0, peak, j_max), _ramp(peak, 0.0, j_max)]
    else:
        hold = excess / a_max if a0 > a_max else (peak_squared - a_max * a_max) / (j_max * a_max)
        stretches = [_ramp(a0, a_max, j_max), (hold, 0.0), _ramp(a_max, 0.0, j_max)]
    return [(duration, sign * jerk) for duration, jerk in stretches]


def _to_velocity(
    velocity: float, acceleration: float, target_velocity: float, limits: MotionLimits
) -> list[tuple[float, float]]:
    """Time-optimal stretches from (velocity, acceleration) to (target_velocity, 0)."""
    coasting = _coasting(velocity, acceleration, limits.jerk)
    sign = 1.0 if target_velocity >= coasting else -1.0
    return _change(acceleration, sign, sign * (target_velocity - coasting), limits)


def _distance(
    velocity: float, acceleration: float, stretches: Sequence[tuple[float, float]]
) -> float:
    """Distance covered by the stretches from (velocity, acceleration) (m)."""
    p, v, a = 0.0, velocity, acceleration
    for t, j in stretches:
        p += t * (v + t * (a / 2.0 + t * j / 6.0))
        v += t * (a + t * j / 2.0)
        a += t * j
    return p


def _via_peak(
    start: KinematicState, peak_velocity: float, end_velocity: float, limits: MotionLimits
) -> tuple[list, list, float]:
    """Changes start -> (peak, 0) and (peak, 0) -> (end, 0), and the distance they cover."""
    rise = _to_velocity(start.velocity, start.acceleration, peak_velocity, limits)
    fall = _to_velocity(peak_velocity, 0.0, end_velocity, limits)
    return rise, fall, _distance(start.velocity, start.acceleration, rise + fall)


#: Cap on the root-search iterations (Illinois needs about 15, bisection would need 60).
_MAX_ITERATIONS = 200


def _cover(
    start: KinematicState,
    distance: float,
    end_velocity: float,
    lowest: float,
    highest: float,
    limits: MotionLimits,
) -> tuple[list[tuple[float, float]], bool]:
    """Stretches from start covering distance (m) and ending at (end_velocity, 0).

    The peak velocity v_p lies in [lowest, highest]; beyond the distances these two
    cover, the profile cruises at highest (or at lowest when it is negative).  Returns the
    stretches and whether the profile cruises.  Raises InfeasibleMove when even the lowest
    peak covers more than the distance and cannot cruise backwards.  In between, a
    bracketed root search (Illinois) on the first piece of _search_pieces that brackets
    the distance meets it exactly.
    """
    tolerance = 4.0 * _EPS * max(1.0, abs(distance), abs(start.position))
    rise, fall, covered = _via_peak(start, highest, end_velocity, limits)
    if distance >= covered:
        return rise + [((distance - covered) / highest, 0.0)] + fall, True
    rise, fall, covered = _via_peak(start, lowest, end_velocity, limits)
    if distance <= covered:
        if lowest < 0.0:
            return rise + [((distance - covered) / lowest, 0.0)] + fall, True
        if covered - distance > tolerance:
            raise InfeasibleMove(f'needs at least {covered:.6g} m, has {distance:.6g} m')
        return rise + fall, False
    for evaluate, length in _search_pieces(start, end_velocity, lowest, highest, limits):
        error_start = evaluate(0.0)[1] - distance
        error_end = evaluate(length)[1] - distance
        if error_start * error_end <= 0.0:
            return _solve(evaluate, length, error_start, error_end, distance, tolerance), False
    raise AssertionError('unreachable: D is continuous and brackets the distance')


#: A piece of the search: x in [0, length] -> (stretches, the distance they cover in m).
_Piece = Callable[[float], tuple[list, float]]


def _search_pieces(
    start: KinematicState, end_velocity: float, lowest: float, highest: float, limits: MotionLimits
) -> list[tuple[_Piece, float]]:
    """The pieces of the peak-velocity range [lowest, highest] the search runs on, in
    order, each with its length.

    Notes
    -----
    Let v_c be the velocity at which the start acceleration, ramped straight to zero,
    arrives.  The covered distance D(v_p) is monotonic outside the interval between v_c
    and end_velocity; inside it D has a hump (change, pause at zero acceleration, change
    again), which is never the fastest way.  D(end_velocity) is the direct change.  When
    the start acceleration already points the way of the direct change and that change
    needs the acceleration limit, D(v_c) differs from it, and the distances in between
    are covered fastest by a *dented* direct change: the acceleration first ramps toward
    zero, to a1 between a0 and 0, then on to the limit.  The pieces are: the dent, the
    v_p beyond v_c, the v_p beyond end_velocity, and, should none bracket the distance (a
    start outside the limits), all of [lowest, highest].
    """
    velocity, acceleration = start.velocity, start.acceleration
    j_max = limits.jerk
    coasting = _coasting(velocity, acceleration, j_max)

    def measured(stretches: list) -> tuple[list, float]:
        return stretches, _distance(velocity, acceleration, stretches)

    def at_peak(peak: float) -> tuple[list, float]:
        return measured(
            _to_velocity(velocity, acceleration, peak, limits)
            + _to_velocity(peak, 0.0, end_velocity, limits)
        )

    def dented(depth: float) -> tuple[list, float]:
        a1 = acceleration * (1.0 - depth)  # depth 0: the direct change
        ramp = _ramp(acceleration, a1, j_max)
        v1 = velocity + 0.5 * (acceleration + a1) * ramp[0]
        return measured([ramp] + _to_velocity(v1, a1, end_velocity, limits))

    # Beyond a hump edge the peak is v_p = edge + outward s^2, and the small change at
    # the edge is built from s^2 itself (D is smooth in s, exact near the edge).
    def beyond_coasting(outward: float):
        return lambda s: measured(
            _change(acceleration, outward, s * s, limits)
            + _to_velocity(coasting + outward * s * s, 0.0, end_velocity, limits)
        )

    def beyond_end(outward: float):
        return lambda s: measured(
            _to_velocity(velocity, acceleration, end_velocity + outward * s * s, limits)
            + _change(0.0, -outward, s * s, limits)
        )

    def reach(edge: float, outward: float) -> float:
        return math.sqrt(max(0.0, highest - edge if outward > 0.0 else edge - lowest))

    pieces: list[tuple[_Piece, float]] = []
    direct_sign = 1.0 if end_velocity >= coasting else -1.0
    if direct_sign * acceleration > 0.0:
        pieces.append((dented, 1.0))
    if lowest <= coasting <= highest:
        outward = 1.0 if coasting >= end_velocity else -1.0
        pieces.append((beyond_coasting(outward), reach(coasting, outward)))
    if lowest <= end_velocity <= highest:
        outward = 1.0 if end_velocity > coasting else -1.0
        pieces.append((beyond_end(outward), reach(end_velocity, outward)))
    pieces.append(((lambda x: at_peak(lowest + x)), highest - lowest))
    return pieces


def _solve(
    evaluate,
    length: float,
    error_start: float,
    error_end: float,
    distance: float,
    tolerance: float,
) -> list[tuple[float, float]]:
    """Illinois (modified regula falsi) on x in [0, length] for evaluate(x)[1] = distance."""
    low, high, error_low, error_high = 0.0, length, error_start, error_end
    stretches = evaluate(low if abs(error_low) <= abs(error_high) else high)[0]
    if min(abs(error_low), abs(error_high)) <= tolerance:
        return stretches
    side = 0
    for _ in range(_MAX_ITERATIONS):
        x = high - error_high * (high - low) / (error_high - error_low)
        if not low < x < high:
            x = 0.5 * (low + high)
            if not low < x < high:
                break
        stretches, covered = evaluate(x)
        error = covered - distance
        if abs(error) <= tolerance:
            break
        if (error < 0.0) == (error_low < 0.0):
            low, error_low = x, error
            if side < 0:
                error_high *= 0.5
            side = -1
        else:
            high, error_high = x, error
            if side > 0:
                error_low *= 0.5
            side = 1
    return stretches


def _at_rest(state: KinematicState) -> bool:
    return state.velocity == 0.0 and state.acceleration == 0.0


def _segments(stretches: Sequence[tuple[float, float]], sign: float = 1.0) -> list[Segment]:
    return [Segment(duration, sign * jerk) for duration, jerk in stretches]


def to_rest(start: KinematicState, target: float, limits: MotionLimits) -> JerkProfile:
    """Move from any state (position, velocity, acceleration) to rest at target (m).

    From rest this is :func:`rest_to_rest`.  The profile starts exactly at ``start``, so a
    move replanned from the current reference state has no jump in position, velocity or
    acceleration; it may pass the target and come back when the start is too fast to stop
    before it.
    """
    limits.validate()
    start = KinematicState(*start)
    if _at_rest(start):
        return rest_to_rest(start.position, target, limits)
    v_max = limits.velocity
    stretches, _ = _cover(start, target - start.position, 0.0, -v_max, v_max, limits)
    return JerkProfile(start, _segments(stretches), final_position=target)


def stop(start: KinematicState, limits: MotionLimits) -> JerkProfile:
    """Come to rest from any state as fast as the limits allow (time-optimal)."""
    limits.validate()
    start = KinematicState(*start)
    if _at_rest(start):
        return JerkProfile(start, ())
    stretches = _to_velocity(start.velocity, start.acceleration, 0.0, limits)
    return JerkProfile(start, _segments(stretches))


def constant_velocity(start: KinematicState, target: float, limits: MotionLimits) -> JerkProfile:
    """Move to rest at target that cruises at exactly limits.velocity on the way.

    Raises InfeasibleMove when the distance is too short to reach the cruise velocity and
    stop.
    """
    limits.validate()
    start = KinematicState(*start)
    v_max = limits.velocity
    stretches, cruises = _cover(start, target - start.position, 0.0, -v_max, v_max, limits)
    if not cruises:
        raise InfeasibleMove(
            f'{abs(target - start.position):.6f} m is too short to reach '
            f'{v_max:g} m/s and stop'
        )
    return JerkProfile(start, _segments(stretches), final_position=target)


def cat_ear(
    start: KinematicState,
    target: float,
    window: tuple[float, float],
    slow_velocity: float,
    limits: MotionLimits,
) -> JerkProfile:
    """Fast, exactly slow_velocity (m/s) over the position window (m), fast again, stop.

    The window is an interval; the order of its ends does not matter.  Outside it the
    profile is as fast as the limits allow.  Raises InfeasibleMove (with the reason) when
    the window does not lie between start and target, or when there is not room enough
    to slow down before it or to stop after it.
    """
    limits.validate()
    start = KinematicState(*start)
    distance = target - start.position
    if distance == 0.0:
        raise InfeasibleMove('the target equals the start: there is nothing to pass')
    direction = 1.0 if distance > 0.0 else -1.0
    if not 0.0 < slow_velocity <= limits.velocity:
        raise InfeasibleMove(
            f'the slow velocity {slow_velocity:g} m/s must be positive and '
            f'at most the velocity limit {limits.velocity:g} m/s'
        )
    entry, exit_ = sorted(window, reverse=direction < 0.0)
    if entry == exit_:
        raise InfeasibleMove('the window has no length')
    if not (direction * (entry - start.position) >= 0.0 and direction * (target - exit_) >= 0.0):
        raise InfeasibleMove(
            f'the window [{min(window):.6f}, {max(window):.6f}] m must lie '
            f'between the start {start.position:.6f} m and the target '
            f'{target:.6f} m'
        )
    # Plan in the frame where the move goes forward, then mirror the jerks back.
    forward = KinematicState(0.0, direction * start.velocity, direction * start.acceleration)
    v_max = limits.velocity
    try:
        approach, _ = _cover(
            forward,
            direction * (entry - start.position),
            slow_velocity,
            slow_velocity,
            v_max,
            limits,
        )
    except InfeasibleMove as err:
        raise InfeasibleMove(
            f'cannot be at {slow_velocity:g} m/s when the window begins at '
            f'{entry:.6f} m: {err}'
        ) from err
    passage = (direction * (exit_ - entry) / slow_velocity, 0.0)
    try:
        departure, _ = _cover(
            KinematicState(0.0, slow_velocity, 0.0),
            direction * (target - exit_),
            0.0,
            slow_velocity,
            v_max,
            limits,
        )
    except InfeasibleMove as err:
        raise InfeasibleMove(
            f'cannot stop from {slow_velocity:g} m/s between the window end '
            f'{exit_:.6f} m and the target {target:.6f} m: {err}'
        ) from err
    segments = _segments(approach + [passage] + departure, direction)
    return JerkProfile(start, segments, final_position=target)
