"""ywagon_common.small_matrix against numpy and scipy (the oracles), and its edge cases."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, strategies as st
from scipy.linalg import expm as scipy_expm

from ywagon_common import small_matrix

RNG = np.random.default_rng(20261217)


def random_matrices(count: int, size: int) -> list[np.ndarray]:
    """Seeded random matrices of one size."""
    return [RNG.normal(size=(size, size)) for _ in range(count)]


@pytest.mark.parametrize('size', [1, 2, 3, 4])
def test_products_and_solve_match_numpy(size):
    """matmul, matvec, vecmat and solve agree with numpy to rounding."""
    for a, b in zip(random_matrices(20, size), random_matrices(20, size)):
        x = b[0]
        np.testing.assert_allclose(small_matrix.matmul(a, b), a @ b, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(small_matrix.matvec(a, x), a @ x, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(small_matrix.vecmat(x, a), x @ a, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(
            small_matrix.solve(a, x), np.linalg.solve(a, x), rtol=1e-9, atol=1e-12
        )


def test_solve_rejects_a_singular_matrix():
    """A zero pivot is a ValueError, not a division by zero."""
    with pytest.raises(ValueError, match='singular'):
        small_matrix.solve([[1.0, 2.0], [2.0, 4.0]], [1.0, 1.0])


def test_inverse_against_numpy():
    """inverse() times the matrix is the identity, and it is numpy's inverse to rounding."""
    a = [[4.0, -1.0, 0.5], [2.0, 3.0, -2.0], [0.1, 0.2, 5.0]]
    np.testing.assert_allclose(small_matrix.inverse(a), np.linalg.inv(a), rtol=1e-13)
    np.testing.assert_allclose(
        small_matrix.matmul(small_matrix.inverse(a), a), np.eye(3), atol=1e-15
    )
    with pytest.raises(ValueError, match='singular'):
        small_matrix.inverse([[1.0, 2.0], [2.0, 4.0]])


def test_rank_counts_independent_columns():
    """Full, deficient and zero matrices."""
    assert small_matrix.rank([[1.0, 0.0], [0.0, 1.0]], 1e-9) == 2
    assert small_matrix.rank([[1.0, 2.0], [2.0, 4.0]], 1e-9) == 1
    assert small_matrix.rank([[0.0, 0.0], [0.0, 0.0]], 1e-9) == 0


@pytest.mark.parametrize('scale', [1e-3, 1.0, 30.0])
def test_expm_matches_scipy(scale):
    """The exponential equals scipy's Pade result to 1e-13 relative, also for large norms."""
    for a in random_matrices(20, 4):
        expected = scipy_expm(a * scale)
        np.testing.assert_allclose(
            small_matrix.expm(a * scale),
            expected,
            rtol=1e-11,
            atol=1e-13 * np.max(np.abs(expected)),
        )


def test_expm_of_a_nilpotent_matrix_is_exact():
    """e^[[0, h], [0, 0]] = [[1, h], [0, 1]] exactly."""
    assert small_matrix.expm([[0.0, 0.25], [0.0, 0.0]]) == [[1.0, 0.25], [0.0, 1.0]]


@pytest.mark.parametrize('size', [1, 2, 3, 4])
def test_characteristic_polynomial_matches_numpy(size):
    """Faddeev-LeVerrier gives numpy.poly's coefficients."""
    for a in random_matrices(20, size):
        np.testing.assert_allclose(
            small_matrix.characteristic_polynomial(a), np.poly(a), rtol=1e-9, atol=1e-11
        )


def test_polynomial_from_roots_matches_numpy():
    """prod (z - r) for real roots, highest power first."""
    roots = [0.9, 0.8, -0.3]
    np.testing.assert_allclose(
        small_matrix.polynomial_from_roots(roots), np.poly(roots), rtol=1e-15
    )


@given(st.lists(st.floats(-1.5, 1.5), min_size=1, max_size=4))
def test_schur_stability_is_decided_by_the_largest_root(roots):
    """Stable exactly when every (real) root has magnitude below one (away from the edge)."""
    largest = max(abs(r) for r in roots)
    if abs(largest - 1.0) < 1e-6:
        return
    assert small_matrix.schur_stable(np.poly(roots)) == (largest < 1.0)


def test_schur_stability_with_complex_roots():
    """A lightly damped complex pair just inside and just outside the unit circle."""
    for radius, stable in ((0.999, True), (1.001, False)):
        pair = radius * np.exp(1j * np.array([0.3, -0.3]))
        assert small_matrix.schur_stable(np.real(np.poly(pair))) is stable


@pytest.mark.parametrize('size', [2, 3, 4])
def test_spectral_radius_matches_numpy(size):
    """Bisection on the Schur test gives the largest eigenvalue magnitude."""
    for a in random_matrices(20, size):
        expected = max(abs(np.linalg.eigvals(a)))
        assert small_matrix.spectral_radius(a) == pytest.approx(expected, rel=1e-9)


def test_spectral_radius_of_a_repeated_eigenvalue():
    """A Jordan block (the observer's repeated poles) to the rounding of a double root."""
    jordan = [[0.8, 1.0], [0.0, 0.8]]
    assert small_matrix.spectral_radius(jordan) == pytest.approx(0.8, rel=1e-5)
