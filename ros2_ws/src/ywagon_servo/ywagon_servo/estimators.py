"""Position, velocity and disturbance estimators of the servo (thesis Sec. 3.4.4, 5.4-5.6).

Every estimator works in two calls per sample period k:

* ``estimate(y)`` returns the position, velocity and disturbance force the control law
  uses at step k, given the encoder position y(k) in m; it changes nothing
  (``estimate_values(y)`` is the same as a plain tuple, which the control step uses: a
  named tuple costs some 0.4 us to build);
* ``advance(y, current)`` takes the measurement and the model current actually applied
  during the period (A: the total minus the feedforward parts the model does not contain)
  and prepares step k+1;
* ``coast(current, periods)`` carries the estimate over sample periods whose samples
  never came (wall clock), the model current held: it predicts without a measurement.

``describe()`` returns the estimator's kind and design values for diagnostics.  The
model-based estimators work on the thesis's design model, the double integrator
x'' = (Kf/m) i sampled with zero-order hold (Eq. 5.2); the disturbance force d enters it
as the plant's forces do (Eq. 4.9): m x'' = Kf i - d, so d > 0 resists positive motion.
Their constructors check that the estimation error decays and raise ValueError if not.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Protocol

import numpy as np

from ywagon_common import small_matrix
from ywagon_servo.config import BLEND_POINTS, ServoConfig, default_integral_gains, naming_parameter
from ywagon_servo.control_design import discrete_double_integrator, observer_gains


class Estimate(NamedTuple):
    """Estimated position (m), velocity (m/s) and disturbance force (N, 0 if not estimated)."""

    position: float
    velocity: float
    disturbance: float = 0.0


class Estimator(Protocol):
    """What the control step needs of an estimator; the estimators derive from it."""

    def reset(self, position: float, velocity: float = 0.0) -> None:
        """Start from a known state (m, m/s)."""

    def estimate(self, measured_position: float) -> Estimate:
        """The estimate the control law uses at this step."""
        return Estimate._make(self.estimate_values(measured_position))

    def estimate_values(self, measured_position: float) -> tuple[float, float, float]:
        """estimate() as a plain (position, velocity, disturbance) tuple."""

    def advance(self, measured_position: float, model_current: float) -> None:
        """Take this step's measurement and applied model current (A)."""

    def coast(self, model_current: float, periods: int) -> None:
        """Carry the estimate over periods without a sample, the model current (A) held."""

    def describe(self) -> dict:
        """Kind and design values, for diagnostics."""

    def schedule(self, blend: float) -> None:
        """Where the servo is between its moving (0) and standstill (1) settings: an
        estimator with a standstill gain takes that point of its family; the others
        ignore it."""
        return None

    @property
    def estimates_disturbance(self) -> bool:
        """True when estimate() returns a disturbance force the servo may compensate."""
        return False

    @property
    def fuses_acceleration(self) -> bool:
        """True when the estimator takes the wagon's accelerometer (take_acceleration)."""
        return False

    def take_acceleration(self, reading: float | None) -> None:
        """This step's accelerometer reading (m/s^2; None: none); the estimators that do
        not fuse it ignore it."""
        return None


def _spectral_radius(matrix: np.ndarray) -> float:
    """Largest eigenvalue magnitude, in plain Python (the same on every CPU, no LAPACK)."""
    return small_matrix.spectral_radius(matrix.tolist())


class _Predictor(NamedTuple):
    """The sampled design model and a state-observer gain: h, Gamma, K."""

    h: float  # s
    g1: float  # m/A, position gained in one period per ampere
    g2: float  # m/(s A)
    k1: float  # 1
    k2: float  # 1/s

    @classmethod
    def design(
        cls, period: float, force_constant: float, mass: float, poles_hz: tuple[float, ...]
    ) -> '_Predictor':
        phi, gamma = discrete_double_integrator(period, force_constant / mass)
        gain = observer_gains(poles_hz, period, force_constant, mass)
        return cls(
            float(phi[0, 1]), float(gamma[0]), float(gamma[1]), float(gain[0]), float(gain[1])
        )

    def error_matrix(self) -> np.ndarray:
        """Phi - K C with C = [1, 0]."""
        return np.array([[1.0 - self.k1, self.h], [-self.k2, 1.0]])


