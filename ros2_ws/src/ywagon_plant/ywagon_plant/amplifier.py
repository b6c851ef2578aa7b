"""The servo amplifier: the +-10 V reference line, the current limit, the current loop.

The CMOT sends the current it wants as a +-10 V analog reference (Sec. 2.1); +-10 V
is +-peak_current, so the amplifier's current limit is the end of the line's range.
With dac_bits > 0 the reference is quantised like a two's-complement DAC of that many
bits over +-10 V.

Current-loop models (``current_loop``):

* ``ideal``: the current equals the reference at once (Sec. 4.3, the default).
* ``first_order``: i' = w_c (i_ref - i), the closed current loop as one pole at the
  bandwidth w_c; advanced exactly.
* ``rl_pi``: one phase of the Y-wound motor in rotor coordinates,
  L di/dt = u - R i - Ke v with R, L half the phase-to-phase values and Ke the
  line-to-line constant over sqrt 3 (then Kf = 1.5 Ke_phase = 39 N/A, close to the
  data sheet's 38.3), fed by a PI controller u = K_p e + K_i int e with
  K_p = L w_c, K_i = R w_c (its zero cancels the winding pole: the closed loop is
  w_c / (s + w_c); the integrator rejects the back-EMF, with the winding's time
  constant L / R = 7.7 ms, and leaves Ke a / (R w_c), 0.016 A at 10 m/s^2, while
  accelerating), and |u| limited to bus / sqrt 3, the
  largest phase amplitude of a space-vector modulated bridge.  While the voltage is
  limited the integrator holds (anti-windup).  The loop is advanced exactly over each
  sub-step; the back-EMF uses the velocity at the start of the period (over one period
  it changes by less than 0.01 of its value at the rig's accelerations).

A disabled output stage drives no current: the current and the PI state drop to zero.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ywagon_plant.config import PlantConfig
from ywagon_plant.kernels import entry_point
from ywagon_plant.linear_modes import zero_order_hold


class Amplifier:
    """Reference conditioning and current dynamics; ``current`` is the actual current (A)."""

    def __init__(self, config: PlantConfig, step_durations: tuple[float, ...]) -> None:
        self.peak_current = config.peak_current
        self.ideal = config.current_loop == 'ideal'
        self._model = config.current_loop
        self._lsb = 2.0 * config.peak_current / 2**config.dac_bits if config.dac_bits else 0.0
        self._lowest_code = -(2 ** (config.dac_bits - 1)) if config.dac_bits else 0
        self._highest_code = 2 ** (config.dac_bits - 1) - 1 if config.dac_bits else 0
        self.current = 0.0
        self._integral = 0.0  # PI state: integrated current error, A s
        bandwidth = 2.0 * math.pi * config.current_loop_bandwidth
        durations = set(step_durations)
        self._first_order_decay = {dt: math.exp(-bandwidth * dt) for dt in durations}
        # compiled now, not in the first period (a wall-clock run would start late)
        self._first_order_response = entry_point(first_order_response, 0.0, 0.0, 0.0, 0)
        resistance = 0.5 * config.winding_resistance
        inductance = 0.5 * config.winding_inductance
        self._resistance = resistance
        self._back_emf = config.back_emf_constant / math.sqrt(3.0)
        self._voltage_limit = config.bus_voltage / math.sqrt(3.0)
        self._gain_p, self._gain_i = inductance * bandwidth, resistance * bandwidth
        self._winding_decay = {dt: math.exp(-resistance / inductance * dt) for dt in durations}
        a = np.array(
            [[-(self._gain_p + resistance) / inductance, self._gain_i / inductance], [-1.0, 0.0]]
        )
        b = np.array([[self._gain_p / inductance, -self._back_emf / inductance], [1.0, 0.0]])
        self._pi_maps = {dt: zero_order_hold(a, b, dt) for dt in durations}

    def reference(self, command: float) -> float:
        """The current the amplifier regulates to for a commanded current (A)."""
        peak = self.peak_current
        # max(-peak, min(peak, command)) without the builtins' call cost (NaN: +peak)
        clipped = command if command < peak else peak
        if not clipped > -peak:
            clipped = -peak
        if not self._lsb:
            return clipped
        code = max(self._lowest_code, min(self._highest_code, round(clipped / self._lsb)))
        return code * self._lsb

    def currents(
        self, reference: float, substeps: int, dt: float, velocity: float, enabled: bool
    ) -> np.ndarray:
        """Actual current at the start and after each of substeps sub-steps of dt (A)."""
        if not enabled:
            self.current = self._integral = 0.0
            return np.zeros(substeps + 1)
        if self.ideal:
            self.current = reference
            return np.full(substeps + 1, reference)
        if self._model == 'first_order':
            out = self._first_order_response(
                self.current, reference, self._first_order_decay[dt], substeps
            )
            self.current = float(out[-1])
            return out
        listed = [self.current]
        self.current = self._rl_pi(reference, substeps, dt, velocity, listed)
        return np.array(listed)

    def _rl_pi(
        self, reference: float, substeps: int, dt: float, velocity: float, out: list[float]
    ) -> float:
        (p11, p12), (p21, p22) = self._pi_maps[dt][0]
        (g11, g12), (g21, g22) = self._pi_maps[dt][1]
        decay, limit = self._winding_decay[dt], self._voltage_limit
        current, integral = self.current, self._integral
        for _ in range(substeps):
            voltage = self._gain_p * (reference - current) + self._gain_i * integral
            if -limit <= voltage <= limit:
                current, integral = (
                    p11 * current + p12 * integral + g11 * reference + g12 * velocity,
                    p21 * current + p22 * integral + g21 * reference + g22 * velocity,
                )
            else:
                held = limit if voltage > 0.0 else -limit
                settled = (held - self._back_emf * velocity) / self._resistance
                current = settled + (current - settled) * decay
            out.append(current)
        self._integral = integral
        return current


@njit(cache=True)
def first_order_response(current: float, reference: float, decay: float, substeps: int):
    """The first-order loop's current (A) from `current` on, then after each of substeps
    sub-steps of the given decay factor toward the reference."""
    out = np.empty(substeps + 1)
    out[0] = current
    for index in range(1, substeps + 1):
        current = reference + (current - reference) * decay
        out[index] = current
    return out
