"""Property-based and oracle tests of the jerk-limited planner (ywagon_servo.planner).

Oracles: the limits themselves, analytic double-S durations for the three profile
types, and the `ruckig` package's independent time-optimal solution (duration and
trajectory).  Hypothesis runs derandomized (test/conftest.py).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from ruckig import InputParameter, Result, Ruckig, RuckigError, Trajectory

from ywagon_servo.planner import JerkProfile, KinematicState, MotionLimits, Segment, rest_to_rest

H = 420e-6  # CMOT sample period (s)
RIG = MotionLimits(2.0, 10.0, 10.0 / 0.015)  # air-rig defaults (v, a, j)
REL = 1e-9  # relative tolerance on the limits
EPS = np.finfo(float).eps
MAX_GRID = 12_000  # h-grid points sampled per profile (windows if longer)


# ----------------------------------------------------------------------------- helpers
def _log_uniform(low: float, high: float):
    return st.floats(math.log10(low), math.log10(high)).map(lambda e: min(high, max(low, 10.0**e)))


@st.composite
def moves(draw):
    """(start, target, limits) with distance 1e-6..1.2 m either way, start in [0, 1.3]."""
    distance = draw(_log_uniform(1e-6, 1.2))
    direction = draw(st.sampled_from((1.0, -1.0)))
    start = draw(st.floats(0.0, 1.3))
    limits = MotionLimits(
        draw(_log_uniform(0.01, 4.5)), draw(_log_uniform(0.1, 35.0)), draw(_log_uniform(10.0, 1e5))
    )
    return start, start + direction * distance, limits


# Edge cases: the distances at which the acceleration limit and the velocity limit are
# just reached for the rig limits, and the extremes of the ranges.
_V, _A, _J = RIG
_KNEE_DISTANCE = 2.0 * (_A * _A / _J) ** 1.5 / math.sqrt(_J)  # a_max just reached
_RAMP_DISTANCE = _V * (_V / _A + _A / _J)  # v_max just reached
EDGE_MOVES = [
    (0.3, 0.3 + _KNEE_DISTANCE, RIG),
    (0.3, 0.3 + _RAMP_DISTANCE, RIG),
    (1.3, 1.3 - 1e-6, MotionLimits(4.5, 35.0, 1e5)),
    (0.0, 1.2, MotionLimits(0.01, 0.1, 10.0)),
    (1.3, 0.1, MotionLimits(4.5, 35.0, 10.0)),
    (0.0, 1e-6, MotionLimits(0.01, 0.1, 1e5)),
]


def with_edges(test):
    for move in EDGE_MOVES:
        test = example(move)(test)
    return test


def boundaries(profile: JerkProfile) -> np.ndarray:
    """Start times of every segment plus the end time."""
    return np.concatenate(([0.0], np.cumsum([s.duration for s in profile.segments])))


def h_grid(profile: JerkProfile) -> np.ndarray:
    """Times k*h covering the profile (and one period past its end).

    Long profiles are sampled on windows of the h-grid around every segment boundary
    plus an evenly strided subset of the rest, at most about MAX_GRID points.
    """
    n = int(profile.duration / H) + 2
    k = np.arange(n)
    if n > MAX_GRID:
        near = np.concatenate(
            [np.arange(int(b / H) - 400, int(b / H) + 400) for b in boundaries(profile)]
        )
        stride = k[:: max(1, n // (MAX_GRID // 2))]
        k = np.unique(np.clip(np.concatenate((near, stride, [n - 1])), 0, n - 1))
    return k * H


def fine_grid(profile: JerkProfile, points: int = 2000) -> np.ndarray:
    """A dense uniform grid plus every segment boundary and times just either side."""
    b = boundaries(profile)
    d = profile.duration
    tiny = 1e-9 * max(d, 1e-3)
    return np.unique(
        np.concatenate((np.linspace(0.0, d, points), b, b - tiny, b + tiny, [d * 1.5 + 1.0]))
    )


def sample_all(profile: JerkProfile, times) -> np.ndarray:
    return np.array([tuple(profile.sample(float(t))) for t in times])


def analytic_duration(distance: float, limits: MotionLimits) -> float:
    """Closed-form double-S rest-to-rest duration (Biagiotti & Melchiorri, Sec. 3.4)."""
    v, a, j = limits
    # Time to reach v from rest (and back), with or without a constant-a phase.
    ramp = v / a + a / j if v * j >= a * a else 2.0 * math.sqrt(v / j)
    if distance >= v * ramp:
        return distance / v + ramp
    if distance >= 2.0 * a**3 / j**2:  # a_max reached, v_max not
        return a / j + math.sqrt((a / j) ** 2 + 4.0 * distance / a)
    return 4.0 * (distance / (2.0 * j)) ** (1.0 / 3.0)


def ruckig_trajectory(start: float, target: float, limits: MotionLimits) -> Trajectory:
    """Time-optimal single-DoF rest-to-rest trajectory computed offline by ruckig."""
    inp = InputParameter(1)
    inp.current_position = [start]
    inp.target_position = [target]
    inp.max_velocity = [limits.velocity]
    inp.max_acceleration = [limits.acceleration]
    inp.max_jerk = [limits.jerk]
    traj = Trajectory(1)
    result = Ruckig(1).calculate(inp, traj)
    assert result in (Result.Working, Result.Finished), result
    return traj


def check_within_limits(samples: np.ndarray, limits: MotionLimits) -> None:
    assert np.all(np.isfinite(samples))
    for column, limit in zip((1, 2, 3), limits):
        worst = np.max(np.abs(samples[:, column]))
        assert worst <= limit * (1.0 + REL), (column, worst, limit)


# ----------------------------------------------------------------------------- properties
@settings(max_examples=120)
@given(moves())
@with_edges
def test_h_grid_samples_respect_limits(move):
    """Samples on the 420 us grid are finite and never exceed v, a, j limits."""
    start, target, limits = move
    profile = rest_to_rest(start, target, limits)
    check_within_limits(sample_all(profile, h_grid(profile)), limits)


@settings(max_examples=150)
@given(moves())
@with_edges
def test_fine_grid_and_boundaries_respect_limits(move):
    """Samples on a dense grid and at every segment boundary stay within the limits."""
    start, target, limits = move
    profile = rest_to_rest(start, target, limits)
    check_within_limits(sample_all(profile, fine_grid(profile)), limits)
    for segment in profile.segments:
        assert segment.duration > 0.0
        assert abs(segment.jerk) <= limits.jerk * (1.0 + REL)


@settings(max_examples=150)
@given(moves())
@with_edges
def test_final_state_is_exact(move):
    """At and after the duration the sample is exactly (target, 0, 0, 0)."""
    start, target, limits = move
    profile = rest_to_rest(start, target, limits)
    d = profile.duration
    for t in (d, math.nextafter(d, math.inf), d + H, 2.0 * d + 10.0):
        assert tuple(profile.sample(t)) == (target, 0.0, 0.0, 0.0)
    assert profile.final_position == target


@settings(max_examples=150)
@given(moves())
@with_edges
def test_state_is_continuous_across_boundaries(move):
    """Position, velocity and acceleration have no jump at any boundary, the end included."""
    start, target, limits = move
    profile = rest_to_rest(start, target, limits)
    v_lim, a_lim, j_lim = limits
    scale = max(abs(start), abs(target), 1.0)
    delta = 1e-9
    tau = 8 * EPS * profile.duration  # rounding of the accumulated boundary times
    for b in boundaries(profile)[1:]:
        if b <= 2 * delta:
            continue
        before = b - delta
        dt = (b - before) * (1.0 + 1e-9)  # the gap actually sampled, with slack
        left = profile.sample(before)
        right = profile.sample(b)
        assert abs(right.position - left.position) <= v_lim * (dt + tau) + 8 * EPS * scale
        assert abs(right.velocity - left.velocity) <= a_lim * (dt + tau) + 16 * EPS * v_lim
        assert abs(right.acceleration - left.acceleration) <= j_lim * (dt + tau) + 16 * EPS * a_lim
    # Just before the end the polynomial itself must have arrived at rest at the target:
    # |p - target| <= j dt^3 / 6, |v| <= j dt^2 / 2, |a| <= j dt near a rest end.
    before = profile.duration - delta
    dt = (profile.duration - before) * (1.0 + 1e-9)
    end = profile.sample(before)
    dt += tau
    assert abs(end.position - target) <= j_lim * dt**3 / 6.0 + 8 * EPS * scale
    assert abs(end.velocity) <= j_lim * dt**2 / 2.0 + 16 * EPS * v_lim
    assert abs(end.acceleration) <= j_lim * dt + 16 * EPS * a_lim


@settings(max_examples=150)
@given(moves())
@with_edges
def test_peak_matches_dense_sampling(move):
    """JerkProfile.peak() equals the maxima of a dense sampling (which include boundaries)."""
    start, target, limits = move
    profile = rest_to_rest(start, target, limits)
    samples = sample_all(profile, fine_grid(profile))
    sampled = np.max(np.abs(samples[:, 1:]), axis=0)
    np.testing.assert_allclose(profile.peak(), sampled, rtol=1e-9, atol=0.0)
    assert all(p <= lim * (1.0 + REL) for p, lim in zip(profile.peak(), limits))


@settings(max_examples=150)
@given(moves())
@with_edges
def test_rest_to_rest_is_monotonic(move):
    """Position moves one way only and stays between start and target (to rounding)."""
    start, target, limits = move
    profile = rest_to_rest(start, target, limits)
    times = np.unique(np.concatenate((h_grid(profile), fine_grid(profile))))
    samples = sample_all(profile, times)
    direction = 1.0 if target >= start else -1.0
    tol = 8 * EPS * max(abs(start), abs(target), 1.0)
    steps = direction * np.diff(samples[:, 0])
    assert np.min(steps) >= -tol
    assert np.all(direction * samples[:, 1] >= -1e-12 * limits.velocity)
    low, high = min(start, target), max(start, target)
    assert np.all(samples[:, 0] >= low - tol) and np.all(samples[:, 0] <= high + tol)


@settings(max_examples=200)
@given(moves())
@with_edges
def test_duration_matches_ruckig(move):
    """The duration equals the closed form and ruckig's independent time-optimal duration."""
    start, target, limits = move
    profile = rest_to_rest(start, target, limits)
    expected = analytic_duration(abs(target - start), limits)
    assert profile.duration == pytest.approx(expected, rel=1e-9, abs=1e-12)
    try:
        traj = ruckig_trajectory(start, target, limits)
    except RuckigError:
        # ruckig itself fails exactly on some profile-type boundaries (e.g. the distance
        # at which a_max is just reached); the closed form above still covers them.
        assert move in EDGE_MOVES
        return
    assert profile.duration == pytest.approx(traj.duration, rel=1e-9, abs=1e-12)


