"""Property and oracle tests of the planner from a moving state: replanning, stop,
constant velocity and the cat ear (ywagon_servo.planner).

Oracles: the limits, exact continuity at the replan instant, the exact final state, and
Ruckig's time-optimal solution from the same state (position, velocity and acceleration
control interfaces).  Hypothesis runs derandomized (test/conftest.py).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from ruckig import ControlInterface, InputParameter, Result, Ruckig, RuckigError, Trajectory

from ywagon_servo.planner import (
    InfeasibleMove,
    JerkProfile,
    KinematicState,
    MotionLimits,
    Segment,
    cat_ear,
    constant_velocity,
    rest_to_rest,
    stop,
    to_rest,
)

H = 420e-6
RIG = MotionLimits(2.0, 10.0, 10.0 / 0.015)  # air Y rig (v, a, j)
X_AXIS = MotionLimits(4.5, 35.0, 35.0 / 0.015)  # X axis, same smoothing time
REL = 1e-9
EPS = np.finfo(float).eps


def _log_uniform(low: float, high: float):
    return st.floats(math.log10(low), math.log10(high)).map(lambda e: min(high, max(low, 10.0**e)))


limits_strategy = st.builds(
    MotionLimits, _log_uniform(0.01, 4.5), _log_uniform(0.1, 35.0), _log_uniform(10.0, 1e5)
)


@st.composite
def replans(draw):
    """A state sampled on a rest-to-rest move, and a new target, under the same limits."""
    limits = draw(limits_strategy)
    start, first_target = draw(st.floats(0.0, 1.3)), draw(st.floats(0.0, 1.3))
    first = rest_to_rest(start, first_target, limits)
    t = draw(st.floats(0.0, 1.0)) * first.duration
    p, v, a, _ = first.sample(t)
    if draw(st.booleans()):
        target = draw(st.floats(0.0, 1.3))
    else:  # a target close by: the move may have to pass it and come back
        target = p + draw(st.floats(-1e-3, 1e-3))
    return KinematicState(p, v, a), target, limits


def dense_times(profile: JerkProfile, points: int = 1500) -> np.ndarray:
    """A uniform grid, every segment boundary and times just either side of each."""
    bounds = np.concatenate(([0.0], np.cumsum([s.duration for s in profile.segments])))
    tiny = 1e-9 * max(profile.duration, 1e-3)
    return np.unique(
        np.concatenate(
            (np.linspace(0.0, profile.duration, points), bounds, bounds - tiny, bounds + tiny)
        )
    ).clip(0.0)


def sample_all(profile: JerkProfile, times) -> np.ndarray:
    return np.array([tuple(profile.sample(float(t))) for t in times])


def check_within_limits(samples: np.ndarray, limits: MotionLimits) -> None:
    assert np.all(np.isfinite(samples))
    for column, limit in zip((1, 2, 3), limits):
        assert np.max(np.abs(samples[:, column])) <= limit * (1.0 + REL), column


def check_arrives(profile: JerkProfile, target: float, limits: MotionLimits) -> None:
    """The polynomials themselves arrive at rest at target, just before the exact rest
    sample takes over: to rounding, plus what the limits allow over the rounding of the
    accumulated segment times (about one ulp of the duration per segment)."""
    before = math.nextafter(profile.duration, 0.0)
    dt = (profile.duration - before) * (len(profile.segments) + 1)
    p, v, a, _ = profile.sample(before)
    v_max, a_max, j_max = limits
    scale = max(1.0, abs(target), abs(profile.start.position))
    assert abs(p - target) <= 64 * EPS * scale + v_max * dt
    assert abs(v) <= 64 * EPS * max(1.0, v_max) + a_max * dt
    assert abs(a) <= 64 * EPS * max(1.0, a_max) + j_max * dt


def ruckig_duration(state: KinematicState, limits: MotionLimits, target: float | None):
    """Ruckig's time-optimal duration to rest at target (or to zero velocity if None)."""
    inp = InputParameter(1)
    inp.current_position = [state.position]
    inp.current_velocity = [state.velocity]
    inp.current_acceleration = [state.acceleration]
    inp.max_velocity = [limits.velocity]
    inp.max_acceleration = [limits.acceleration]
    inp.max_jerk = [limits.jerk]
    if target is None:
        inp.control_interface = ControlInterface.Velocity
        inp.target_velocity = [0.0]
    else:
        inp.target_position = [target]
    trajectory = Trajectory(1)
    result = Ruckig(1).calculate(inp, trajectory)
    assert result in (Result.Working, Result.Finished), result
    return trajectory.duration


