"""Linear sub-models advanced exactly over a fixed step (zero-order hold on the inputs).

The matrices are computed once, at construction, in plain Python floats
(ywagon_common.small_matrix: the same bits on every CPU, where scipy's expm would go
through a CPU-dependent BLAS kernel); the per-step update is plain float arithmetic, so
a mode costs a few multiplications per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ywagon_common.small_matrix import expm

Matrix = tuple[tuple[float, ...], ...]


def zero_order_hold(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[Matrix, Matrix]:
    """(Phi, Gamma) of x' = A x + B u over dt, u held: Phi = e^{A dt}, Gamma = int e^{As} ds B."""
    n, m = b.shape
    augmented = [
        [float(v) * dt for v in row_a] + [float(v) * dt for v in row_b]
        for row_a, row_b in zip(a.tolist(), b.tolist())
    ] + [[0.0] * (n + m)] * m
    exponential = expm(augmented)
    return (
        tuple(tuple(row[:n]) for row in exponential[:n]),
        tuple(tuple(row[n:]) for row in exponential[:n]),
    )


@dataclass(frozen=True)
class SecondOrderMode:
    """m q'' + d q' + k q = f: one mass (or inertia) on a spring and damper (SI units)."""

    mass: float
    damping: float
    stiffness: float

    @property
    def damping_ratio(self) -> float:
        """d / (2 sqrt(k m))."""
        return self.damping / (2.0 * math.sqrt(self.stiffness * self.mass))

    @property
    def static_compliance(self) -> float:
        """Static displacement per unit force, 1 / k."""
        return 1.0 / self.stiffness

    def discrete(self, dt: float) -> 'DiscreteMode':
        """The mode advanced exactly over dt with the force held."""
        a = np.array([[0.0, 1.0], [-self.stiffness / self.mass, -self.damping / self.mass]])
        b = np.array([[0.0], [1.0 / self.mass]])
        return DiscreteMode(*zero_order_hold(a, b, dt))


class DiscreteMode:
    """The step map of a SecondOrderMode: (displacement, rate) -> the same one step later."""

    def __init__(self, phi: Matrix, gamma: Matrix) -> None:
        (self._a11, self._a12), (self._a21, self._a22) = phi
        (self._b1,), (self._b2,) = gamma

    def advance(self, displacement: float, rate: float, force: float) -> tuple[float, float]:
        """The state one step later under a constant force."""
        return (
            self._a11 * displacement + self._a12 * rate + self._b1 * force,
            self._a21 * displacement + self._a22 * rate + self._b2 * force,
        )

    def step_response(self, force: float, steps: int) -> list[float]:
        """Displacement after each of steps steps of a constant force, from rest."""
        displacement, rate, out = 0.0, 0.0, []
        for _ in range(steps):
            displacement, rate = self.advance(displacement, rate, force)
            out.append(displacement)
        return out
