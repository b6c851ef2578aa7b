"""Tests of the velocity estimators (ywagon_servo.estimators).

The true plant is the exact ZOH-sampled double integrator, simulated here, with an
optional constant force the model does not know.  Oracles: the closed-form Luenberger
gain K = [2 (1 - z), (1 - z)^2 / h] for the double pole z, whose error matrix
A = Phi - K C has A^N = z^N I + N z^(N-1) (A - z I); the error matrices of the dual and
integral observers built independently here from Eqs. 3.18-3.21 and 5.8; the steady
state of a constant force error, (I - A)^-1 times its input.  Convergence on the
emulated rig (WagonPlant) is in test_servo_seed_effects.py.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ywagon_common.parameters import ParameterError
from ywagon_servo.config import ServoConfig, default_integral_gains
from ywagon_servo.estimators import (
    DifferencedVelocity,
    DualObserver,
    Estimate,
    IntegralObserver,
    LuenbergerObserver,
    WindowedVelocity,
    make_estimator,
)

H = 420e-6
KF, MASS = 38.3, 30.0
G = KF / MASS
POLES = (-100.0, -100.0)
Z = math.exp(-2.0 * math.pi * 100.0 * H)


def current_sequence(n: int) -> np.ndarray:
    """A known, zero-mean-ish current: two sines plus a few steps (A)."""
    k = np.arange(n)
    i = 4.0 * np.sin(2 * np.pi * 17.0 * k * H) + 1.5 * np.sin(2 * np.pi * 93.0 * k * H + 0.3)
    i += np.where((k // 250) % 2 == 0, 0.8, -0.8)
    return i


def simulate(observer, x0, v0, currents, force=0.0):
    """Run plant and observer; return true states and the observer's estimates per step.

    force: a constant force (N) on the plant that the observer's model does not contain,
    with the plant's sign convention m x'' = Kf i - force.
    """
    phi = np.array([[1.0, H], [0.0, 1.0]])
    gamma = G * np.array([H * H / 2.0, H])
    gamma_force = np.array([H * H / 2.0, H]) / MASS
    x = np.array([x0, v0])
    truth, estimates = [], []
    for u in currents:
        y = float(x[0])
        est = observer.estimate(y)
        truth.append(x.copy())
        estimates.append((est.position, est.velocity, est.disturbance))
        observer.advance(y, float(u))
        x = phi @ x + gamma * u - gamma_force * force
    return np.array(truth), np.array(estimates)


def error_matrix():
    """Phi - K C with the closed-form gains for the double pole Z."""
    k1, k2 = 2.0 * (1.0 - Z), (1.0 - Z) ** 2 / H
    return np.array([[1.0 - k1, H], [-k2, 1.0]])


def test_error_decays_at_the_designed_rate():
    """From a wrong start the error is bounded by (|z|^N + N |z|^(N-1) |A - zI|) |e0|."""
    observer = LuenbergerObserver(H, KF, MASS, POLES)
    observer.reset(0.101, 0.0)  # truth starts at 0.1 m moving at -0.05 m/s
    currents = current_sequence(400)
    truth, est = simulate(observer, 0.1, -0.05, currents)
    err = truth - est[:, :2]
    e0 = err[0]
    np.testing.assert_allclose(e0, [-0.001, -0.05], rtol=1e-12)
    nilpotent = error_matrix() - Z * np.eye(2)
    for n in range(1, len(err)):
        bound = Z**n * np.linalg.norm(e0) + n * Z ** (n - 1) * np.linalg.norm(nilpotent @ e0)
        assert np.linalg.norm(err[n]) <= 1.000001 * bound + 1e-13, n
    # ...and not much faster either: the error after 60 steps is still of order N z^N.
    assert np.linalg.norm(err[60]) > 1e-3 * 60 * Z**60 * np.linalg.norm(e0)
    assert np.all(np.abs(err[300:]) < 1e-12)


def test_error_follows_the_closed_form_error_dynamics():
    """The estimation error equals A^N e0 with A built from the closed-form gains."""
    observer = LuenbergerObserver(H, KF, MASS, POLES)
    observer.reset(-0.0005, 0.2)
    truth, est = simulate(observer, 0.0, 0.0, current_sequence(150))
    err = truth - est[:, :2]
    a = error_matrix()
    expected = err[0].copy()
    for n in range(1, len(err)):
        expected = a @ expected
        np.testing.assert_allclose(err[n], expected, rtol=1e-6, atol=1e-13)


def test_error_is_independent_of_the_input():
    """With the right model the error does not depend on the current sequence."""
    runs = []
    for scale in (0.0, 1.0, -3.0):
        observer = LuenbergerObserver(H, KF, MASS, POLES)
        observer.reset(0.002, 0.0)
        truth, est = simulate(observer, 0.0, 0.01, scale * current_sequence(200))
        runs.append(truth - est[:, :2])
    np.testing.assert_allclose(runs[1], runs[0], atol=1e-13)
    np.testing.assert_allclose(runs[2], runs[0], atol=1e-13)


def test_exact_model_zero_error_tracks_exactly():
    """Correct model and zero initial error: the estimate equals the true state (1e-12)."""
    observer = LuenbergerObserver(H, KF, MASS, POLES)
    observer.reset(0.35, 0.02)
    truth, est = simulate(observer, 0.35, 0.02, current_sequence(3000))
    assert np.max(np.abs(truth[:, 1])) > 0.05  # the plant really moves
    np.testing.assert_allclose(est[:, :2], truth, rtol=0, atol=1e-12)


def test_estimate_is_the_prediction():
    """estimate(y) is the prediction made before y(k); the argument does not change it."""
    observer = LuenbergerObserver(H, KF, MASS, POLES)
    observer.reset(0.01, 0.5)
    assert observer.estimate(0.0) == observer.estimate(123.0) == Estimate(0.01, 0.5, 0.0)
    observer.advance(0.01, 0.0)  # zero innovation, zero current
    assert observer.estimate(0.0).position == pytest.approx(0.01 + H * 0.5, rel=1e-15)
    assert observer.estimate(0.0).velocity == pytest.approx(0.5, rel=1e-15)


# ----------------------------------------------------------------------------- model errors
G_FORCE = np.array([H * H / 2.0, H]) / MASS  # Gamma_D: a force's path into the model


def dual_error_matrix(cutoff_hz):
    """Eqs. 3.18-3.21 written as an error system, independently of the implementation.

    States [e_x, e_v, d - d^, d - d_eq(k-1)]; d_eq(k) = d^(k) - Gamma_D^+ K e_x(k) since
    the observer update contains -Gamma_D d^; Q by Tustin: d^(k+1) = a d^(k) +
    b (d_eq(k) + d_eq(k-1)), a + 2 b = 1.
    """
    k = np.array([2.0 * (1.0 - Z), (1.0 - Z) ** 2 / H])
    g = (np.linalg.pinv(G_FORCE[:, None]) @ k)[0]
    w = 2 * math.pi * cutoff_hz
    a, b = (2 - w * H) / (2 + w * H), w * H / (2 + w * H)
    top = np.column_stack([error_matrix(), -G_FORCE, np.zeros(2)])
    return np.vstack([top, [b * g, 0.0, a + b, b], [g, 0.0, 1.0, 0.0]])


def test_luenberger_is_biased_by_a_force_it_does_not_model():
    """With a 20 N unmodelled force the Luenberger error settles at (I - A)^-1 (-Gamma_D d)."""
    observer = LuenbergerObserver(H, KF, MASS, POLES)
    observer.reset(0.0, 0.0)
    truth, est = simulate(observer, 0.0, 0.0, current_sequence(3000), force=20.0)
    expected = np.linalg.solve(np.eye(2) - error_matrix(), -G_FORCE * 20.0)
    np.testing.assert_allclose((truth - est[:, :2])[-1], expected, rtol=1e-6)
    assert abs(expected[1]) > 1e-3  # a velocity bias of over 1 mm/s


@pytest.mark.parametrize('cutoff', [3.0, 10.0, 40.0])
def test_dual_observer_error_follows_eqs_3_18_to_3_21(cutoff):
    """The implementation's error equals the independent error system, step by step."""
    observer = DualObserver(H, KF, MASS, POLES, cutoff)
    np.testing.assert_allclose(observer.error_matrix(), dual_error_matrix(cutoff), rtol=1e-12)
    observer.reset(0.0005, 0.0)
    force = 15.0
    truth, est = simulate(observer, 0.0, 0.02, current_sequence(600), force=force)
    a = dual_error_matrix(cutoff)
    state = np.array([*(truth[0] - est[0, :2]), force, force])
    for n in range(1, len(truth)):
        state = a @ state
        np.testing.assert_allclose(truth[n] - est[n, :2], state[:2], rtol=1e-6, atol=1e-12)
        assert force - est[n, 2] == pytest.approx(state[2], rel=1e-6, abs=1e-9)


