"""External disturbances known as functions of time (thesis Sec. 2.5.1 req. 4, 6.3, 8.1).

* F_dis on the wagon (Eq. 4.9 sign: a positive force pushes toward negative positions):
  sinusoids, e.g. vibration transmitted from the other axes, and half-sine force pulses
  (knocks) of a common duration.
* A prescribed displacement of the frame with the scale and the magnets, e.g. the rig
  shaken by hand by about 100 um (Table 6.2): the encoder measures the wagon against
  the moving scale, so the wagon feels the frame's acceleration as an inertial force.

Time t is in s after step 0 (sim time), so a run is reproducible.
"""

from __future__ import annotations

import bisect
import math

from ywagon_plant.config import PlantConfig


class Disturbances:
    """F_dis(t) and the prescribed frame motion s(t), s''(t)."""

    def __init__(self, config: PlantConfig) -> None:
        self._forces = tuple(
            (amplitude, 2.0 * math.pi * frequency, phase)
            for amplitude, frequency, phase in zip(
                config.disturbance_force_amplitudes,
                config.disturbance_force_frequencies,
                config.disturbance_force_phases,
            )
            if amplitude != 0.0
        )
        pulses = sorted(zip(config.disturbance_impulse_times, config.disturbance_impulse_forces))
        self._pulse_starts = [start for start, _ in pulses]
        self._pulse_forces = [force for _, force in pulses]
        self._pulse_duration = config.disturbance_impulse_duration
        self._frame = tuple(
            (amplitude, 2.0 * math.pi * frequency, phase)
            for amplitude, frequency, phase in zip(
                config.frame_motion_amplitudes,
                config.frame_motion_frequencies,
                config.frame_motion_phases,
            )
            if amplitude != 0.0
        )
        self.has_force = bool(self._forces or pulses)
        self.has_frame_motion = bool(self._frame)

    def force(self, time: float) -> float:
        """F_dis at time t (N)."""
        total = 0.0
        for amplitude, angular_frequency, phase in self._forces:
            total += amplitude * math.sin(angular_frequency * time + phase)
        duration = self._pulse_duration
        first = bisect.bisect_left(self._pulse_starts, time - duration)
        last = bisect.bisect_right(self._pulse_starts, time)
        for index in range(first, last):
            elapsed = time - self._pulse_starts[index]
            total += self._pulse_forces[index] * math.sin(math.pi * elapsed / duration)
        return total

    def frame_displacement(self, time: float) -> float:
        """Prescribed frame displacement s(t) (m)."""
        total = 0.0
        for amplitude, omega, phase in self._frame:
            total += amplitude * math.sin(omega * time + phase)
        return total

    def frame_velocity(self, time: float) -> float:
        """Prescribed frame velocity s'(t) (m/s)."""
        total = 0.0
        for amplitude, omega, phase in self._frame:
            total += amplitude * omega * math.cos(omega * time + phase)
        return total

    def frame_acceleration(self, time: float) -> float:
        """Prescribed frame acceleration s''(t) (m/s^2)."""
        total = 0.0
        for amplitude, omega, phase in self._frame:
            total -= amplitude * omega * omega * math.sin(omega * time + phase)
        return total
