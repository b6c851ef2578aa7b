"""Oracle tests of the pole-placement design (ywagon_servo.control_design).

In the style of python-control's statefbk tests: fixed inputs, assert_allclose against
independent oracles -- the thesis's Maple closed form (App. C), scipy.signal.place_poles,
the exact ZOH discretisation via scipy.linalg.expm, and closed-form observer gains.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.signal import place_poles

from ywagon_servo.control_design import (
    ackermann,
    augmented_model,
    discrete_double_integrator,
    discrete_poles,
    observer_gains,
    state_feedback_gains,
)

H = 420e-6
KF = 38.3
AIR = dict(mass=30.0, poles=(-70.0, -50.0, -40.0))
BALL = dict(mass=40.0, poles=(-100.0, -30.0, -80.0))


def maple_gains(z, h, kf, m):
    """The thesis's Maple closed form for u = -[L1 L2 L3] [x v xN] (discrete poles z)."""
    p1, p2, p3 = z
    s1 = p1 + p2 + p3
    s2 = p1 * p2 + p2 * p3 + p1 * p3
    s3 = p1 * p2 * p3
    l1 = m * (2 + s3 - s1) / (h * h * kf)
    l2 = -m * (-11 + 2 * s3 + 2 * s1 + s2) / (6 * h * kf)
    l3 = m * (-1 + s3 + s1 - s2) / (h**3 * kf)
    return np.array([l1, l2, l3])


def z_of(poles_hz, h):
    """Independent pole map z = exp(2 pi p h)."""
    return np.array([math.exp(2.0 * math.pi * p * h) for p in poles_hz])


def maple_phi_gamma(h, g):
    """Phi_aug and Gamma_aug as printed in the thesis."""
    phi = np.array([[1.0, h, 0.0], [0.0, 1.0, 0.0], [-h, -h * h / 2.0, 1.0]])
    gamma = g * np.array([h * h / 2.0, h, -(h**3) / 6.0])
    return phi, gamma


# ----------------------------------------------------------------------------- pole map
def test_discrete_poles_map():
    """discrete_poles maps Hz poles to exp(2 pi p h)."""
    np.testing.assert_allclose(
        discrete_poles([-70.0, -50.0, -40.0], H),
        [
            math.exp(-2 * math.pi * 70 * H),
            math.exp(-2 * math.pi * 50 * H),
            math.exp(-2 * math.pi * 40 * H),
        ],
        rtol=1e-14,
    )
    np.testing.assert_allclose(discrete_poles([-100.0], H), [0.7680551159101003], rtol=1e-13)


# ----------------------------------------------------------------------------- Maple oracle
@pytest.mark.parametrize('rig', [AIR, BALL], ids=['air', 'ball'])
@pytest.mark.parametrize('h', [420e-6, 210e-6])
def test_gains_match_maple(rig, h):
    """state_feedback_gains equals the thesis's Maple closed form."""
    gains = state_feedback_gains(rig['poles'], h, KF, rig['mass'])
    expected = maple_gains(z_of(rig['poles'], h), h, KF, rig['mass'])
    np.testing.assert_allclose(gains, expected, rtol=1e-9)


def test_gains_fixed_values_air_rig():
    """Air-rig gains at 420 us equal fixed values (from the Maple formula, 12 digits)."""
    gains = state_feedback_gains((-70.0, -50.0, -40.0), H, KF, 30.0)
    np.testing.assert_allclose(
        gains, [2.13320438100e05, 6.86477057273e02, -2.20819768119e07], rtol=1e-9
    )


def test_gains_fixed_values_ball_rig():
    """Ball-rig gains at 420 us equal fixed values (from the Maple formula, 12 digits)."""
    gains = state_feedback_gains((-100.0, -30.0, -80.0), H, KF, 40.0)
    np.testing.assert_allclose(
        gains, [4.31752735422e05, 1.14722669703e03, -4.73645198810e07], rtol=1e-9
    )


def test_gains_scale_with_mass_over_force_constant():
    """Doubling m/Kf doubles every gain (u enters the model through Kf/m only)."""
    base = state_feedback_gains(AIR['poles'], H, KF, 30.0)
    np.testing.assert_allclose(
        state_feedback_gains(AIR['poles'], H, KF / 2.0, 30.0), 2.0 * base, rtol=1e-12
    )
    np.testing.assert_allclose(
        state_feedback_gains(AIR['poles'], H, KF, 60.0), 2.0 * base, rtol=1e-12
    )


def test_pole_order_does_not_matter():
    """Permuting the poles gives the same gains."""
    np.testing.assert_allclose(
        state_feedback_gains((-40.0, -70.0, -50.0), H, KF, 30.0),
        maple_gains(z_of(AIR['poles'], H), H, KF, 30.0),
        rtol=1e-9,
    )