def test_dual_observer_removes_the_bias_and_estimates_the_force():
    """A constant unmodelled force: the dual observer's error goes to zero and d^ to the
    force (N, with the plant's sign); the Luenberger error does not (thesis Fig. 5.6)."""
    observer = DualObserver(H, KF, MASS, POLES, 10.0)
    observer.reset(0.0, 0.0)
    truth, est = simulate(observer, 0.0, 0.0, current_sequence(4000), force=-12.0)
    np.testing.assert_allclose(truth[-1] - est[-1, :2], 0.0, atol=1e-12)
    assert est[-1, 2] == pytest.approx(-12.0, rel=1e-9)
    radius = max(abs(np.linalg.eigvals(dual_error_matrix(10.0))))
    assert radius == pytest.approx(math.exp(-2 * math.pi * 13.9 * H), abs=2e-4)  # -13.9 Hz


@pytest.mark.parametrize('cutoff', [200.0, 1000.0])
def test_dual_observer_with_too_fast_a_filter_is_refused(cutoff):
    """Above about 150 Hz at 420 us the error dynamics diverge: ValueError at design."""
    assert max(abs(np.linalg.eigvals(dual_error_matrix(cutoff)))) > 1.0
    with pytest.raises(ValueError, match='dual observer is unstable'):
        DualObserver(H, KF, MASS, POLES, cutoff)


