"""A slow sensor read by the control step: the reading in force at each sample instant.

The air-supply pressure arrives as its own message, a few times a second of ROS time,
not with the encoder sample.  Which reading a control step uses must not depend on when
the message happened to arrive, or sim runs would not be reproducible: a reading
stamped at instant s is used by the steps whose sample instants come after s, never by
the step at s itself (its message leaves the plant after that step's encoder sample, so
in the lockstep it has always arrived before the next one).  Instants are ns on one
clock, whichever the caller keeps (the servo node: sample stamps in sim mode, its count
of control steps in wall mode).
"""

from __future__ import annotations

import math
from operator import itemgetter

_instant = itemgetter(0)


class SampledInput:
    """The newest reading stamped before an instant; NaN once readings stop coming.

    timeout_ns: a reading older than this at a sample instant is stale (the sensor or
    its publisher is lost): value_at() then returns NaN, which the servo treats as a
    reading below any limit.  Before the first reading value_at() returns None: no such
    sensor (a rig without air bearings publishes none).
    """

    def __init__(self, timeout_ns: int) -> None:
        self._timeout_ns = timeout_ns
        self._readings: list[tuple[int, float]] = []  # (stamp ns, value), oldest first

    @property
    def newest(self) -> float | None:
        """The newest reading's value (None before the first)."""
        return self._readings[-1][1] if self._readings else None

    def add(self, stamp_ns: int, value: float) -> None:
        """Take a reading (they may come out of order); the three newest are kept.  Of
        readings at the same instant the one taken last counts."""
        self._readings.append((stamp_ns, value))
        self._readings.sort(key=_instant)  # stable: equal instants stay in arrival order
        del self._readings[:-3]

    def value_at(self, instant_ns: int) -> float | None:
        """The reading in force at a sample instant (ns): the newest stamped before it,
        NaN when that one is older than the timeout, None when there is none."""
        readings = self._readings
        index = len(readings) - 1
        while index >= 0:  # almost always the newest, at once: this runs every period
            stamp_ns, value = readings[index]
            if stamp_ns < instant_ns:
                return value if instant_ns - stamp_ns <= self._timeout_ns else math.nan
            index -= 1
        return None