# ----------------------------------------------------------------------------- place_poles
@pytest.mark.parametrize(
    'poles, mass',
    [
        ((-70.0, -50.0, -40.0), 30.0),
        ((-100.0, -30.0, -80.0), 40.0),
        ((-300.0, -200.0, -20.0), 12.5),
        ((-5.0, -2.0, -1.0), 100.0),
    ],
)
def test_gains_match_place_poles(poles, mass):
    """Gains equal scipy.signal.place_poles for distinct poles (place_poles is iterative)."""
    phi, gamma = maple_phi_gamma(H, KF / mass)
    reference = place_poles(phi, gamma[:, None], z_of(poles, H)).gain_matrix[0]
    np.testing.assert_allclose(state_feedback_gains(poles, H, KF, mass), reference, rtol=1e-8)


def test_ackermann_generic_system_matches_place_poles():
    """ackermann places poles of a generic (non-integrator) 3-state system like place_poles."""
    rng = np.random.default_rng(20240601)
    phi = rng.normal(size=(3, 3))
    gamma = rng.normal(size=3)
    z = np.array([0.5, -0.2, 0.1])
    gain = ackermann(phi, gamma, z)
    reference = place_poles(phi, gamma[:, None], z).gain_matrix[0]
    np.testing.assert_allclose(gain, reference, rtol=1e-9)
    np.testing.assert_allclose(
        np.sort(np.linalg.eigvals(phi - np.outer(gamma, gain)).real), np.sort(z), atol=1e-10
    )


@pytest.mark.parametrize('rig', [AIR, BALL], ids=['air', 'ball'])
def test_closed_loop_eigenvalues(rig):
    """eig(Phi_aug - Gamma_aug L) equals the mapped poles (and so does the char. polynomial)."""
    phi, gamma = maple_phi_gamma(H, KF / rig['mass'])
    gains = state_feedback_gains(rig['poles'], H, KF, rig['mass'])
    closed = phi - np.outer(gamma, gains)
    z = z_of(rig['poles'], H)
    eig = np.linalg.eigvals(closed)
    assert np.max(np.abs(eig.imag)) < 1e-9
    np.testing.assert_allclose(np.sort(eig.real), np.sort(z), rtol=1e-9)
    np.testing.assert_allclose(np.poly(closed), np.poly(z), rtol=0, atol=1e-12)