def integral_error_matrix(gains):
    """Eq. 5.8 as an error system: [e(k+1), alpha(k+1)] from [e(k), alpha(k)]."""
    top = np.column_stack([error_matrix(), -np.asarray(gains)])
    return np.vstack([top, [1.0, 0.0, 1.0]])


@pytest.mark.parametrize('gains', [default_integral_gains(H), (0.002, 1.0)])
def test_integral_observer_error_follows_eq_5_8(gains):
    """The implementation's error equals Eq. 5.8's error system, step by step."""
    observer = IntegralObserver(H, KF, MASS, POLES, gains)
    np.testing.assert_allclose(observer.error_matrix(), integral_error_matrix(gains), rtol=1e-12)
    observer.reset(-0.0002, 0.01)
    truth, est = simulate(observer, 0.0, 0.0, current_sequence(500))
    a = integral_error_matrix(gains)
    state = np.array([*(truth[0] - est[0, :2]), 0.0])
    for n in range(1, len(truth)):
        state = a @ state
        np.testing.assert_allclose(truth[n] - est[n, :2], state[:2], rtol=1e-6, atol=1e-12)


def test_integral_observer_default_gains_leave_no_velocity_bias():
    """Along Gamma_D the integral observer's static error is zero in position and
    velocity, and its correction expressed as a force is the unmodelled force."""
    observer = IntegralObserver(H, KF, MASS, POLES, default_integral_gains(H))
    observer.reset(0.0, 0.0)
    truth, est = simulate(observer, 0.0, 0.0, current_sequence(8000), force=20.0)
    np.testing.assert_allclose(truth[-1] - est[-1, :2], 0.0, atol=1e-10)
    assert est[-1, 2] == pytest.approx(20.0, rel=1e-6)
    poles = np.log(
        np.linalg.eigvals(integral_error_matrix(default_integral_gains(H))).astype(complex)
    ) / (2 * math.pi * H)
    np.testing.assert_allclose(np.sort(poles.real), [-131.2, -57.5, -11.8], atol=0.1)
    assert np.all(np.abs(poles.imag) < 1e-6)


def test_integral_observer_default_follows_the_sample_period():
    """With no gains given, make_estimator uses the default design for the period: at
    210 us the error modes stay real and near those at 420 us; given gains are used."""
    config = ServoConfig(sample_period=210e-6, velocity_estimator='integral_observer')
    observer = make_estimator(config)
    assert observer.describe()['integral_observer_gains'] == list(default_integral_gains(210e-6))
    poles = np.log(np.linalg.eigvals(observer.error_matrix()).astype(complex)) / (
        2 * math.pi * 210e-6
    )
    np.testing.assert_allclose(np.sort(poles.real), [-127.0, -63.4, -9.7], atol=0.1)
    given = make_estimator(dataclasses.replace(config, integral_observer_gains=(0.001, 2.0)))
    assert given.describe()['integral_observer_gains'] == [0.001, 2.0]
    with pytest.raises(ParameterError, match='needs two gains'):
        ServoConfig(integral_observer_gains=(1.0,))