@settings(max_examples=60)
@given(moves())
@with_edges
def test_trajectory_matches_ruckig(move):
    """Position and velocity agree with ruckig's trajectory at 200 times along the move."""
    start, target, limits = move
    profile = rest_to_rest(start, target, limits)
    try:
        traj = ruckig_trajectory(start, target, limits)
    except RuckigError:
        assert move in EDGE_MOVES  # see test_duration_matches_ruckig
        return
    distance = abs(target - start)
    for t in np.linspace(0.0, min(profile.duration, traj.duration), 200):
        p, v, _ = traj.at_time(float(t))
        ours = profile.sample(float(t))
        assert ours.position == pytest.approx(p[0], abs=1e-8 * distance + 1e-14)
        assert ours.velocity == pytest.approx(v[0], abs=1e-7 * limits.velocity + 1e-12)


# ----------------------------------------------------------------------------- explicit cases
def test_one_micrometre_reaches_neither_limit():
    """A 1 um move is the pure-jerk profile: T = 4 (D / (2 j))^(1/3), v and a below limits."""
    d = 1e-6
    profile = rest_to_rest(0.5, 0.5 + d, RIG)
    _, a_lim, j_lim = RIG
    expected = 4.0 * (d / (2.0 * j_lim)) ** (1.0 / 3.0)
    assert profile.duration == pytest.approx(expected, rel=1e-12)
    v_peak, a_peak, j_peak = profile.peak()
    assert v_peak < 0.01 * RIG.velocity
    assert a_peak < 0.1 * a_lim
    assert j_peak == pytest.approx(j_lim, rel=1e-12)
    assert a_peak == pytest.approx(j_lim * expected / 4.0, rel=1e-9)