# ----------------------------------------------------------------------------- model
@pytest.mark.parametrize('h, g', [(420e-6, 38.3 / 30.0), (210e-6, 38.3 / 40.0), (1e-3, 2.0)])
def test_augmented_model_equals_exact_zoh(h, g):
    """augmented_model equals expm of the continuous augmented system (ZOH, independent)."""
    a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    b = np.array([[0.0], [g], [0.0]])
    m = np.zeros((4, 4))
    m[:3, :3] = a
    m[:3, 3:] = b
    e = expm(m * h)
    phi, gamma = augmented_model(h, g)
    np.testing.assert_allclose(phi, e[:3, :3], rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(gamma, e[:3, 3], rtol=1e-12, atol=1e-22)
    np.testing.assert_allclose(phi, maple_phi_gamma(h, g)[0], rtol=1e-15)
    np.testing.assert_allclose(gamma, maple_phi_gamma(h, g)[1], rtol=1e-15)


def test_double_integrator_equals_exact_zoh():
    """discrete_double_integrator equals expm of x'' = g u with ZOH."""
    h, g = H, KF / 30.0
    m = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, g], [0.0, 0.0, 0.0]])
    e = expm(m * h)
    phi, gamma = discrete_double_integrator(h, g)
    np.testing.assert_allclose(phi, e[:2, :2], rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(gamma, e[:2, 2], rtol=1e-12, atol=1e-22)


# ----------------------------------------------------------------------------- observer
@pytest.mark.parametrize('h, mass', [(420e-6, 30.0), (210e-6, 40.0)])
def test_observer_repeated_poles(h, mass):
    """eig(Phi - K C) is the double pole z of -100 Hz: char. poly (s - z)^2, a Jordan block."""
    z = math.exp(-2.0 * math.pi * 100.0 * h)
    k = observer_gains((-100.0, -100.0), h, KF, mass)
    # Closed form for Phi = [[1, h], [0, 1]], C = [1, 0]: K1 = 2 (1 - z), K2 = (1 - z)^2 / h.
    np.testing.assert_allclose(k, [2.0 * (1.0 - z), (1.0 - z) ** 2 / h], rtol=1e-9)
    phi = np.array([[1.0, h], [0.0, 1.0]])
    closed = phi - np.outer(k, [1.0, 0.0])
    np.testing.assert_allclose(np.poly(closed), [1.0, -2.0 * z, z * z], rtol=1e-12)
    n = closed - z * np.eye(2)
    np.testing.assert_allclose(n @ n, np.zeros((2, 2)), atol=1e-12)
    assert np.max(np.abs(n)) > 1e-3  # defective: a single Jordan block


def test_observer_distinct_poles_match_place_poles():
    """For distinct poles the observer gain equals place_poles on the dual system."""
    phi = np.array([[1.0, H], [0.0, 1.0]])
    z = z_of((-150.0, -80.0), H)
    reference = place_poles(phi.T, np.array([[1.0], [0.0]]), z).gain_matrix[0]
    np.testing.assert_allclose(observer_gains((-150.0, -80.0), H, KF, 30.0), reference, rtol=1e-8)


def test_place_poles_refuses_repeated_poles():
    """Sanity check of the premise: place_poles cannot place the repeated observer poles."""
    phi = np.array([[1.0, H], [0.0, 1.0]])
    z = z_of((-100.0, -100.0), H)
    with pytest.raises(ValueError):
        place_poles(phi.T, np.array([[1.0], [0.0]]), z)


# ----------------------------------------------------------------------------- errors
@pytest.mark.parametrize(
    'poles', [(-70.0, -50.0, 0.0), (10.0, -50.0, -40.0), (-70.0, 1e-9, -40.0)]
)
def test_unstable_poles_rejected(poles):
    """Poles >= 0 Hz raise ValueError saying they must be strictly negative."""
    with pytest.raises(ValueError, match='strictly negative'):
        state_feedback_gains(poles, H, KF, 30.0)
    with pytest.raises(ValueError, match='strictly negative'):
        discrete_poles(poles, H)


@pytest.mark.parametrize(
    'poles', [(-70.0, math.nan, -40.0), (-math.inf, -50.0, -40.0), (math.inf, -50.0, -40.0)]
)
def test_non_finite_poles_rejected(poles):
    """NaN or infinite poles raise ValueError saying they must be finite."""
    with pytest.raises(ValueError, match='must be finite'):
        state_feedback_gains(poles, H, KF, 30.0)
    with pytest.raises(ValueError, match='must be finite'):
        observer_gains(poles[:2], H, KF, 30.0)


def test_empty_poles_rejected():
    """An empty pole list raises ValueError."""
    with pytest.raises(ValueError, match='non-empty'):
        discrete_poles([], H)


@pytest.mark.parametrize('poles', [(-70.0, -50.0), (-70.0, -50.0, -40.0, -30.0)])
def test_wrong_pole_count_state_feedback(poles):
    """state_feedback_gains needs exactly 3 poles."""
    with pytest.raises(ValueError, match='needs 3 poles'):
        state_feedback_gains(poles, H, KF, 30.0)


@pytest.mark.parametrize('poles', [(-100.0,), (-100.0, -100.0, -100.0)])
def test_wrong_pole_count_observer(poles):
    """observer_gains needs exactly 2 poles."""
    with pytest.raises(ValueError, match='needs 2 poles'):
        observer_gains(poles, H, KF, 30.0)


def test_wrong_pole_count_ackermann():
    """ackermann needs one pole per state."""
    phi, gamma = augmented_model(H, KF / 30.0)
    with pytest.raises(ValueError, match='need 3 poles for a 3-state model, got 2'):
        ackermann(phi, gamma, [0.9, 0.8])


def test_unreachable_zero_input_rejected():
    """ackermann rejects gamma = 0 cleanly: 'not reachable' ValueError, no NaN warnings."""
    phi, _ = augmented_model(H, KF / 30.0)
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        with pytest.raises(ValueError, match='not reachable'):
            ackermann(phi, np.zeros(3), z_of(AIR['poles'], H))


def test_zero_input_raises_some_value_error():
    """gamma = 0 never returns gains: a ValueError (of some kind) is raised."""
    phi, _ = augmented_model(H, KF / 30.0)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', RuntimeWarning)
        with pytest.raises(ValueError):
            ackermann(phi, np.zeros(3), z_of(AIR['poles'], H))


def test_unreachable_decoupled_mode_rejected():
    """ackermann rejects a pair with a mode the input cannot reach."""
    phi = np.diag([0.5, 0.9])
    with pytest.raises(ValueError, match='not reachable'):
        ackermann(phi, np.array([1.0, 0.0]), [0.1, 0.2])
    # The augmented model without the input path into v is unreachable as well.
    phi_aug, _ = augmented_model(H, 1.0)
    with pytest.raises(ValueError, match='not reachable'):
        ackermann(phi_aug, np.array([0.0, 0.0, 1.0]), [0.1, 0.2, 0.3])
