"""Steady-state Kalman filter with disturbance states and a known input delay (no rclpy).

The thesis's observers (Sec. 3.4.4, 5.4-5.6) are placed on the double integrator and
assume the current acts at once (or, in the emulator's servo, one period later).  The
as-built rigs have a longer path from the sample to the force: the CMOT's whole periods
and the amplifier (Sec. 5.6.4, 8.2).  This estimator, the remedy Sec. 8.2 names ("a
better observer"), models

    m x'' = Kf u(t - tau) - d,            d' = w_d1 (order 1)  or  d'' = w_d2 (order 2)

sampled exactly with zero-order hold: tau = n h + f (0 <= f < h) makes the period k
driven by u(k-n-1) for its first f seconds and by u(k-n) for the rest.  The force
noise w_F (the amplifier's current noise and what the model lacks), the disturbance's
random walk and the encoder's noise (quantisation and jitter) are the stated
covariances; the gain is the steady-state Kalman gain of that model, from the discrete
algebraic Riccati equation solved by the structure-preserving doubling algorithm in
plain Python floats (ywagon_common.small_matrix: the same bits on every CPU).

d is the force with the sign of a resisting force (m x'' = Kf i - d), as in
:mod:`ywagon_servo.estimators`; with the servo's disturbance compensation the current
gets d^ / Kf, so d^ takes up every force the model lacks: friction and cogging errors,
the cable chain and a wrong force constant or mass (Kf u (1 - true/believed)).

The estimate at step k is the filtered one, x^(k|k), which uses y(k) already (the
thesis's predictive observers give x^(k|k-1)).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ywagon_common import small_matrix
from ywagon_servo.estimators import Estimator


def solve_dare_filter(
    a: Sequence[Sequence[float]],
    c: Sequence[float],
    q: Sequence[Sequence[float]],
    r: float,
    tolerance: float = 1e-13,
    max_iterations: int = 200,
) -> list[list[float]]:
    """The a-priori error covariance P of the steady-state Kalman filter of
    x(k+1) = A x(k) + w, y = C x + v, E[w w^T] = Q, E[v^2] = r:

        P = A P A^T + Q - A P C^T (C P C^T + r)^-1 C P A^T.

    Structure-preserving doubling (Chu et al. 2004) on the dual control problem
    (A^T, C^T): A_0 = A^T, G_0 = C^T C / r, H_0 = Q; quadratic convergence.  Raises
    ValueError if it does not converge (the model not detectable)."""
    n = len(a)
    ak = small_matrix.transpose(a)
    gk = [[c[i] * c[j] / r for j in range(n)] for i in range(n)]
    hk = small_matrix.as_matrix(q)
    eye = small_matrix.identity(n)
    for _ in range(max_iterations):
        w = small_matrix.inverse(small_matrix.add(eye, small_matrix.matmul(gk, hk)))
        aw = small_matrix.matmul(ak, w)
        a_next = small_matrix.matmul(aw, ak)
        g_next = small_matrix.add(
            gk, small_matrix.matmul(small_matrix.matmul(aw, gk), small_matrix.transpose(ak))
        )
        h_next = small_matrix.add(
            hk,
            small_matrix.matmul(
                small_matrix.matmul(small_matrix.transpose(ak), hk), small_matrix.matmul(w, ak)
            ),
        )
        change = max(abs(x - y) for row_x, row_y in zip(h_next, hk) for x, y in zip(row_x, row_y))
        scale = max(abs(x) for row in h_next for x in row)
        ak, gk, hk = a_next, g_next, h_next
        if not math.isfinite(scale):
            break
        if change <= tolerance * scale:
            # symmetrise against rounding
            return [[0.5 * (hk[i][j] + hk[j][i]) for j in range(n)] for i in range(n)]
    raise ValueError(
        'the Kalman filter\'s Riccati equation did not converge (is the '
        'model detectable and the noise positive?)'
    )


def _error_matrix(a: list[list[float]], gain: Sequence[float]) -> list[list[float]]:
    """A (I - K C) for a position measurement C = [1, 0, ...]."""
    n = len(a)
    i_kc = [
        [(1.0 if i == j else 0.0) - (gain[i] if j == 0 else 0.0) for j in range(n)]
        for i in range(n)
    ]
    return small_matrix.matmul(a, i_kc)


class KalmanObserver(Estimator):
    """Kalman filter of [x, v, d] (order 1) or [x, v, d, d'] (order 2), delayed input.

    Parameters
    ----------
    period, force_constant, mass
        Sample period h (s), Kf (N/A) and m (kg) the servo believes.
    input_delay
        tau (s), from the sample instant to when the current computed from it starts to
        drive the motor (the CMOT's whole periods plus the amplifier's delay), >= the
        servo's own belief received_delay_periods * h.
    received_delay_periods
        Which current the servo passes to advance() at step k: u(k - received), 0 or 1
        (the servo's output_delay_periods).
    force_noise
        RMS of the force noise per period (N): current noise x Kf and the unmodelled.
    disturbance_noise
        RMS per period of the disturbance's random walk: of d (N, order 1) or of d'
        (N/s, order 2).
    measurement_noise
        RMS of the encoder's error (m): quantisation q / sqrt 12 with its jitter.
    disturbance_order
        1: d a random walk; 2: d' a random walk (ramps of d followed without lag).
    standstill_noise, blend_points
        The standstill noise set (force, disturbance, measurement) and the size of the
        family from the moving set to it (each noise value geometric), whose gains
        schedule() picks; None: the moving set only.
    """

    def __init__(
        self,
        period: float,
        force_constant: float,
        mass: float,
        input_delay: float,
        received_delay_periods: int,
        force_noise: float,
        disturbance_noise: float,
        measurement_noise: float,
        disturbance_order: int = 1,
        standstill_noise: tuple[float, float, float] | None = None,
        blend_points: int = 2,
    ) -> None:
        h = period
        if disturbance_order not in (1, 2):
            raise ValueError(f'disturbance order must be 1 or 2, got {disturbance_order}')
        if input_delay < received_delay_periods * h - 1e-12 * h:
            raise ValueError(
                f'input delay {input_delay:g} s is shorter than the '
                f'{received_delay_periods} period(s) the servo feeds back'
            )
        whole = math.floor(input_delay / h + 1e-9)
        fraction = max(0.0, input_delay - whole * h)
        self._h, self._mass, self._kf = h, mass, force_constant
        self._order = disturbance_order
        self._delay = (whole, fraction)
        self._received = received_delay_periods
        self._noise = (force_noise, disturbance_noise, measurement_noise)
        b = force_constant / mass
        # period k: u(k-whole-1) for its first `fraction` s, u(k-whole) for the rest
        tail = h - fraction
        self._gamma_new = (b * tail * tail / 2.0, b * tail)
        self._gamma_old = (b * (fraction * h - fraction * fraction / 2.0), b * fraction)
        self._a = self._transition(h)
        n = len(self._a)
        #: the process-noise directions: the force noise and the disturbance's increment
        self._force_path = [h * h / (2.0 * mass), h / mass] + [0.0] * (n - 2)
        if disturbance_order == 1:
            self._increment_path = [-(h**3) / (6.0 * mass), -h * h / (2.0 * mass), h]
        else:
            self._increment_path = [
                -(h**4) / (24.0 * mass),
                -(h**3) / (6.0 * mass),
                h * h / 2.0,
                h,
            ]
        #: (P, K) of the moving noise set and, if given, of the family from it to the
        #: standstill set (blend_points of them, each noise value geometric)
        self._sets = [self._design(*self._noise)]
        if standstill_noise is not None:
            for point in range(1, blend_points):
                a = point / (blend_points - 1)
                self._sets.append(
                    self._design(
                        *(
                            moving ** (1.0 - a) * still**a
                            for moving, still in zip(self._noise, standstill_noise)
                        )
                    )
                )
        self._covariance, self._gain = self._sets[0]
        self._set_index = 0
        self._state = [0.0] * n  # x^(k|k-1)
        self._inputs = [0.0] * (whole + 2)  # u(k-received), u(k-received-1), ...

    def _transition(self, t: float) -> list[list[float]]:
        """Exact transition over t seconds of [x, v, d(, d')] with the input held at 0."""
        m = self._mass
        if self._order == 1:
            return [[1.0, t, -t * t / (2.0 * m)], [0.0, 1.0, -t / m], [0.0, 0.0, 1.0]]
        return [
            [1.0, t, -t * t / (2.0 * m), -(t**3) / (6.0 * m)],
            [0.0, 1.0, -t / m, -t * t / (2.0 * m)],
            [0.0, 0.0, 1.0, t],
            [0.0, 0.0, 0.0, 1.0],
        ]

    def _design(
        self, force_noise: float, disturbance_noise: float, measurement_noise: float
    ) -> tuple[list[list[float]], list[float]]:
        """(P, K_f) of one noise set: the a-priori covariance from the Riccati equation of
        the process noise per period (force_noise N RMS held over the period, the random
        walk's increment disturbance_noise per period, entering over it) and the
        measurement noise, and the filter gain.  Raises ValueError for an unstable
        filter."""
        if min(force_noise, disturbance_noise, measurement_noise) <= 0.0:
            raise ValueError('the noise RMS values must be positive')
        h, n = self._h, len(self._a)
        force_path, increment_path = self._force_path, self._increment_path
        q = [
            [
                force_noise**2 * force_path[i] * force_path[j]
                + (disturbance_noise / h) ** 2 * increment_path[i] * increment_path[j]
                for j in range(n)
            ]
            for i in range(n)
        ]
        r = measurement_noise**2
        p = solve_dare_filter(self._a, [1.0] + [0.0] * (n - 1), q, r)
        innovation_variance = p[0][0] + r
        gain = [p[i][0] / innovation_variance for i in range(n)]
        radius = small_matrix.spectral_radius(_error_matrix(self._a, gain))
        if radius >= 1.0:
            raise ValueError(f'the Kalman filter is unstable (spectral radius {radius:.4f})')
        return p, gain

    # ------------------------------------------------------------------ design values
    @property
    def gain(self) -> tuple[float, ...]:
        """The filter gain K_f (x: 1, v: 1/s, d: N/m, d': N/(m s))."""
        return tuple(self._gain)

    @property
    def transition(self) -> list[list[float]]:
        """A: the model's transition over one period (input apart)."""
        return [list(row) for row in self._a]

    @property
    def input_paths(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """(Gamma of u(k-n), Gamma of u(k-n-1)): position (m/A) and velocity (m/(s A))."""
        return self._gamma_new, self._gamma_old

    @property
    def covariance(self) -> list[list[float]]:
        """P, the a-priori error covariance of the steady state."""
        return [list(row) for row in self._covariance]

    def error_matrix(self) -> list[list[float]]:
        """A (I - K_f C): the a-priori estimation error's dynamics e(k+1) = .. e(k), with
        the gain in use."""
        return _error_matrix(self._a, self._gain)

    @property
    def standstill_gain(self) -> tuple[float, ...] | None:
        """The steady-state gain of the standstill noise set (None without one)."""
        return tuple(self._sets[-1][1]) if len(self._sets) > 1 else None

    def schedule(self, blend: float) -> None:
        """Use the gain of the family's point nearest blend (0: the moving noise set, 1:
        the standstill set); the state is kept.  Without a standstill set nothing
        changes."""
        index = round(blend * (len(self._sets) - 1))
        if index == self._set_index:
            return
        self._set_index = index
        self._covariance, self._gain = self._sets[index]

    # ------------------------------------------------------------------ the protocol
    def reset(self, position: float, velocity: float = 0.0) -> None:
        """Start from a known state (m, m/s), no disturbance, no current sent."""
        self._state = [position, velocity] + [0.0] * (len(self._a) - 2)
        self._inputs = [0.0] * len(self._inputs)

    def _filtered(self, measured_position: float) -> list[float]:
        innovation = measured_position - self._state[0]
        return [s + k * innovation for s, k in zip(self._state, self._gain)]

    def _carry(self, state: list[float], u_new: float, u_old: float) -> list[float]:
        """One period of the model from state with the two currents acting in it."""
        a = self._a
        out = [sum(a_ij * s for a_ij, s in zip(row, state)) for row in a]
        (p_new, v_new), (p_old, v_old) = self._gamma_new, self._gamma_old
        out[0] += p_new * u_new + p_old * u_old
        out[1] += v_new * u_new + v_old * u_old
        return out

    def estimate_values(self, measured_position: float) -> tuple[float, float, float]:
        """x^(k|k) and d^ (N)."""
        state = self._filtered(measured_position)
        return state[0], state[1], state[2]

    def advance(self, measured_position: float, model_current: float) -> None:
        """Correct with y(k), then predict step k+1 with the currents that drive period k."""
        self._state = self._carry(self._filtered(measured_position), *self._take(model_current))

    def _take(self, model_current: float) -> tuple[float, float]:
        """Enter the current the servo passes (u(k - received)); return the two that
        drive period k, u(k-n) and u(k-n-1)."""
        inputs = self._inputs
        inputs.insert(0, model_current)
        inputs.pop()
        offset = self._delay[0] - self._received
        return inputs[offset], inputs[offset + 1]

    def coast(self, model_current: float, periods: int) -> None:
        """Predict through the model alone, the current held, periods times."""
        for _ in range(periods):
            self._state = self._carry(self._state, *self._take(model_current))

    @property
    def estimates_disturbance(self) -> bool:
        """d^ is the force the servo compensates."""
        return True

    def describe(self) -> dict:
        """Kind, model and noise, gains."""
        force_noise, disturbance_noise, measurement_noise = self._noise
        return {
            'kind': 'kalman',
            'kalman_input_delay': self._delay[0] * self._h + self._delay[1],
            'kalman_force_noise': force_noise,
            'kalman_disturbance_noise': disturbance_noise,
            'kalman_measurement_noise': measurement_noise,
            'kalman_disturbance_order': self._order,
            'kalman_gain': list(self._sets[0][1]),
            **({'kalman_standstill_gain': list(self._sets[-1][1])} if len(self._sets) > 1 else {}),
        }