class LuenbergerObserver(Estimator):
    """Predictive observer x^(k+1|k) = Phi x^(k|k-1) + Gamma u(k) + K (y(k) - x^1(k|k-1)).

    Eq. 3.15 of the thesis, on the double-integrator model with gain Kf/m.  The estimate
    used at step k is the prediction x^(k|k-1), made before y(k) was known.
    """

    def __init__(
        self, period: float, force_constant: float, mass: float, poles_hz: tuple[float, ...]
    ) -> None:
        self._design = _Predictor.design(period, force_constant, mass, poles_hz)
        self._k1, self._k2 = self._design.k1, self._design.k2
        self._poles_hz = tuple(poles_hz)
        self._position = 0.0
        self._velocity = 0.0

    @property
    def gains(self) -> tuple[float, float]:
        """Observer gains K1 (1) and K2 (1/s)."""
        return self._k1, self._k2

    def error_matrix(self) -> np.ndarray:
        """Phi - K C: the estimation error e(k+1) = (Phi - K C) e(k) of a perfect model."""
        return self._design.error_matrix()

    def reset(self, position: float, velocity: float = 0.0) -> None:
        """Start from a known state (m, m/s)."""
        self._position, self._velocity = position, velocity

    def estimate_values(self, measured_position: float) -> tuple[float, float, float]:
        """The prediction x^(k|k-1); the measurement enters only through advance()."""
        return self._position, self._velocity, 0.0

    def advance(self, measured_position: float, model_current: float) -> None:
        """Correct with y(k) and predict step k+1 with the applied model current (A)."""
        h, g1, g2, k1, k2 = self._design
        position, velocity = self._position, self._velocity
        innovation = measured_position - position
        self._position = position + h * velocity + g1 * model_current + k1 * innovation
        self._velocity = velocity + g2 * model_current + k2 * innovation

    def coast(self, model_current: float, periods: int) -> None:
        """Predict through the model alone: x^ = Phi x^ + Gamma u, periods times."""
        h, g1, g2, _, _ = self._design
        for _ in range(periods):
            self._position += h * self._velocity + g1 * model_current
            self._velocity += g2 * model_current

    def describe(self) -> dict:
        """Kind, poles (Hz) and gains."""
        return {
            'kind': 'luenberger',
            'observer_poles_hz': list(self._poles_hz),
            'observer_gains': [self._k1, self._k2],
        }