def test_ten_millimetre_reaches_acceleration_only():
    """A 10 mm move reaches a_max but not v_max; T = a/j + sqrt((a/j)^2 + 4 D / a)."""
    d = 0.010
    v_lim, a_lim, j_lim = RIG
    profile = rest_to_rest(0.2, 0.2 - d, RIG)
    expected = a_lim / j_lim + math.sqrt((a_lim / j_lim) ** 2 + 4.0 * d / a_lim)
    assert profile.duration == pytest.approx(expected, rel=1e-12)
    v_peak, a_peak, _ = profile.peak()
    assert a_peak == pytest.approx(a_lim, rel=1e-12)
    assert v_peak < 0.5 * v_lim
    assert profile.sample(profile.duration / 2.0).velocity == pytest.approx(-v_peak, rel=1e-12)


def test_long_move_reaches_all_limits():
    """1.1 m at 2 m/s, 10 m/s^2, 666.67 m/s^3 lasts D/v + v/a + a/j and reaches every limit."""
    d = 1.1
    v_lim, a_lim, j_lim = RIG
    profile = rest_to_rest(0.1, 0.1 + d, RIG)
    assert profile.duration == pytest.approx(d / v_lim + v_lim / a_lim + a_lim / j_lim, rel=1e-12)
    assert profile.duration == pytest.approx(0.765, rel=1e-12)
    np.testing.assert_allclose(profile.peak(), RIG, rtol=1e-12)
    mid = profile.sample(profile.duration / 2.0)
    assert mid.velocity == pytest.approx(v_lim, rel=1e-12)
    assert mid.position == pytest.approx(0.1 + d / 2.0, rel=1e-12)


