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

With an accelerometer on the wagon (Sec. 8.2's encoder + accelerometer fusion, after Zhu
and Lamarche) the state grows by the velocity one period back and the sensor's offset,
[.., v(k-1), b], and the filter takes a second measurement, the mean acceleration over
the period just ended, (v(k) - v(k-1)) / h + b: the counts say where the wagon is, the
accelerometer how it moves between counts.  b is a random walk: it takes up the
sensor's own offset and whatever acceleration the accelerometer sees but the scale does
not -- the frame's, shaken or compliant, since the counts are against the frame and the
sensor is inertial -- so the accelerometer informs the filter above b's bandwidth only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ywagon_common import small_matrix
from ywagon_servo.estimators import Estimator


def solve_dare_filter(
    a: Sequence[Sequence[float]],
    c: Sequence[Sequence[float]],
    q: Sequence[Sequence[float]],
    r: Sequence[float],
    tolerance: float = 1e-13,
    max_iterations: int = 200,
) -> list[list[float]]:
    """The a-priori error covariance P of the steady-state Kalman filter of
    x(k+1) = A x(k) + w, y = C x + v, E[w w^T] = Q, E[v v^T] = R = diag(r) (c: the rows
    of C, r: each measurement's noise variance):

        P = A P A^T + Q - A P C^T (C P C^T + R)^-1 C P A^T.

    Structure-preserving doubling (Chu et al. 2004) on the dual control problem
    (A^T, C^T): A_0 = A^T, G_0 = C^T R^-1 C, H_0 = Q; quadratic convergence.  Raises
    ValueError if it does not converge (the model not detectable)."""
    n = len(a)
    ak = small_matrix.transpose(a)
    gk = [
        [sum(row[i] * row[j] / variance for row, variance in zip(c, r)) for j in range(n)]
        for i in range(n)
    ]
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


def _error_matrix(
    a: list[list[float]], c: Sequence[Sequence[float]], gains: Sequence[Sequence[float]]
) -> list[list[float]]:
    """A (I - K C): c the rows of C, gains the columns of K (one per measurement)."""
    n = len(a)
    i_kc = [
        [
            (1.0 if i == j else 0.0) - sum(gain[i] * row[j] for gain, row in zip(gains, c))
            for j in range(n)
        ]
        for i in range(n)
    ]
    return small_matrix.matmul(a, i_kc)