# ----------------------------------------------------------------------------- replanning
@settings(max_examples=200)
@given(replans())
def test_replan_starts_exactly_at_the_state(replan):
    """The new profile starts at the state: no jump in position, velocity or acceleration.

    (A distance of a few denormals takes no representable time: that profile has zero
    duration and is at the target at once, a jump within rounding of the positions.)
    """
    state, target, limits = replan
    profile = to_rest(state, target, limits)
    p, v, a, _ = profile.sample(0.0)
    if profile.duration == 0.0:
        assert (p, v, a) == (target, 0.0, 0.0) and state.velocity == state.acceleration == 0.0
        assert abs(target - state.position) <= 4 * EPS * max(1.0, abs(target))
        return
    assert (p, v, a) == tuple(state)
    # ... and stays continuous right after the replan instant (jerk-limited).
    dt = 1e-7
    after = profile.sample(dt)
    assert abs(after.acceleration - a) <= limits.jerk * dt * (1 + 1e-6)
    assert abs(after.velocity - v) <= (abs(a) + limits.jerk * dt) * dt * (1 + 1e-6) + 4 * EPS
    assert abs(after.position - p) <= (abs(v) + limits.acceleration * dt) * dt + 4 * EPS


@settings(max_examples=200)
@given(replans())
def test_replan_respects_limits_and_ends_exactly(replan):
    """Limits hold everywhere, no NaN, and the profile arrives at rest exactly at the target."""
    state, target, limits = replan
    profile = to_rest(state, target, limits)
    check_within_limits(sample_all(profile, dense_times(profile)), limits)
    for t in (profile.duration, profile.duration + H, 2 * profile.duration + 1.0):
        assert tuple(profile.sample(t)) == (target, 0.0, 0.0, 0.0)
    check_arrives(profile, target, limits)


@settings(max_examples=200)
@given(replans())
def test_replan_is_as_fast_as_ruckig(replan):
    """The replanned duration is Ruckig's time-optimal one (never longer, to 1e-6 and 0.1 us).

    (It can be shorter where Ruckig, from a state exactly on its velocity limit, takes a
    detour; the limits test above shows such profiles are admissible.)
    """
    state, target, limits = replan
    profile = to_rest(state, target, limits)
    try:
        optimal = ruckig_duration(state, limits, target)
    except (RuckigError, AssertionError):
        return  # Ruckig fails on a few exact profile-type boundaries
    assert profile.duration <= optimal * (1.0 + 1e-6) + 1e-7  # s, far below h


def test_replan_from_rest_is_rest_to_rest():
    """From rest, to_rest is exactly the closed-form rest-to-rest profile."""
    assert to_rest(KinematicState(0.2), 0.7, RIG).segments == rest_to_rest(0.2, 0.7, RIG).segments


def test_replan_passes_a_target_too_close_to_stop_before():
    """At 2 m/s, 1 mm ahead: the profile brakes past the target and comes back to it."""
    first = rest_to_rest(0.1, 1.2, RIG)
    p, v, a, _ = first.sample(first.duration / 2.0)
    assert v == pytest.approx(2.0) and a == 0.0
    profile = to_rest(KinematicState(p, v, a), p + 1e-3, RIG)
    low, high = profile.position_range()
    assert low == pytest.approx(p)
    assert high > p + 0.2  # stopping from 2 m/s takes 0.2 m + the jerk phases
    assert profile.final_position == p + 1e-3
    check_within_limits(sample_all(profile, dense_times(profile)), RIG)


