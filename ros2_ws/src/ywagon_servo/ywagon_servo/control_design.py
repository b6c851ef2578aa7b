"""Controller and observer design by pole placement for the sampled wagon model.

The design model is the thesis's (Eq. 5.1-5.3 with viscous friction D = 0): a double
integrator x'' = (Kf/m) i, sampled with zero-order hold at period h, augmented with the
integral of the position error x_N' = -x.  Continuous poles s_i = 2*pi*p_i (p_i in Hz,
negative) are mapped to z_i = exp(s_i h) and placed with Ackermann's formula, which also
handles the repeated observer poles (-100, -100 Hz) that scipy's place_poles refuses.
The formula runs in plain Python floats, not numpy's BLAS: the gains are the same to the
last bit on every host, so a recorded run reproduces anywhere.

Notes
-----
For the augmented model the gains have the closed form of the thesis's Maple sheet
(App. C); the unit tests compare against it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ywagon_common import small_matrix


def discrete_double_integrator(period: float, gain: float) -> tuple[np.ndarray, np.ndarray]:
    """ZOH model x(k+1) = Phi x(k) + Gamma u(k) of x'' = gain * u, state [x, v].

    period: sample period h in s.  gain: Kf/m in (m/s^2)/A.
    """
    h = period
    phi = np.array([[1.0, h], [0.0, 1.0]])
    gamma = gain * np.array([h * h / 2.0, h])
    return phi, gamma


def augmented_model(period: float, gain: float) -> tuple[np.ndarray, np.ndarray]:
    """ZOH model of [x, v, x_N] with x_N' = -x (Eq. 5.3 discretised, thesis Sec. 5.2)."""
    h = period
    phi = np.array([[1.0, h, 0.0], [0.0, 1.0, 0.0], [-h, -h * h / 2.0, 1.0]])
    gamma = gain * np.array([h * h / 2.0, h, -(h**3) / 6.0])
    return phi, gamma


def discrete_poles(poles_hz: Sequence[float], period: float) -> np.ndarray:
    """Map continuous poles given in Hz (s = 2*pi*p) to z = exp(s h).

    Raises ValueError unless every pole is finite and strictly in the left half plane.
    The exponential is math.exp (the C library's), not numpy's: numpy picks a SIMD
    implementation per CPU, whose last bit can differ.
    """
    poles = np.asarray(poles_hz, dtype=float)
    if poles.ndim != 1 or poles.size == 0:
        raise ValueError(f'poles must be a non-empty list of numbers, got {poles_hz!r}')
    if not np.all(np.isfinite(poles)):
        raise ValueError(f'poles must be finite, got {list(poles_hz)}')
    if np.any(poles >= 0.0):
        raise ValueError(f'poles must be strictly negative (stable), got {list(poles_hz)} Hz')
    return np.array([math.exp(2.0 * math.pi * pole * period) for pole in poles.tolist()])


def ackermann(
    phi: np.ndarray, gamma: np.ndarray, z_poles: Sequence[float] | np.ndarray
) -> np.ndarray:
    """State-feedback gain L placing eig(Phi - Gamma L) at z_poles (single input).

    Computed in plain Python floats (ywagon_common.small_matrix), so the gains have the
    same bits on every CPU and with every BLAS kernel.  Raises ValueError if
    (Phi, Gamma) is not reachable.
    """
    phi_rows = small_matrix.as_matrix(phi)
    n = len(phi_rows)
    if len(z_poles) != n:
        raise ValueError(f'need {n} poles for a {n}-state model, got {len(z_poles)}')
    columns = [[float(v) for v in np.asarray(gamma, dtype=float).ravel()]]
    for _ in range(n - 1):
        columns.append(small_matrix.matvec(phi_rows, columns[-1]))
    # Scale columns before the rank test: the entries range over powers of h.
    norms = [math.sqrt(sum(v * v for v in column)) for column in columns]
    if (
        not all(math.isfinite(norm) and norm > 0.0 for norm in norms)
        or small_matrix.rank(
            small_matrix.transpose(
                [[v / norm for v in column] for column, norm in zip(columns, norms)]
            ),
            1e-9,
        )
        < n
    ):
        raise ValueError('the model is not reachable: its poles cannot be placed')
    characteristic = small_matrix.polynomial_from_roots([float(z) for z in z_poles])
    alpha = [[0.0] * n for _ in range(n)]
    for coefficient in characteristic:
        alpha = small_matrix.add(
            small_matrix.matmul(alpha, phi_rows), small_matrix.identity(n), coefficient
        )
    # The last row of the inverse reachability matrix W^-1: W^T x = e_n, W = columns.
    last_row = small_matrix.solve(columns, [0.0] * (n - 1) + [1.0])
    return np.array(small_matrix.vecmat(last_row, alpha))


def state_feedback_gains(
    poles_hz: Sequence[float], period: float, force_constant: float, mass: float
) -> np.ndarray:
    """Gains [L1, L2, L3] of u = -L [x, v, x_N] for the augmented model (A/m, A s/m, A/(m s)).

    poles_hz: three continuous closed-loop poles in Hz, e.g. (-70, -50, -40).
    """
    if len(poles_hz) != 3:
        raise ValueError(
            f'state feedback with integral action needs 3 poles, got {list(poles_hz)}'
        )
    phi, gamma = augmented_model(period, force_constant / mass)
    return ackermann(phi, gamma, discrete_poles(poles_hz, period))


def observer_gains(
    poles_hz: Sequence[float], period: float, force_constant: float, mass: float
) -> np.ndarray:
    """Gains [K1, K2] of the predictive observer x^(k+1) = Phi x^ + Gamma u + K (y - x^_1).

    poles_hz: two continuous observer poles in Hz, e.g. (-100, -100).  Placed on the dual
    system: eig(Phi - K C) = z_poles with C = [1, 0].
    """
    if len(poles_hz) != 2:
        raise ValueError(f'the position/velocity observer needs 2 poles, got {list(poles_hz)}')
    phi, _ = discrete_double_integrator(period, force_constant / mass)
    c = np.array([1.0, 0.0])
    return ackermann(phi.T, c, discrete_poles(poles_hz, period))
