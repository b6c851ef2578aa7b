"""Seeded measurement and drive noise of the rig (no rclpy).

Each noise is a stream of its own, seeded from the rig's noise_seed and its name, so a
run is reproducible and switching one noise on leaves the other's values unchanged.
Python's Mersenne Twister: the same values on every machine for a seed.
"""

from __future__ import annotations

import random


class GaussianNoise:
    """White Gaussian noise of a given RMS; false (and never drawn) when the RMS is 0."""

    def __init__(self, rms: float, seed: int, stream: str) -> None:
        self.rms = rms
        self._random = random.Random(f'{seed}/{stream}')

    def __bool__(self) -> bool:
        return self.rms > 0.0

    def sample(self) -> float:
        """The next value (the unit of the RMS)."""
        return self._random.gauss(0.0, self.rms)