def test_replan_with_lower_limits_returns_inside_them():
    """Replanned at 2 m/s and 10 m/s^2 with 1 m/s and 5 m/s^2: after the jerk-limited
    return, velocity and acceleration stay inside the new limits."""
    first = rest_to_rest(0.1, 1.2, RIG)
    p, v, a, _ = first.sample(0.15)  # accelerating at the limit
    assert a == pytest.approx(10.0) and v > 1.0
    slow = MotionLimits(1.0, 5.0, RIG.jerk)
    profile = to_rest(KinematicState(p, v, a), 1.0, slow)
    samples = sample_all(profile, dense_times(profile))
    assert np.max(np.abs(samples[:, 3])) <= slow.jerk * (1 + REL)
    # The acceleration falls at the jerk limit until it is inside the new limit...
    assert profile.segments[0].jerk == -RIG.jerk
    inside_a = dense_times(profile) >= (a - slow.acceleration) / RIG.jerk * (1 + 1e-9)
    assert np.all(np.abs(samples[inside_a, 2]) <= slow.acceleration * (1 + REL))
    # ...and once the velocity is back under 1 m/s it stays there.
    inside_v = np.flatnonzero(samples[:, 1] <= slow.velocity * (1 + REL))[0]
    assert np.all(np.abs(samples[inside_v:, 1]) <= slow.velocity * (1 + REL))
    assert profile.sample(profile.duration) == (1.0, 0.0, 0.0, 0.0)


# ----------------------------------------------------------------------------- stop
@settings(max_examples=150)
@given(replans())
def test_stop_is_time_optimal(replan):
    """stop() reaches rest as fast as Ruckig's velocity interface, within the limits."""
    state, _, limits = replan
    profile = stop(state, limits)
    assert tuple(profile.sample(0.0))[:3] == tuple(state)
    check_within_limits(sample_all(profile, dense_times(profile)), limits)
    assert profile.sample(profile.duration)[1:] == (0.0, 0.0, 0.0)
    check_arrives(profile, profile.final_position, limits)
    if state.velocity == 0.0 and state.acceleration == 0.0:
        assert profile.duration == 0.0
        return
    try:
        optimal = ruckig_duration(state, limits, None)
    except (RuckigError, AssertionError):
        return
    assert profile.duration == pytest.approx(optimal, rel=1e-6, abs=1e-9)


def test_stop_from_full_speed():
    """From 2 m/s cruising, stop takes v/a + a/j = 0.215 s and 0.215 m."""
    first = rest_to_rest(0.1, 1.2, RIG)
    p, v, a, _ = first.sample(first.duration / 2.0)
    profile = stop(KinematicState(p, v, a), RIG)
    assert profile.duration == pytest.approx(2.0 / 10.0 + 10.0 / RIG.jerk, rel=1e-12)
    assert profile.final_position - p == pytest.approx(2.0 * profile.duration / 2.0, rel=1e-9)


# ----------------------------------------------------------------------------- constant velocity
@pytest.mark.parametrize('velocity', [0.02, 0.1, 0.5, 1.8])
def test_constant_velocity_cruises_exactly(velocity):
    """From rest, the move cruises at exactly the velocity (acceleration exactly 0)."""
    limits = RIG._replace(velocity=velocity)
    profile = constant_velocity(KinematicState(0.3), 0.7, limits)
    times = np.arange(0.0, profile.duration + H, H)
    samples = sample_all(profile, times)
    cruising = (samples[:, 2] == 0.0) & (samples[:, 1] != 0.0)
    _, a_max, j_max = limits
    ramps = (
        velocity / a_max + a_max / j_max
        if velocity * j_max >= a_max**2
        else 2.0 * math.sqrt(velocity / j_max)
    )
    assert cruising.sum() * H == pytest.approx(0.4 / velocity - ramps, abs=2 * H)
    np.testing.assert_allclose(samples[cruising, 1], velocity, rtol=1e-12)
    check_within_limits(samples, limits)
    assert profile.duration == pytest.approx(rest_to_rest(0.3, 0.7, limits).duration, rel=1e-12)