def test_zero_distance_move():
    """A zero-length move has no segments, zero duration and rests at the target."""
    profile = rest_to_rest(0.7, 0.7, RIG)
    assert profile.duration == 0.0
    assert profile.segments == ()
    for t in (0.0, H, 1.0):
        assert tuple(profile.sample(t)) == (0.7, 0.0, 0.0, 0.0)
    assert profile.peak() == (0.0, 0.0, 0.0)


def test_peak_finds_velocity_extremum_inside_a_segment():
    """peak() finds a velocity maximum where a(t) crosses 0 inside a segment (hand values)."""
    # v(t) = 1 + 2 t - 2 t^2 on [0, 1]: max 1.5 at t = 0.5, a from 2 to -2.
    profile = JerkProfile(KinematicState(0.0, 1.0, 2.0), [Segment(1.0, -4.0)])
    assert profile.peak() == pytest.approx((1.5, 2.0, 4.0), rel=1e-15)
    mirrored = JerkProfile(KinematicState(0.0, -1.0, -2.0), [Segment(1.0, 4.0)])
    assert mirrored.peak() == pytest.approx((1.5, 2.0, 4.0), rel=1e-15)
    assert profile.sample(0.5) == pytest.approx((0.5 + 0.25 - 4.0 / 6.0 * 0.125, 1.5, 0.0, -4.0))


def test_sampling_in_shuffled_order_matches_analytic_curve():
    """Sampling in shuffled order (moving the cursor back) equals the analytic S-curve."""
    profile = rest_to_rest(0.0, 1.1, RIG)
    times = np.random.default_rng(7).permutation(np.linspace(0.0, profile.duration, 501))
    v_lim, a_lim, j_lim = RIG
    tj, ta = a_lim / j_lim, v_lim / a_lim - a_lim / j_lim
    for t in times:
        s = profile.sample(float(t))
        if t <= tj:  # first jerk phase, analytic
            assert s.position == pytest.approx(j_lim * t**3 / 6.0, rel=1e-12, abs=1e-15)
            assert s.acceleration == pytest.approx(j_lim * t, rel=1e-12, abs=1e-15)
        elif t <= tj + ta:  # constant acceleration
            assert s.acceleration == pytest.approx(a_lim, rel=1e-12)
        elif 2 * tj + ta < t < profile.duration - (2 * tj + ta):  # cruise
            assert s.velocity == pytest.approx(v_lim, rel=1e-12)


@pytest.mark.parametrize(
    'bad',
    [
        MotionLimits(0.0, 10.0, 100.0),
        MotionLimits(2.0, -1.0, 100.0),
        MotionLimits(2.0, 10.0, -5.0),
        MotionLimits(math.inf, 10.0, 100.0),
        MotionLimits(2.0, math.nan, 100.0),
        MotionLimits(2.0, 10.0, -math.inf),
    ],
)
def test_validate_rejects_non_positive_or_non_finite(bad):
    """MotionLimits.validate and rest_to_rest raise ValueError naming the bad limit."""
    name = next(n for n, v in bad._asdict().items() if not (math.isfinite(v) and v > 0))
    with pytest.raises(ValueError, match=f'{name} limit must be finite and positive'):
        bad.validate()
    with pytest.raises(ValueError, match=f'{name} limit'):
        rest_to_rest(0.0, 0.1, bad)


def test_validate_accepts_positive_limits():
    """Valid limits pass validate() without raising."""
    assert RIG.validate() is None