class KalmanObserver(Estimator):
    """Kalman filter of [x, v, d] (order 1) or [x, v, d, d'] (order 2), delayed input;
    with an accelerometer [.., v(k-1), b] too.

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
        The standstill noise set (force, disturbance, measurement and, with an
        accelerometer, acceleration) and the size of the family from the moving set to
        it (each noise value geometric), whose gains schedule() picks; None: the moving
        set only.
    acceleration_noise
        RMS of the accelerometer reading's error (m/s^2) the filter assumes: its noise
        and what the model lacks (the wagon's modes); 0: no accelerometer.
    acceleration_bias_noise
        RMS per period of the random walk of the accelerometer's offset b (m/s^2).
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
        standstill_noise: tuple[float, ...] | None = None,
        blend_points: int = 2,
        acceleration_noise: float = 0.0,
        acceleration_bias_noise: float = 0.0,
    ) -> None:
        h = period
        if disturbance_order not in (1, 2):
            raise ValueError(f'disturbance order must be 1 or 2, got {disturbance_order}')
        if input_delay < received_delay_periods * h - 1e-12 * h:
            raise ValueError(
                f'input delay {input_delay:g} s is shorter than the '
                f'{received_delay_periods} period(s) the servo feeds back'
            )
        self._fuses = acceleration_noise > 0.0
        if self._fuses and acceleration_bias_noise <= 0.0:
            raise ValueError("the accelerometer's offset needs a positive random walk")
        whole = math.floor(input_delay / h + 1e-9)
        fraction = max(0.0, input_delay - whole * h)
        self._h, self._mass = h, mass
        self._order = disturbance_order
        self._delay = (whole, fraction)
        self._received = received_delay_periods
        self._noise = (force_noise, disturbance_noise, measurement_noise) + (
            (acceleration_noise,) if self._fuses else ()
        )
        self._bias_noise = acceleration_bias_noise
        b = force_constant / mass
        # period k: u(k-whole-1) for its first `fraction` s, u(k-whole) for the rest
        tail = h - fraction
        self._gamma_new = (b * tail * tail / 2.0, b * tail)
        self._gamma_old = (b * (fraction * h - fraction * fraction / 2.0), b * fraction)
        self._a = self._transition(h)
        n = len(self._a)
        #: A's nonzero entries, (column, value) per row: the product with a finite state
        #: is the full row's, bit for bit (a zero entry only adds a signed zero)
        self._a_nonzero = [
            tuple((column, value) for column, value in enumerate(row) if value != 0.0)
            for row in self._a
        ]
        #: where the accelerometer's states sit: v(k-1), then b
        self._previous_velocity = 3 if disturbance_order == 1 else 4
        #: the rows of C: the counts and, if fused, the accelerometer
        self._c = [[1.0] + [0.0] * (n - 1)]
        if self._fuses:
            row = [0.0] * n
            row[1], row[self._previous_velocity], row[-1] = 1.0 / h, -1.0 / h, 1.0
            self._c.append(row)
        #: the process-noise directions: the force noise and the disturbance's increment
        self._force_path = [h * h / (2.0 * mass), h / mass] + [0.0] * (n - 2)
        if disturbance_order == 1:
            increment = [-(h**3) / (6.0 * mass), -h * h / (2.0 * mass), h]
        else:
            increment = [-(h**4) / (24.0 * mass), -(h**3) / (6.0 * mass), h * h / 2.0, h]
        self._increment_path = increment + [0.0] * (n - len(increment))
        if standstill_noise is not None and len(standstill_noise) != len(self._noise):
            raise ValueError(
                f'the standstill noise set has {len(standstill_noise)} values, the moving '
                f'one {len(self._noise)}'
            )
        #: (P, K by the counts, K by the accelerometer) of the moving noise set and, if
        #: given, of the family from it to the standstill set (blend_points of them,
        #: each noise value geometric)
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
        self._covariance, self._gain, self._acceleration_gain = self._sets[0]
        self._set_index = 0
        self._state = [0.0] * n  # x^(k|k-1)
        self._inputs = [0.0] * (whole + 2)  # u(k-received), u(k-received-1), ...
        #: m/s^2, the reading of this step (take_acceleration); None: none this step
        self._acceleration: float | None = 0.0
        #: x^(k|k) of the step estimate_values() corrected, and the counts it took
        self._corrected: list[float] | None = None
        self._corrected_for = math.nan
        #: the next reading sets the offset estimate (after a reset)
        self._offset_unknown = False

    def _transition(self, t: float) -> list[list[float]]:
        """Exact transition over t seconds of [x, v, d(, d')] with the input held at 0;
        with the accelerometer's states, over one period t = h."""
        m = self._mass
        if self._order == 1:
            a = [[1.0, t, -t * t / (2.0 * m)], [0.0, 1.0, -t / m], [0.0, 0.0, 1.0]]
        else:
            a = [
                [1.0, t, -t * t / (2.0 * m), -(t**3) / (6.0 * m)],
                [0.0, 1.0, -t / m, -t * t / (2.0 * m)],
                [0.0, 0.0, 1.0, t],
                [0.0, 0.0, 0.0, 1.0],
            ]
        if not self._fuses:
            return a
        n = len(a) + 2
        a = [row + [0.0, 0.0] for row in a]
        a.append([0.0, 1.0] + [0.0] * (n - 2))  # v(k-1) of the next step: v(k)
        a.append([0.0] * (n - 1) + [1.0])  # the offset: a random walk
        return a

    def _design(
        self,
        force_noise: float,
        disturbance_noise: float,
        measurement_noise: float,
        acceleration_noise: float | None = None,
    ) -> tuple[list[list[float]], list[float], list[float] | None]:
        """(P, K by the counts, K by the accelerometer or None) of one noise set: the
        a-priori covariance from the Riccati equation of the process noise per period
        (force_noise N RMS held over the period, the random walk's increment
        disturbance_noise per period, entering over it, and the offset's walk) and the
        measurement noise, and the filter gain.  Raises ValueError for an unstable
        filter."""
        noise: tuple[float, ...] = (force_noise, disturbance_noise, measurement_noise)
        if acceleration_noise is not None:
            noise += (acceleration_noise,)
        if min(noise) <= 0.0:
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
        r = [measurement_noise**2]
        if acceleration_noise is not None:
            q[-1][-1] += self._bias_noise**2
            r.append(acceleration_noise**2)
        c = self._c
        p = solve_dare_filter(self._a, c, q, r)
        # K = P C^T (C P C^T + R)^-1
        pct = small_matrix.matmul(p, small_matrix.transpose(c))
        innovation = small_matrix.matmul(c, pct)
        for i, variance in enumerate(r):
            innovation[i][i] += variance
        k = small_matrix.matmul(pct, small_matrix.inverse(innovation))
        gains = [[row[j] for row in k] for j in range(len(r))]
        radius = small_matrix.spectral_radius(_error_matrix(self._a, c, gains))
        if radius >= 1.0:
            raise ValueError(f'the Kalman filter is unstable (spectral radius {radius:.4f})')
        return p, gains[0], gains[1] if len(gains) > 1 else None

    # ------------------------------------------------------------------ design values
    @property
    def gain(self) -> tuple[float, ...]:
        """The filter gain by the counts, K_f (x: 1, v: 1/s, d: N/m, d': N/(m s), then
        v(k-1): 1/s and b: 1/s^2 with an accelerometer)."""
        return tuple(self._gain)

    @property
    def acceleration_gain(self) -> tuple[float, ...] | None:
        """The gain by the accelerometer (x: s^2, v: s, d: N s^2/m, ..) or None."""
        return None if self._acceleration_gain is None else tuple(self._acceleration_gain)

    @property
    def fuses_acceleration(self) -> bool:
        """The filter takes an accelerometer reading every step (take_acceleration)."""
        return self._fuses

    @property
    def transition(self) -> list[list[float]]:
        """A: the model's transition over one period (input apart)."""
        return [list(row) for row in self._a]

    @property
    def measurement(self) -> list[list[float]]:
        """C: the rows of the measurements (the counts, then the accelerometer)."""
        return [list(row) for row in self._c]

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
        gains = [self._gain]
        if self._acceleration_gain is not None:
            gains.append(self._acceleration_gain)
        return _error_matrix(self._a, self._c, gains)

    @property
    def standstill_gain(self) -> tuple[float, ...] | None:
        """The steady-state gain by the counts of the standstill noise set (None without
        one)."""
        return tuple(self._sets[-1][1]) if len(self._sets) > 1 else None

    def schedule(self, blend: float) -> None:
        """Use the gain of the family's point nearest blend (0: the moving noise set, 1:
        the standstill set); the state is kept.  Without a standstill set nothing
        changes."""
        index = round(blend * (len(self._sets) - 1))
        if index == self._set_index:
            return
        self._set_index = index
        self._covariance, self._gain, self._acceleration_gain = self._sets[index]
        self._corrected = None

    # ------------------------------------------------------------------ the protocol
    def reset(self, position: float, velocity: float = 0.0) -> None:
        """Start from a known state (m, m/s), no disturbance, no current sent; the
        accelerometer's offset is taken from its first reading (take_acceleration)."""
        self._state = [position, velocity] + [0.0] * (len(self._a) - 2)
        if self._fuses:
            self._state[self._previous_velocity] = velocity
            self._offset_unknown = True
        self._inputs = [0.0] * len(self._inputs)
        self._corrected = None

    def take_acceleration(self, reading: float | None) -> None:
        """The accelerometer's reading of this step (m/s^2), before estimate_values()
        and advance() of the step; None: no reading, the counts alone correct the step
        (a held old reading would wind the offset and the disturbance up).  The first
        reading after a reset sets the offset estimate: the wagon is not accelerating
        then (reset's state), so all of it is offset, and the filter starts without the
        transient of an offset it would otherwise learn from zero."""
        self._acceleration = reading
        self._corrected = None
        if self._offset_unknown and reading is not None:
            self._state[-1] = reading
            self._offset_unknown = False

    def _filtered(self, measured_position: float) -> list[float]:
        state = self._state
        innovation = measured_position - state[0]
        if self._acceleration_gain is None or self._acceleration is None:
            return [s + k * innovation for s, k in zip(state, self._gain)]
        predicted = (state[1] - state[self._previous_velocity]) / self._h + state[-1]
        surprise = self._acceleration - predicted
        return [
            s + k * innovation + k_a * surprise
            for s, k, k_a in zip(state, self._gain, self._acceleration_gain)
        ]

    def _carry(self, state: list[float], u_new: float, u_old: float) -> list[float]:
        """One period of the model from state with the two currents acting in it."""
        out = [sum([a_ij * state[j] for j, a_ij in row]) for row in self._a_nonzero]
        (p_new, v_new), (p_old, v_old) = self._gamma_new, self._gamma_old
        out[0] += p_new * u_new + p_old * u_old
        out[1] += v_new * u_new + v_old * u_old
        return out

    def estimate_values(self, measured_position: float) -> tuple[float, float, float]:
        """x^(k|k) and d^ (N)."""
        state = self._corrected = self._filtered(measured_position)
        self._corrected_for = measured_position
        return state[0], state[1], state[2]

    def advance(self, measured_position: float, model_current: float) -> None:
        """Correct with y(k) (the correction estimate_values() made of the same counts,
        if it did), then predict step k+1 with the currents that drive period k."""
        state = self._corrected
        if state is None or measured_position != self._corrected_for:
            state = self._filtered(measured_position)
        self._corrected = None
        self._state = self._carry(state, *self._take(model_current))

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
        force_noise, disturbance_noise, measurement_noise = self._noise[:3]
        described = {
            'kind': 'kalman',
            'kalman_input_delay': self._delay[0] * self._h + self._delay[1],
            'kalman_force_noise': force_noise,
            'kalman_disturbance_noise': disturbance_noise,
            'kalman_measurement_noise': measurement_noise,
            'kalman_disturbance_order': self._order,
            'kalman_gain': list(self._sets[0][1]),
        }
        if len(self._sets) > 1:
            described['kalman_standstill_gain'] = list(self._sets[-1][1])
        if self._fuses:
            described['kalman_acceleration_noise'] = self._noise[3]
            described['kalman_acceleration_bias_noise'] = self._bias_noise
            described['kalman_acceleration_gain'] = list(self._sets[0][2] or ())
            if len(self._sets) > 1:
                described['kalman_standstill_acceleration_gain'] = list(self._sets[-1][2] or ())
        return described
