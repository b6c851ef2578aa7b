"""Cogging feedforward from a lookup table (thesis Sec. 5.3).

The CMOT computed the cogging force from a table rather than with sines, to keep the
control step short; the emulator does the same.  The table holds the force the servo
believes in (Eq. 5.5 on the air rig), which is not the plant's truth (Eq. 4.14).
"""

from __future__ import annotations

import math
from collections.abc import Sequence


class CoggingTable:
    """F(x) = sum_i A_i sin(2 pi n_i x / Ec + phi_i), tabulated over one electrical cycle.

    Parameters
    ----------
    amplitudes, harmonics, phases
        A_i (N), n_i and phi_i (rad) of each term, equal lengths.
    electrical_cycle
        Ec (m), the period of the table.
    size
        Number of entries over one cycle; between entries the force is interpolated
        linearly (the error is at most A (pi n / size)^2 / 2, e.g. 7.5e-5 N for 4 N of
        second harmonic and 1024 entries).

    Notes
    -----
    F has the sign of the plant's cogging force in Eq. 4.9 (m x'' = Kf i - F_cog), so the
    feedforward current that cancels it is +F / Kf.
    """

    def __init__(
        self,
        amplitudes: Sequence[float],
        harmonics: Sequence[float],
        phases: Sequence[float],
        electrical_cycle: float,
        size: int,
    ) -> None:
        if not len(amplitudes) == len(harmonics) == len(phases):
            raise ValueError('amplitudes, harmonics and phases must have the same length')
        if size < 1 or electrical_cycle <= 0.0:
            raise ValueError('the table needs a positive size and electrical cycle')
        terms = list(zip(amplitudes, harmonics, phases))
        self._size = size
        self._entries_per_metre = size / electrical_cycle
        table = [
            sum(a * math.sin(2.0 * math.pi * n * k / size + phi) for a, n, phi in terms)
            for k in range(size)
        ]
        #: (force, rise to the next entry) per entry, in N; the last rises to the first.
        self._entries = [(low, high - low) for low, high in zip(table, table[1:] + table[:1])]

    def force(self, position: float) -> float:
        """Tabulated cogging force at position (m), in N."""
        where = position * self._entries_per_metre
        index = math.floor(where)
        low, rise = self._entries[index % self._size]
        return low + (where - index) * rise