def test_constant_velocity_20_mm_per_s_covers_the_distance_at_that_speed():
    """20 mm/s over 50 mm: 2.5 s of which all but the tiny ramps at exactly 20 mm/s."""
    limits = RIG._replace(velocity=0.02)
    profile = constant_velocity(KinematicState(0.5), 0.45, limits)
    ramp = 2.0 * math.sqrt(0.02 / RIG.jerk)  # a_max not reached
    assert profile.duration == pytest.approx(0.05 / 0.02 + ramp, rel=1e-12)
    assert profile.sample(1.0).velocity == pytest.approx(-0.02, rel=1e-12)


def test_constant_velocity_rejects_a_distance_too_short():
    """Too short to reach the cruise velocity and stop: InfeasibleMove saying so."""
    with pytest.raises(InfeasibleMove, match='too short to reach 1.5 m/s'):
        constant_velocity(KinematicState(0.1), 0.11, RIG._replace(velocity=1.5))


def test_constant_velocity_from_a_moving_state():
    """Replanned into a constant-velocity move while moving faster: cruises at the new speed."""
    first = rest_to_rest(0.1, 1.2, RIG)
    p, v, a, _ = first.sample(0.4)
    profile = constant_velocity(KinematicState(p, v, a), 1.2, RIG._replace(velocity=0.5))
    samples = sample_all(profile, dense_times(profile))
    assert np.max(samples[:, 1]) == pytest.approx(v)  # only falls from v
    braked = dense_times(profile) > profile.segments[0].duration
    cruise = samples[braked & (samples[:, 2] == 0.0) & (samples[:, 1] > 0.0)]
    assert len(cruise) > 100
    np.testing.assert_allclose(cruise[:, 1], 0.5, rtol=1e-12)


# ----------------------------------------------------------------------------- cat ear
def rest_ramp_distance(velocity: float, limits: MotionLimits) -> float:
    """Distance of the time-optimal change from rest to velocity (a = 0 at both ends)."""
    _, a, j = limits
    if velocity * j >= a * a:
        return velocity * (velocity / a + a / j) / 2.0
    return velocity * math.sqrt(velocity / j)


@st.composite
def cat_ears(draw):
    """X-axis moves either way with a window, roomy enough to slow down and stop."""
    limits = MotionLimits(
        draw(st.floats(2.0, 4.5)), draw(st.floats(10.0, 35.0)), draw(_log_uniform(500.0, 1e4))
    )
    slow = draw(st.floats(0.5, 1.9))
    ramp = rest_ramp_distance(slow, limits)
    approach = ramp + draw(st.floats(0.0, 0.3))
    window = draw(st.floats(0.005, 0.2))
    departure = ramp + draw(st.floats(0.0, 0.3))
    direction = draw(st.sampled_from((1.0, -1.0)))
    start = 0.05 if direction > 0 else 1.25
    entry = start + direction * approach
    exit_ = entry + direction * window
    target = exit_ + direction * departure
    ends = (entry, exit_) if draw(st.booleans()) else (exit_, entry)
    return start, target, ends, slow, limits