class DualObserver(LuenbergerObserver):
    """State observer plus perturbation observer (thesis Eqs. 3.18-3.21, Fig. 5.5).

    x^(k+1) = Phi x^(k) + Gamma u(k) + K (y(k) - x^1(k)) - Gamma_D d^(k), with
    Gamma_D = [h^2/2, h] / m the path of a force into the sampled model, and
    d^ = Q d_eq: the equivalent disturbance d_eq(k) = -Gamma_D^+ (x^(k+1) - Phi x^(k)
    - Gamma u(k)) low-pass filtered by Q = w_c / (s + w_c), discretised with Tustin's
    rule.  Since x^(k+1) contains -Gamma_D d^(k), d_eq(k) = d^(k) - Gamma_D^+ K
    innovation(k): Q's unit DC gain makes d^ an integral of the innovation, which is
    what removes the velocity bias of a model error (Fig. 5.6).  d^(k+1) uses d_eq up
    to step k, so the estimate is causal.

    Parameters
    ----------
    period, force_constant, mass
        Sample period h (s), Kf (N/A) and m (kg) of the design model.
    poles_hz
        Continuous poles of the state observer's gain K, in Hz.
    cutoff_hz
        Corner frequency of Q, w_c = 2 pi cutoff_hz (rad/s).
    """

    def __init__(
        self,
        period: float,
        force_constant: float,
        mass: float,
        poles_hz: tuple[float, ...],
        cutoff_hz: float,
    ) -> None:
        super().__init__(period, force_constant, mass, poles_hz)
        h = period
        self._d1, self._d2 = h * h / (2.0 * mass), h / mass  # Gamma_D, m/N and m/(s N)
        # Gamma_D^+ K: the Moore-Penrose inverse of Gamma_D is m [h/2, 1] / (h (1 + h^2/4)).
        self._innovation_to_force = (
            mass * (h * self._k1 / 2.0 + self._k2) / (h * (1.0 + h * h / 4.0))
        )
        w = 2.0 * math.pi * cutoff_hz
        self._q_pole = (2.0 - w * h) / (2.0 + w * h)
        self._q_gain = w * h / (2.0 + w * h)
        self._cutoff_hz = cutoff_hz
        radius = _spectral_radius(self.error_matrix())
        if radius >= 1.0:
            raise ValueError(
                f'the dual observer is unstable with a {cutoff_hz:g} Hz '
                f'perturbation filter at h = {h * 1e6:g} us (spectral radius '
                f'{radius:.4f}); lower the cutoff'
            )
        self._disturbance = self._previous_equivalent = 0.0

    def error_matrix(self) -> np.ndarray:
        """Error dynamics of [e_x, e_v, d - d^, d - d_eq(k-1)] for a constant force d."""
        a, b, g = self._q_pole, self._q_gain, self._innovation_to_force
        phi_kc = super().error_matrix()
        return np.array(
            [
                [phi_kc[0, 0], phi_kc[0, 1], -self._d1, 0.0],
                [phi_kc[1, 0], phi_kc[1, 1], -self._d2, 0.0],
                [b * g, 0.0, a + b, b],
                [g, 0.0, 1.0, 0.0],
            ]
        )

    def reset(self, position: float, velocity: float = 0.0) -> None:
        """Start from a known state (m, m/s) with no disturbance."""
        self._position, self._velocity = position, velocity
        self._disturbance = self._previous_equivalent = 0.0

    def estimate_values(self, measured_position: float) -> tuple[float, float, float]:
        """The prediction x^(k|k-1) and the disturbance estimate d^(k) (N)."""
        return self._position, self._velocity, self._disturbance

    def advance(self, measured_position: float, model_current: float) -> None:
        """Correct with y(k), predict step k+1, update the disturbance estimate."""
        h, g1, g2, k1, k2 = self._design
        position, velocity, disturbance = self._position, self._velocity, self._disturbance
        innovation = measured_position - position
        self._position = (
            position + h * velocity + g1 * model_current + k1 * innovation - self._d1 * disturbance
        )
        self._velocity = velocity + g2 * model_current + k2 * innovation - self._d2 * disturbance
        equivalent = disturbance - self._innovation_to_force * innovation
        self._disturbance = self._q_pole * disturbance + self._q_gain * (
            equivalent + self._previous_equivalent
        )
        self._previous_equivalent = equivalent

    def coast(self, model_current: float, periods: int) -> None:
        """Predict through the model with the disturbance estimate held."""
        h, g1, g2, _, _ = self._design
        for _ in range(periods):
            self._position += (
                h * self._velocity + g1 * model_current - self._d1 * self._disturbance
            )
            self._velocity += g2 * model_current - self._d2 * self._disturbance

    @property
    def estimates_disturbance(self) -> bool:
        """The perturbation observer's d^ (Fig. 5.5: compensated by the servo)."""
        return True

    def describe(self) -> dict:
        """Kind, state-observer design and the perturbation filter's cutoff (Hz)."""
        return {
            **super().describe(),
            'kind': 'dual_observer',
            'disturbance_observer_cutoff_hz': self._cutoff_hz,
        }


class IntegralObserver(LuenbergerObserver):
    """Observer with an integral of the innovation (thesis Eq. 5.8, after Bodizs et al.).

    x^(k+1) = Phi x^(k) + Gamma u(k) + K (y(k) - x^1(k)) + K_i alpha(k),
    alpha(k+1) = alpha(k) + y(k) - x^1(k).

    alpha (m) removes static errors of the estimate caused by model errors.  K_i =
    [K_i1 (1), K_i2 (1/s)] are gains per sample period.  The correction K_i alpha is
    reported as the force that would cause it, d^ = -Gamma_D^+ K_i alpha (N).
    """

    def __init__(
        self,
        period: float,
        force_constant: float,
        mass: float,
        poles_hz: tuple[float, ...],
        integral_gains: tuple[float, float],
    ) -> None:
        super().__init__(period, force_constant, mass, poles_hz)
        h = period
        self._ki1, self._ki2 = (float(g) for g in integral_gains)
        self._integral_to_force = (
            -mass * (h / 2.0 * self._ki1 + self._ki2) / (h * (1.0 + h * h / 4.0))
        )
        radius = _spectral_radius(self.error_matrix())
        if radius >= 1.0:
            raise ValueError(
                f'the integral observer is unstable with K_i = '
                f'{list(integral_gains)} at h = {h * 1e6:g} us (spectral radius '
                f'{radius:.4f})'
            )
        self._integral = 0.0

    def error_matrix(self) -> np.ndarray:
        """Error dynamics of [e_x, e_v, alpha] (e = x - x^)."""
        phi_kc = super().error_matrix()
        return np.array(
            [
                [phi_kc[0, 0], phi_kc[0, 1], -self._ki1],
                [phi_kc[1, 0], phi_kc[1, 1], -self._ki2],
                [1.0, 0.0, 1.0],
            ]
        )

    def reset(self, position: float, velocity: float = 0.0) -> None:
        """Start from a known state (m, m/s) with an empty integral."""
        self._position, self._velocity, self._integral = position, velocity, 0.0

    def estimate_values(self, measured_position: float) -> tuple[float, float, float]:
        """The prediction x^(k|k-1) and the force equivalent of K_i alpha (N)."""
        return self._position, self._velocity, self._integral_to_force * self._integral

    def advance(self, measured_position: float, model_current: float) -> None:
        """Correct with y(k), predict step k+1, integrate the innovation."""
        h, g1, g2, k1, k2 = self._design
        position, velocity, integral = self._position, self._velocity, self._integral
        innovation = measured_position - position
        self._position = (
            position + h * velocity + g1 * model_current + k1 * innovation + self._ki1 * integral
        )
        self._velocity = velocity + g2 * model_current + k2 * innovation + self._ki2 * integral
        self._integral = integral + innovation

    def coast(self, model_current: float, periods: int) -> None:
        """Predict through the model with the innovation integral's correction held."""
        h, g1, g2, _, _ = self._design
        for _ in range(periods):
            self._position += h * self._velocity + g1 * model_current + self._ki1 * self._integral
            self._velocity += g2 * model_current + self._ki2 * self._integral

    def describe(self) -> dict:
        """Kind, state-observer design and K_i."""
        return {
            **super().describe(),
            'kind': 'integral_observer',
            'integral_observer_gains': [self._ki1, self._ki2],
        }


