"""The sample-period time base: step index <-> time in integer nanoseconds (no rclpy)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

NANOSECONDS_PER_SECOND = 1_000_000_000


def seconds_to_ns(seconds: float) -> int:
    """Round a duration in seconds to whole nanoseconds."""
    return round(seconds * NANOSECONDS_PER_SECOND)


def time_to_ns(stamp: Any) -> int:
    """Integer nanoseconds from a builtin_interfaces/Time (rclpy's, or a bag reader's:
    anything with sec and nanosec)."""
    return stamp.sec * NANOSECONDS_PER_SECOND + stamp.nanosec


@dataclass(frozen=True)
class TimeBase:
    """Maps servo period index k to the sample instant epoch + k * period, exactly.

    period_ns: sample period in ns (420 us = 420_000 ns on the CMOT).
    epoch_ns: ROS time of step 0 in ns.  Sim-clock runs start at a non-zero epoch so
    that ROS time is never zero (zero means "not set" to ROS tools).
    """

    period_ns: int
    epoch_ns: int = 0

    def __post_init__(self) -> None:
        if self.period_ns <= 0:
            raise ValueError(f'period_ns must be positive, got {self.period_ns}')

    @classmethod
    def from_seconds(cls, period: float, epoch: float = 0.0) -> 'TimeBase':
        """Build from a period and epoch in seconds (rounded to whole ns)."""
        return cls(seconds_to_ns(period), seconds_to_ns(epoch))

    @property
    def period(self) -> float:
        """Sample period in s."""
        return self.period_ns / NANOSECONDS_PER_SECOND

    def time_ns(self, step: int) -> int:
        """Sample instant of step, in ns."""
        return self.epoch_ns + step * self.period_ns

    def time(self, step: int) -> float:
        """Sample instant of step, in s."""
        return self.time_ns(step) / NANOSECONDS_PER_SECOND

    def step_at(self, time_ns: int) -> int:
        """Index of the last sample instant at or before time_ns."""
        return (time_ns - self.epoch_ns) // self.period_ns

    def first_step_at_or_after(self, time_ns: int) -> int:
        """Index of the first sample instant at or after time_ns."""
        return -((self.epoch_ns - time_ns) // self.period_ns)

    def start_step(self, start_ns: int, current_step: int, now_ns: int | None) -> int:
        """The step a command stamped to start at start_ns (ROS time) takes effect at.

        In sim time (now_ns None) the stamp is on this time base: the first sample instant
        at or after it.  On the wall clock the steps are the plant's and ROS time is the
        host's: current_step plus the whole periods from now_ns to the stamp (none for a
        stamp that has passed).
        """
        if now_ns is None:
            return self.first_step_at_or_after(start_ns)
        return current_step + max(0, -((now_ns - start_ns) // self.period_ns))