@settings(max_examples=150)
@given(cat_ears())
def test_cat_ear_holds_the_slow_velocity_over_the_window(case):
    """Over the window the velocity is the slow velocity (far inside 1.8 +- 0.1 m/s);
    limits hold; the move ends exactly at rest at the target."""
    start, target, window, slow, limits = case
    profile = cat_ear(KinematicState(start), target, window, slow, limits)
    times = dense_times(profile, 3000)
    samples = sample_all(profile, times)
    check_within_limits(samples, limits)
    low, high = min(window), max(window)
    inside = (samples[:, 0] >= low) & (samples[:, 0] <= high)
    assert inside.sum() >= 2
    direction = math.copysign(1.0, target - start)
    np.testing.assert_allclose(direction * samples[inside, 1], slow, rtol=1e-9)
    assert np.max(np.abs(samples[inside, 2])) <= 1e-9 * limits.acceleration
    assert tuple(profile.sample(profile.duration)) == (target, 0.0, 0.0, 0.0)
    check_arrives(profile, target, limits)


def test_cat_ear_x_axis_example():
    """0.1 -> 1.2 m, 1.8 m/s over [0.5, 0.7] m: up to 4.06 m/s, 35 m/s^2, within 0.51 s."""
    profile = cat_ear(KinematicState(0.1), 1.2, (0.5, 0.7), 1.8, X_AXIS)
    samples = sample_all(profile, dense_times(profile, 5000))
    inside = (samples[:, 0] >= 0.5) & (samples[:, 0] <= 0.7)
    assert np.all(np.abs(samples[inside, 1] - 1.8) <= 1e-9)
    v_peak, a_peak, _ = profile.peak()
    assert 3.5 < v_peak <= 4.5 and a_peak == pytest.approx(35.0)
    assert profile.duration < rest_to_rest(0.1, 1.2, X_AXIS._replace(velocity=1.8)).duration


def test_cat_ear_from_a_moving_state():
    """Replanned into a cat ear while moving: continuous start, slow over the window."""
    first = rest_to_rest(0.1, 1.2, X_AXIS)
    p, v, a, _ = first.sample(0.05)
    state = KinematicState(p, v, a)
    profile = cat_ear(state, 1.2, (0.7, 0.9), 1.8, X_AXIS)
    assert tuple(profile.sample(0.0))[:3] == tuple(state)
    samples = sample_all(profile, dense_times(profile, 4000))
    inside = (samples[:, 0] >= 0.7) & (samples[:, 0] <= 0.9)
    np.testing.assert_allclose(samples[inside, 1], 1.8, rtol=1e-9)
    check_within_limits(samples, X_AXIS)


@pytest.mark.parametrize(
    'window, target, message',
    [
        ((0.12, 0.7), 1.2, 'cannot be at 1.8 m/s when the window begins at 0.120000 m'),
        ((0.5, 1.19), 1.2, 'cannot stop from 1.8 m/s between the window end 1.190000 m'),
        ((0.5, 1.3), 1.2, 'must lie between the start'),
        ((0.5, 0.5), 1.2, 'no length'),
        ((0.5, 0.7), 0.1, 'nothing to pass'),
    ],
)
def test_cat_ear_infeasible_says_why(window, target, message):
    """A cat ear that cannot fit raises InfeasibleMove with the reason."""
    with pytest.raises(InfeasibleMove, match=message):
        cat_ear(KinematicState(0.1), target, window, 1.8, X_AXIS)


def test_cat_ear_slow_velocity_above_the_limit_is_infeasible():
    """A slow velocity above the move's velocity limit is refused."""
    with pytest.raises(InfeasibleMove, match='at most the velocity limit 1.5 m/s'):
        cat_ear(KinematicState(0.1), 1.2, (0.5, 0.7), 1.8, X_AXIS._replace(velocity=1.5))


def test_position_range_includes_overshoot_inside_a_segment():
    """position_range() finds a position extremum inside a segment (hand values)."""
    # v(t) = 1 - t on [0, 2] (a = -1, j = 0): x peaks at t = 1, 0.5 above the start.
    assert JerkProfile(KinematicState(0.0, 1.0, -1.0), []).position_range() == (0.0, 0.0)
    profile = JerkProfile(KinematicState(0.0, 1.0, -1.0), [Segment(2.0, 0.0)])
    assert profile.position_range() == pytest.approx((0.0, 0.5))