class DifferencedVelocity(Estimator):
    """Raw velocity v(k) = (y(k) - y(k-1)) / h; the position is the measurement itself.

    Model-free, so unaffected by model errors, but one encoder count per period is
    0.5e-6 / 420e-6 = 1.2 mm/s of velocity noise (thesis Sec. 5.5, Fig. 5.3).
    """

    def __init__(self, period: float) -> None:
        self._h = period
        self._previous = 0.0
        self._span = period  # s from the previous sample to this one

    def reset(self, position: float, velocity: float = 0.0) -> None:
        """Start from a known state (m, m/s)."""
        self._previous = position - velocity * self._h
        self._span = self._h

    def estimate_values(self, measured_position: float) -> tuple[float, float, float]:
        """The measured position and its backward difference."""
        return measured_position, (measured_position - self._previous) / self._span, 0.0

    def advance(self, measured_position: float, model_current: float) -> None:
        """Remember y(k); the current is not used."""
        self._previous = measured_position
        self._span = self._h

    def coast(self, model_current: float, periods: int) -> None:
        """The next difference spans the missed periods too."""
        self._span += periods * self._h

    def describe(self) -> dict:
        """Kind only: there is nothing to tune."""
        return {'kind': 'raw_difference'}


class WindowedVelocity(Estimator):
    """Backward difference over a speed-dependent window (after Liu 2002, thesis [19]).

    v(k) = (y(k) - y(k-n)) / (n h) with the smallest n in [min_samples, max_samples] over
    which the wagon moves at least ``window_counts`` encoder counts, so the count
    quantisation is at most 1 / window_counts of the velocity: n = 1 (the raw velocity)
    at speed, up to max_samples (less noise, more delay) near standstill.  The speed that
    sizes the window is the displacement over the longest window; sizing it from the
    previous estimate instead correlates n with the count phase and biases the estimate
    by several per cent at one or two counts per period.

    Parameters
    ----------
    period
        Sample period h (s).
    resolution
        Encoder distance per count (m).
    min_samples, max_samples
        Window limits, in sample periods.
    window_counts
        Encoder counts the window should span.
    """

    def __init__(
        self,
        period: float,
        resolution: float,
        min_samples: int,
        max_samples: int,
        window_counts: float,
    ) -> None:
        if not 1 <= min_samples <= max_samples:
            raise ValueError(
                f'need 1 <= min_samples <= max_samples, got {min_samples}, {max_samples}'
            )
        self._h = period
        self._min, self._max = min_samples, max_samples
        self._window_counts = window_counts
        self._span = window_counts * resolution  # distance the window should span, m
        self._history = [0.0] * max_samples  # y(k-1) ... y(k-max), a ring
        self._newest = 0
        self._missed = 0  # periods since y(k-1) without a sample

    def reset(self, position: float, velocity: float = 0.0) -> None:
        """Start from a known state (m, m/s): the history is filled as if it had moved so."""
        self._history = [position - velocity * self._h * (self._max - i) for i in range(self._max)]
        self._newest = self._max - 1

    def estimate_values(self, measured_position: float) -> tuple[float, float, float]:
        """The measured position and the windowed difference."""
        if self._missed:
            self._fill_missed(measured_position)
        history, newest, longest = self._history, self._newest, self._max
        moved = abs(measured_position - history[(newest + 1) % longest])  # over max periods
        if moved * self._min >= self._span * longest:
            n = self._min
        elif moved <= self._span:
            n = longest
        else:
            n = math.ceil(self._span * longest / moved)
        oldest = history[(newest - n + 1) % longest]
        return measured_position, (measured_position - oldest) / (n * self._h), 0.0

    def advance(self, measured_position: float, model_current: float) -> None:
        """Remember y(k); the current is not used."""
        self._newest = (self._newest + 1) % self._max
        self._history[self._newest] = measured_position

    def coast(self, model_current: float, periods: int) -> None:
        """Missed periods: their positions are interpolated when the next sample comes."""
        self._missed += periods

    def _fill_missed(self, measured_position: float) -> None:
        """Enter the missed periods' positions, on the line from y(k-n-1) to y(k)."""
        last, missed = self._history[self._newest], self._missed
        for index in range(1, missed + 1):
            self.advance(last + (measured_position - last) * index / (missed + 1), 0.0)
        self._missed = 0

    def describe(self) -> dict:
        """Kind and window settings."""
        return {
            'kind': 'filtered_difference',
            'velocity_window_min': self._min,
            'velocity_window_max': self._max,
            'velocity_window_counts': self._window_counts,
        }


