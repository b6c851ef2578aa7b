"""Tests of the Kalman filter estimator (ywagon_servo.kalman).

Oracles computed independently here: the Riccati solution by scipy (LAPACK's
generalized Schur method, not the doubling of the module); the true plant as the
continuous double integrator m x'' = Kf u(t - tau) - d integrated in closed form over
each piece where the delayed current is constant (and its accelerometer as the change
of that velocity over the period, plus an offset); the estimation error's dynamics
e(k+1) = A (I - K C) e(k) by numpy.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg

from ywagon_common.parameters import ParameterError
from ywagon_servo.config import ServoConfig
from ywagon_servo.estimators import make_estimator
from ywagon_servo.kalman import KalmanObserver, solve_dare_filter

H = 420e-6
KF, MASS = 38.3, 30.0
TAU = 2 * H + 215e-6
NOISE = dict(force_noise=1.0, disturbance_noise=2.0, measurement_noise=1.44e-7)


def observer(order: int = 1, tau: float = TAU, received: int = 1, **kwargs) -> KalmanObserver:
    return KalmanObserver(
        H, KF, MASS, tau, received, disturbance_order=order, **{**NOISE, **kwargs}
    )


def currents(n: int) -> np.ndarray:
    k = np.arange(n)
    return 3.0 * np.sin(2 * np.pi * 23.0 * k * H) + np.where((k // 300) % 2 == 0, 1.0, -0.5)


def plant(u: np.ndarray, tau: float, force, x0: float = 0.1, v0: float = 0.0):
    """Positions at the samples k h of m x'' = Kf u(t - tau) - force(t), u held over each
    period from k h on; force piecewise constant per period (the value at its start).
    Each period splits where the delayed current changes; each piece is exact."""
    whole, fraction = math.floor(tau / H + 1e-9), tau - math.floor(tau / H + 1e-9) * H
    x, v = x0, v0
    out = []
    for k in range(len(u)):
        out.append(x)
        pieces = ((fraction, k - whole - 1), (H - fraction, k - whole))
        for length, index in pieces:
            if length <= 0.0:
                continue
            current = u[index] if index >= 0 else 0.0
            a = (KF * current - force(k * H)) / MASS
            x += v * length + 0.5 * a * length * length
            v += a * length
    return np.array(out), v


@pytest.mark.parametrize('order', [1, 2])
def test_riccati_solution_equals_scipy(order):
    obs = observer(order)
    a = np.array(obs.transition)
    n = a.shape[0]
    c = np.zeros((n, 1))
    c[0, 0] = 1.0
    # the module's process noise, rebuilt here
    force_path = np.array([H * H / (2 * MASS), H / MASS] + [0.0] * (n - 2))
    if order == 1:
        dist_path = np.array([-(H**3) / (6 * MASS), -H * H / (2 * MASS), H])
    else:
        dist_path = np.array([-(H**4) / (24 * MASS), -(H**3) / (6 * MASS), H * H / 2, H])
    q = NOISE['force_noise'] ** 2 * np.outer(force_path, force_path) + (
        NOISE['disturbance_noise'] / H
    ) ** 2 * np.outer(dist_path, dist_path)
    r = np.array([[NOISE['measurement_noise'] ** 2]])
    expected = scipy.linalg.solve_discrete_are(a.T, c, q, r)
    got = np.array(obs.covariance)
    np.testing.assert_allclose(got, expected, rtol=1e-6, atol=1e-30)
    gain = expected[:, 0] / (expected[0, 0] + r[0, 0])
    np.testing.assert_allclose(obs.gain, gain, rtol=1e-6)


def test_riccati_fixed_point_in_plain_python():
    a = [[1.0, H, -H * H / 60.0], [0.0, 1.0, -H / 30.0], [0.0, 0.0, 1.0]]
    q = [[1e-16, 0.0, 0.0], [0.0, 1e-12, 0.0], [0.0, 0.0, 1e-2]]
    p = np.array(solve_dare_filter(a, [[1.0, 0.0, 0.0]], q, [1e-14]))
    an, c = np.array(a), np.array([[1.0, 0.0, 0.0]])
    s = c @ p @ c.T + 1e-14
    rhs = an @ p @ an.T + np.array(q) - an @ p @ c.T @ np.linalg.inv(s) @ c @ p @ an.T
    np.testing.assert_allclose(p, rhs, rtol=1e-8, atol=1e-24)


@pytest.mark.parametrize('order', [1, 2])
def test_error_follows_the_error_matrix(order):
    """On the exact (delayed) model with a constant force, e(k+1) = A (I - K C) e(k)."""
    n = 2000
    u = currents(n)
    force = 7.0
    # the error of the prediction at k=1 onwards against the independent plant:
    obs2 = observer(order)
    obs2.reset(0.1, 0.0)
    m = np.array(obs2.error_matrix())
    e = np.zeros(m.shape[0])
    e[2] = force  # the unknown force is the initial disturbance error
    state_errors = []
    xs, vs = simulate_states(u, TAU, force)
    for k in range(n):
        est = obs2._state  # x^(k|k-1)
        state_errors.append([xs[k] - est[0], vs[k] - est[1], force - est[2]])
        obs2.advance(xs[k], u[k - 1] if k >= 1 else 0.0)
    state_errors = np.array(state_errors)
    predicted = [e[:3].copy()]
    for _ in range(n - 1):
        e = m @ e
        predicted.append(e[:3].copy())
    np.testing.assert_allclose(state_errors[:, 0], np.array(predicted)[:, 0], atol=1e-12)
    np.testing.assert_allclose(state_errors[:, 2], np.array(predicted)[:, 2], atol=1e-6 * force)
    assert abs(state_errors[-1, 2]) < 1e-6 * force
    assert abs(state_errors[-1, 1]) < 1e-9


def simulate_states(u: np.ndarray, tau: float, force: float):
    """Positions and velocities at the samples of the independent delayed plant."""
    xs, vs = [], []
    positions, _ = plant(u, tau, lambda t: force)
    # velocities: the same integration, read off per sample
    whole, fraction = math.floor(tau / H + 1e-9), tau - math.floor(tau / H + 1e-9) * H
    x, v = 0.1, 0.0
    for k in range(len(u)):
        xs.append(x)
        vs.append(v)
        for length, index in ((fraction, k - whole - 1), (H - fraction, k - whole)):
            if length <= 0.0:
                continue
            a = (KF * (u[index] if index >= 0 else 0.0) - force) / MASS
            x += v * length + 0.5 * a * length * length
            v += a * length
    np.testing.assert_allclose(xs, positions, atol=1e-15)
    return np.array(xs), np.array(vs)


def test_converges_on_the_delayed_plant_and_estimates_the_force():
    obs = observer()
    n = 4000
    u = currents(n)
    force = -5.0
    xs, vs = simulate_states(u, TAU, force)
    obs.reset(xs[0])
    for k in range(n - 1):
        obs.advance(xs[k], u[k - 1] if k >= 1 else 0.0)
    x, v, d = obs.estimate_values(xs[n - 1])
    assert x == pytest.approx(xs[n - 1], abs=1e-12)
    assert v == pytest.approx(vs[n - 1], abs=1e-8)
    assert d == pytest.approx(force, rel=1e-6)


def test_a_model_without_the_delay_is_biased_on_the_delayed_plant():
    """The same filter believing one period: its force estimate is off while the current
    varies (what the as-built rig does to the seed's observers)."""
    n = 4000
    u = currents(n)
    xs, vs = simulate_states(u, TAU, 0.0)
    good, wrong = observer(), observer(tau=H)
    worst = {id(good): 0.0, id(wrong): 0.0}
    for k in range(n - 1):
        for obs in (good, wrong):
            if k == 0:
                obs.reset(xs[0])
            if k > 2000:
                worst[id(obs)] = max(worst[id(obs)], abs(obs.estimate_values(xs[k])[1] - vs[k]))
            obs.advance(xs[k], u[k - 1] if k >= 1 else 0.0)
    assert worst[id(good)] < 1e-9
    assert worst[id(wrong)] > 1e-4


def test_coast_predicts_the_delayed_plant_without_a_measurement():
    """Missed samples: coast() carries the estimate with the current held, and the next
    sample finds it where the independent plant is (no correction needed)."""
    converged, missed, held = 2000, 7, 1.5
    u = currents(converged + missed + 1)
    u[converged - 1 :] = held  # the servo passes u(k - 1) at step k: held from there on
    xs, vs = simulate_states(u, TAU, 0.0)
    obs = observer()
    obs.reset(xs[0])
    for k in range(converged):
        obs.advance(xs[k], u[k - 1] if k >= 1 else 0.0)
    obs.coast(held, missed)
    k = converged + missed
    x, v, _ = obs.estimate_values(xs[k])
    assert x == pytest.approx(xs[k], abs=1e-12)
    assert v == pytest.approx(vs[k], abs=1e-8)
    # without the coast the estimate would be a period per missed sample behind
    stale = observer()
    stale.reset(xs[0])
    for k in range(converged):
        stale.advance(xs[k], u[k - 1] if k >= 1 else 0.0)
    assert abs(stale.estimate_values(xs[converged + missed])[1] - vs[converged + missed]) > 1e-5


def test_config_selects_and_checks_the_kalman_filter():
    config = dataclasses.replace(
        ServoConfig(), velocity_estimator='kalman', output_delay_periods=1, kalman_input_delay=TAU
    )
    estimator = make_estimator(config)
    assert isinstance(estimator, KalmanObserver)
    assert estimator.describe()['kind'] == 'kalman'
    with pytest.raises(ParameterError, match='kalman_input_delay'):
        _build(
            {'velocity_estimator': 'kalman', 'output_delay_periods': 1, 'kalman_input_delay': 1e-5}
        )
    with pytest.raises(ParameterError, match='kalman_disturbance_order'):
        _build({'kalman_disturbance_order': 3})
    with pytest.raises(ParameterError, match='position_feedback'):
        _build({'position_feedback': 'predicted'})


def _build(values: dict):
    from ywagon_common.parameters import build_config

    return build_config(ServoConfig, values)


# ------------------------------------------------------------------ the standstill family
STILL = (0.2, 0.05, 5e-7)


def _scipy_gain(noise: tuple[float, float, float]) -> np.ndarray:
    """The steady-state filter gain of the order-1 model for (force, disturbance,
    measurement) noise, by scipy."""
    obs = observer()
    a = np.array(obs.transition)
    force_path = np.array([H * H / (2 * MASS), H / MASS, 0.0])
    dist_path = np.array([-(H**3) / (6 * MASS), -H * H / (2 * MASS), H])
    q = noise[0] ** 2 * np.outer(force_path, force_path) + (noise[1] / H) ** 2 * np.outer(
        dist_path, dist_path
    )
    p = scipy.linalg.solve_discrete_are(
        a.T, np.array([[1.0], [0.0], [0.0]]), q, np.array([[noise[2] ** 2]])
    )
    return p[:, 0] / (p[0, 0] + noise[2] ** 2)


def test_standstill_family_is_the_riccati_gain_of_geometric_noise():
    """Each point of the family is the steady-state gain of the noise values geometric
    between the moving and the standstill set (scipy's DARE as the oracle)."""
    points = 5
    obs = observer(standstill_noise=STILL, blend_points=points)
    moving = (NOISE['force_noise'], NOISE['disturbance_noise'], NOISE['measurement_noise'])
    for point in range(points):
        a = point / (points - 1)
        obs.schedule(a)
        noise = tuple(m ** (1 - a) * s**a for m, s in zip(moving, STILL))
        np.testing.assert_allclose(obs.gain, _scipy_gain(noise), rtol=1e-6)
    assert obs.standstill_gain == obs.gain
    obs.schedule(0.0)
    np.testing.assert_allclose(obs.gain, _scipy_gain(moving), rtol=1e-6)


def test_schedule_keeps_the_state_and_the_error_follows_the_new_gain():
    """Switched to the standstill gain mid-run on the exact delayed model, the estimate
    is continuous and the error then follows A (I - K_s C) from where it was."""
    n, switch = 2500, 1200
    u = currents(n)
    force = 4.0
    xs, vs = simulate_states(u, TAU, force)
    obs = observer(standstill_noise=STILL, blend_points=2)
    obs.reset(0.1, 0.0)
    errors = []
    for k in range(n):
        if k == switch:
            before = list(obs._state)
            obs.schedule(1.0)
            assert obs._state == before
            m = np.array(obs.error_matrix())
            e = np.array([xs[k] - before[0], vs[k] - before[1], force - before[2]])
        if k >= switch:
            est = obs._state
            errors.append([xs[k] - est[0], vs[k] - est[1], force - est[2]])
        obs.advance(xs[k], u[k - 1] if k >= 1 else 0.0)
    predicted = [e]
    for _ in range(n - switch - 1):
        predicted.append(m @ predicted[-1])
    np.testing.assert_allclose(np.array(errors)[:, 0], np.array(predicted)[:, 0], atol=1e-12)
    np.testing.assert_allclose(np.array(errors)[:, 2], np.array(predicted)[:, 2], atol=1e-6)
    assert max(abs(np.linalg.eigvals(m))) < 1.0


def test_standstill_settings_are_checked_at_declaration():
    with pytest.raises(ParameterError, match='standstill_poles_hz'):
        _build({'standstill_poles_hz': [-10.0, -20.0]})
    with pytest.raises(ParameterError, match='standstill_poles_hz'):
        _build({'velocity_estimator': 'kalman', 'standstill_kalman_force_noise': 0.5})
    with pytest.raises(ParameterError, match='standstill_kalman_force_noise'):
        _build(
            {'standstill_poles_hz': [-10.0, -20.0, -15.0], 'standstill_kalman_force_noise': 0.5}
        )
    with pytest.raises(ParameterError, match='standstill_kalman_measurement_noise'):
        _build(
            {
                'standstill_poles_hz': [-10.0, -20.0, -15.0],
                'standstill_kalman_measurement_noise': 1e-7,
            }
        )


# ------------------------------------------------------------------ the accelerometer
ACCELEROMETER = dict(acceleration_noise=0.03, acceleration_bias_noise=0.03)


def fused(order: int = 1, **kwargs) -> KalmanObserver:
    return observer(order, **{**ACCELEROMETER, **kwargs})


@pytest.mark.parametrize('order', [1, 2])
def test_fused_riccati_solution_and_gains_equal_scipy(order):
    """Two measurements, the counts and the accelerometer: P from scipy's DARE with
    R = diag(r_x, r_a), K = P C^T (C P C^T + R)^-1 by numpy."""
    obs = fused(order)
    a = np.array(obs.transition)
    n = a.shape[0]
    assert n == (5 if order == 1 else 6)
    h = H
    c = np.zeros((2, n))
    c[0, 0] = 1.0
    c[1, 1], c[1, n - 2], c[1, n - 1] = 1.0 / h, -1.0 / h, 1.0
    np.testing.assert_array_equal(np.array(obs.measurement), c)
    force_path = np.zeros(n)
    force_path[:2] = [h * h / (2 * MASS), h / MASS]
    dist_path = np.zeros(n)
    if order == 1:
        dist_path[:3] = [-(h**3) / (6 * MASS), -h * h / (2 * MASS), h]
    else:
        dist_path[:4] = [-(h**4) / (24 * MASS), -(h**3) / (6 * MASS), h * h / 2, h]
    q = NOISE['force_noise'] ** 2 * np.outer(force_path, force_path) + (
        NOISE['disturbance_noise'] / h
    ) ** 2 * np.outer(dist_path, dist_path)
    q[n - 1, n - 1] += ACCELEROMETER['acceleration_bias_noise'] ** 2
    r = np.diag([NOISE['measurement_noise'] ** 2, ACCELEROMETER['acceleration_noise'] ** 2])
    expected = scipy.linalg.solve_discrete_are(a.T, c.T, q, r)
    np.testing.assert_allclose(np.array(obs.covariance), expected, rtol=1e-6, atol=1e-30)
    k = expected @ c.T @ np.linalg.inv(c @ expected @ c.T + r)
    np.testing.assert_allclose(obs.gain, k[:, 0], rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(obs.acceleration_gain, k[:, 1], rtol=1e-6, atol=1e-15)


def test_fused_error_follows_the_error_matrix_and_finds_force_and_offset():
    """On the exact delayed plant with a constant force and an accelerometer offset, the
    a-priori error [x, v, d, v(k-1), b] follows A (I - K C) from [0, 0, F, 0, b]; the
    filter ends with the force and the offset."""
    n, force, offset = 3000, -6.0, 0.2
    u = currents(n)
    xs, vs = simulate_states(u, TAU, force)
    readings = np.diff(np.concatenate(([0.0], vs))) / H + offset
    obs = fused()
    obs.reset(0.1, 0.0)
    obs.take_acceleration(0.0)  # the first reading sets the offset estimate: start it at 0
    m = np.array(obs.error_matrix())
    e = np.array([0.0, 0.0, force, 0.0, offset])
    for k in range(n):
        est = obs._state
        got = np.array([xs[k] - est[0], vs[k] - est[1], force - est[2], 0.0, offset - est[4]])
        got[3] = (vs[k - 1] if k >= 1 else 0.0) - est[3]
        assert got[0] == pytest.approx(e[0], abs=1e-12)
        assert got[1] == pytest.approx(e[1], abs=1e-9)
        assert got[2] == pytest.approx(e[2], abs=1e-6 * abs(force))
        assert got[3] == pytest.approx(e[3], abs=1e-9)
        assert got[4] == pytest.approx(e[4], abs=1e-6 * offset)
        obs.take_acceleration(readings[k])
        _, v, d = obs.estimate_values(xs[k])
        obs.advance(xs[k], u[k - 1] if k >= 1 else 0.0)
        e = m @ e
    assert d == pytest.approx(force, rel=1e-6)
    assert v == pytest.approx(vs[-1], abs=1e-9)
    assert obs._state[4] == pytest.approx(offset, rel=1e-6)


def test_the_accelerometer_sees_the_wagon_between_counts():
    """Counts of 0.5 um and an accelerometer of 0.01 m/s^2 noise on a wagon swaying
    within a count (0.3 um at 40 Hz, an unmodelled force): with the offset's walk slow
    against 40 Hz the fused velocity error is a fraction of the counts-only filter's
    (with a fast walk, the offset would take the sway up instead)."""
    n = 6000
    rng = np.random.default_rng(7)
    k = np.arange(n)
    xs = 0.1 + 0.3e-6 * np.sin(2 * np.pi * 40.0 * k * H)
    vs = 0.3e-6 * 2 * np.pi * 40.0 * np.cos(2 * np.pi * 40.0 * k * H)
    readings = np.diff(np.concatenate(([vs[0]], vs))) / H + rng.normal(0.0, 0.01, n)
    counts = np.floor(xs / 0.5e-6) * 0.5e-6
    errors = {}
    for label, obs in (
        ('counts', observer()),
        ('fused', fused(acceleration_noise=0.01, acceleration_bias_noise=1e-4)),
    ):
        obs.reset(counts[0], vs[0])
        found = []
        for step in range(n):
            obs.take_acceleration(readings[step])
            found.append(obs.estimate_values(counts[step])[1] - vs[step])
            obs.advance(counts[step], 0.0)
        errors[label] = float(np.sqrt(np.mean(np.square(found[1000:]))))
    assert errors['fused'] < 0.3 * errors['counts'], errors


def test_fused_settings_are_checked_at_declaration():
    with pytest.raises(ParameterError, match='kalman_acceleration_noise'):
        _build({'kalman_acceleration_noise': 0.03})  # luenberger: nothing to fuse it in
    with pytest.raises(ParameterError, match='standstill_kalman_acceleration_noise'):
        _build(
            {
                'velocity_estimator': 'kalman',
                'standstill_poles_hz': [-10.0, -20.0, -15.0],
                'standstill_kalman_acceleration_noise': 0.03,
            }
        )
    with pytest.raises(ParameterError, match='kalman_acceleration_bias_noise'):
        _build({'velocity_estimator': 'kalman', 'kalman_acceleration_bias_noise': 0.0})
    config = _build(
        {
            'velocity_estimator': 'kalman',
            'output_delay_periods': 1,
            'kalman_input_delay': TAU,
            'kalman_acceleration_noise': 0.03,
        }
    )
    estimator = make_estimator(config)
    assert estimator.fuses_acceleration
    assert estimator.describe()['kalman_acceleration_noise'] == 0.03
    assert not make_estimator(
        dataclasses.replace(config, kalman_acceleration_noise=0.0)
    ).fuses_acceleration


def test_fused_standstill_family_is_the_design_of_each_point():
    """With the accelerometer, each point of the family is the filter designed with the
    noise values geometric between the sets (the accelerometer's too): both gains."""
    points = 4
    still_fused = STILL + (0.3,)
    obs = fused(standstill_noise=still_fused, blend_points=points)
    moving = (*NOISE.values(), ACCELEROMETER['acceleration_noise'])
    for point in range(points):
        a = point / (points - 1)
        noise = [m ** (1 - a) * s**a for m, s in zip(moving, still_fused)]
        alone = fused(
            force_noise=noise[0],
            disturbance_noise=noise[1],
            measurement_noise=noise[2],
            acceleration_noise=noise[3],
        )
        obs.schedule(a)
        np.testing.assert_allclose(obs.gain, alone.gain, rtol=1e-9)
        np.testing.assert_allclose(obs.acceleration_gain, alone.acceleration_gain, rtol=1e-9)
    assert obs.describe()['kalman_standstill_acceleration_gain'] == list(obs.acceleration_gain)


def test_a_missing_reading_leaves_the_step_to_the_counts():
    """Steps without a reading correct by the counts alone: a wagon at rest stays at rest
    in the estimate, where the last reading held (3 m/s^2) would move the disturbance
    and the velocity (here mostly taken up by the offset state)."""
    found = {}
    for label, reading in (('missing', None), ('held', 3.0)):
        obs = fused()
        obs.reset(0.1, 0.0)
        obs.take_acceleration(0.0)  # the reading before the loss (and the offset)
        obs.advance(0.1, 0.0)
        for _ in range(50):
            obs.take_acceleration(reading)
            obs.advance(0.1, 0.0)
        found[label] = obs.estimate_values(0.1)
    assert found['missing'] == (0.1, 0.0, 0.0)
    assert abs(found['held'][2]) > 1e-3 and abs(found['held'][1]) > 1e-7, found['held']


def test_advance_reuses_the_correction_of_the_same_counts_only():
    """advance() after estimate_values() of the same counts gives the state advance()
    alone gives, bit for bit; after other counts it corrects by its own."""
    u = currents(400)
    plain, asked, other = fused(), fused(), fused()
    for obs in (plain, asked, other):
        obs.reset(0.1, 0.0)
    for step in range(400):
        y = 0.1 + 1e-6 * math.sin(step / 17.0)
        for obs in (plain, asked, other):
            obs.take_acceleration(0.2 * math.cos(step / 9.0))
        asked.estimate_values(y)
        other.estimate_values(y + 5e-7)
        for obs in (plain, asked, other):
            obs.advance(y, u[step])
        assert asked._state == plain._state
        assert other._state == plain._state


def test_the_first_reading_after_a_reset_is_the_offset():
    """A resting wagon whose accelerometer reads a 2 m/s^2 offset: the filter takes it
    as the offset at once and stays at rest; after a reset it takes the new one."""
    obs = fused()
    for offset in (2.0, -0.5):
        obs.reset(0.1, 0.0)
        for _ in range(200):
            obs.take_acceleration(offset)
            assert obs.estimate_values(0.1) == (0.1, 0.0, 0.0)
            obs.advance(0.1, 0.0)
        assert obs._state[-1] == offset