def test_integral_observer_printed_gain_is_unstable():
    """K_i = [1, 100] (the garbled print read literally) diverges: refused at design."""
    assert max(abs(np.linalg.eigvals(integral_error_matrix((1.0, 100.0))))) > 1.0
    with pytest.raises(ValueError, match='integral observer is unstable'):
        IntegralObserver(H, KF, MASS, POLES, (1.0, 100.0))


# ----------------------------------------------------------------------------- model-free
def test_raw_difference_is_the_backward_difference():
    """v(k) = (y(k) - y(k-1)) / h; the position is the measurement itself."""
    estimator = DifferencedVelocity(H)
    estimator.reset(0.1, 0.5)
    assert estimator.estimate(0.1) == Estimate(0.1, pytest.approx(0.5))
    estimator.advance(0.1, 123.0)  # the current is ignored
    assert estimator.estimate(0.1 + 0.5e-6) == Estimate(
        0.1 + 0.5e-6, pytest.approx(0.5e-6 / H, rel=1e-9)
    )


def _windowed_run(velocity, steps=40, resolution=0.5e-6, **window):
    settings_ = dict(min_samples=1, max_samples=8, window_counts=2.0) | window
    estimator = WindowedVelocity(H, resolution, **settings_)
    estimator.reset(0.2, velocity)
    estimates = []
    for k in range(steps):
        y = math.floor((0.2 + velocity * k * H) / resolution) * resolution
        estimates.append(estimator.estimate(y).velocity)
        estimator.advance(y, 0.0)
    return np.array(estimates)


def test_filtered_difference_equals_the_raw_difference_at_speed():
    """At 0.5 m/s one period spans 420 counts: the window is one sample (the raw value)."""
    estimates = _windowed_run(0.5)
    np.testing.assert_allclose(estimates[2:], 0.5, atol=0.5e-6 / H)


def test_filtered_difference_uses_the_widest_window_near_standstill():
    """At 0.2 mm/s (0.17 counts per period) the window is max_samples = 8 periods, so the
    quantisation error is at most one count over 8 periods."""
    estimates = _windowed_run(0.2e-3, steps=200)
    assert np.max(np.abs(estimates[50:] - 0.2e-3)) <= 0.5e-6 / (8 * H) * 1.0001


@pytest.mark.parametrize('velocity', [0.2e-3, 1.0e-3, 2.0e-3])
def test_filtered_difference_is_less_noisy_than_the_raw_difference_at_low_speed(velocity):
    """Below two counts per period the window widens: the spread is smaller than the raw
    difference's, and the mean is still the velocity (the window is sized from the
    displacement over the longest window, which does not bias it)."""
    estimates = _windowed_run(velocity, steps=2000)[50:]
    raw = _windowed_run(velocity, steps=2000, max_samples=1)[50:]
    assert np.mean(estimates) == pytest.approx(velocity, rel=0.002)
    assert np.std(estimates) < 0.7 * np.std(raw)


def test_filtered_difference_rejects_inverted_window_limits():
    """min_samples > max_samples is a ValueError."""
    with pytest.raises(ValueError, match='min_samples <= max_samples'):
        WindowedVelocity(H, 0.5e-6, 4, 2, 2.0)


# ----------------------------------------------------------------------------- factory
@pytest.mark.parametrize(
    'kind, cls',
    [
        ('luenberger', LuenbergerObserver),
        ('dual_observer', DualObserver),
        ('integral_observer', IntegralObserver),
        ('raw_difference', DifferencedVelocity),
        ('filtered_difference', WindowedVelocity),
    ],
)
def test_make_estimator_builds_the_configured_kind(kind, cls):
    """make_estimator builds the class the velocity_estimator parameter names."""
    estimator = make_estimator(dataclasses.replace(ServoConfig(), velocity_estimator=kind))
    assert type(estimator) is cls
    assert estimator.describe()['kind'] == kind


@pytest.mark.parametrize('kind', ['kalman_filter', 'Luenberger', ''])
def test_unknown_estimator_is_refused_by_the_parameter(kind):
    """An unknown velocity_estimator is a ParameterError listing the choices."""
    with pytest.raises(ParameterError, match="velocity_estimator.*'luenberger', 'dual_observer'"):
        ServoConfig(velocity_estimator=kind)


def test_make_estimator_names_the_parameter_of_an_unstable_design():
    """The factory's errors name the parameter to change."""
    config = dataclasses.replace(
        ServoConfig(), velocity_estimator='integral_observer', integral_observer_gains=(1.0, 100.0)
    )
    with pytest.raises(ParameterError, match="'integral_observer_gains' = \\[1.0, 100.0\\]"):
        make_estimator(config)