def make_estimator(config: ServoConfig) -> Estimator:
    """Build the estimator named by config.velocity_estimator.

    Raises ParameterError naming the parameter whose value makes the design fail (for
    example an unstable integral-observer gain).
    """
    kind = config.velocity_estimator
    design = (config.sample_period, config.force_constant, config.mass)
    with naming_parameter('observer_poles_hz', list(config.observer_poles_hz)):
        if kind == 'luenberger':
            return LuenbergerObserver(*design, config.observer_poles_hz)
    if kind == 'dual_observer':
        with naming_parameter('disturbance_observer_cutoff', config.disturbance_observer_cutoff):
            return DualObserver(
                *design, config.observer_poles_hz, config.disturbance_observer_cutoff
            )
    if kind == 'integral_observer':
        gains = config.integral_observer_gains or default_integral_gains(config.sample_period)
        with naming_parameter('integral_observer_gains', list(gains)):
            return IntegralObserver(*design, config.observer_poles_hz, gains)
    if kind == 'kalman':
        from ywagon_servo.kalman import KalmanObserver

        delay = config.kalman_input_delay or config.output_delay_periods * config.sample_period
        fused = config.kalman_acceleration_noise > 0.0
        moving: tuple[float, ...] = (
            config.kalman_force_noise,
            config.kalman_disturbance_noise,
            config.kalman_measurement_noise,
        ) + ((config.kalman_acceleration_noise,) if fused else ())
        standstill = None
        still = (
            config.standstill_kalman_force_noise,
            config.standstill_kalman_disturbance_noise,
            config.standstill_kalman_measurement_noise,
            config.standstill_kalman_acceleration_noise,
        )[: len(moving)]
        if config.standstill_poles_hz and any(still):  # (else the poles walk alone)
            standstill = tuple(v or m for v, m in zip(still, moving))
        # (the delay is checked at declaration; what fails here is the noise design)
        noise = {'moving': list(moving), 'standstill': list(standstill or ())}
        with naming_parameter('kalman_*_noise', noise):
            return KalmanObserver(
                *design,
                delay,
                config.output_delay_periods,
                config.kalman_force_noise,
                config.kalman_disturbance_noise,
                config.kalman_measurement_noise,
                config.kalman_disturbance_order,
                standstill,
                BLEND_POINTS,
                config.kalman_acceleration_noise,
                config.kalman_acceleration_bias_noise,
            )
    if kind == 'raw_difference':
        return DifferencedVelocity(config.sample_period)
    if kind == 'filtered_difference':
        return WindowedVelocity(
            config.sample_period,
            config.encoder_resolution,
            config.velocity_window_min,
            config.velocity_window_max,
            config.velocity_window_counts,
        )
    raise ValueError(f'unknown velocity estimator {kind!r}')
