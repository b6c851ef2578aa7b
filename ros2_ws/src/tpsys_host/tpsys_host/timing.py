"""How the loop ran in real time, from the servo's per-cycle records (no rclpy).

The servo stamps each ServoState with its sample instant (sim time in sim mode, the
tick's wall-clock time in wall mode) and the wall-clock compute time of its control
step.  The host adds the wall-clock arrival time of the batch that brought it.  From
these: the real-time factor, the compute-time distribution and, in wall mode, the period jitter.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ywagon_common.timebase import NANOSECONDS_PER_SECOND


def distribution_us(values: np.ndarray) -> dict[str, float]:
    """Mean, median, 99th percentile and maximum of values in s, as µs (2 decimals)."""
    if values.size == 0:
        return {}
    micro = values * 1e6
    return {
        'mean': round(float(np.mean(micro)), 2),
        'p50': round(float(np.median(micro)), 2),
        'p99': round(float(np.percentile(micro, 99)), 2),
        'max': round(float(np.max(micro)), 2),
    }


@dataclass
class LoopTiming:
    """Collects (step, stamp, compute time, arrival) per servo record; summarises a span."""

    period: float
    steps: list[int] = field(default_factory=list)
    stamps: list[float] = field(default_factory=list)
    compute: list[float] = field(default_factory=list)
    arrivals: list[float] = field(default_factory=list)

    def add_records(self, records: list, arrival: float) -> None:
        """Record servo cycles (ServoState records) that arrived together at arrival (s)."""
        self.steps.extend(record.step for record in records)
        self.stamps.extend(record.stamp_ns / NANOSECONDS_PER_SECOND for record in records)
        self.compute.extend(record.compute_time for record in records)
        self.arrivals.extend([arrival] * len(records))

    def summary(self, first_step: int | None, last_step: int | None, wall_clock: bool) -> dict:
        """Figures over steps first_step..last_step (all when None).

        real_time_factor: the period over the wall time per step, the slope of a straight
        line fitted to arrival time against step (a line, not first and last, so that a
        host that takes its records in batches does not bias it).  period_error (wall
        clock only): |stamp difference - period|.
        """
        steps = np.asarray(self.steps)
        if steps.size == 0:
            return {}
        lo = first_step if first_step is not None else int(steps[0])
        hi = last_step if last_step is not None else int(steps[-1])
        keep = (steps >= lo) & (steps <= hi)
        if np.count_nonzero(keep) < 2:
            return {}
        kept_steps = steps[keep]
        arrivals = np.asarray(self.arrivals)[keep]
        span = float(arrivals[-1] - arrivals[0])
        wall_per_step = float(np.polyfit(kept_steps - kept_steps[0], arrivals - arrivals[0], 1)[0])
        figures = {
            'cycles': int(kept_steps.size),
            'wall_time': round(span, 4),
            'real_time_factor': (
                round(self.period / wall_per_step, 4) if wall_per_step > 0 else None
            ),
            'compute_time_us': distribution_us(np.asarray(self.compute)[keep]),
        }
        if wall_clock:
            stamps = np.asarray(self.stamps)[keep]
            figures['period_error_us'] = distribution_us(np.abs(np.diff(stamps) - self.period))
        return figures
