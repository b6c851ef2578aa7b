"""Statistics of a periodic loop for /diagnostics: compute time, period jitter, misses,
and the time an answer takes."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

#: Bins of the answer-time histogram per sample period (its resolution: 1/40 period).
ANSWER_BINS_PER_PERIOD = 40


@dataclass
class WindowStatistic:
    """Count, mean and maximum of a quantity over the current reporting window."""

    count: int = 0
    total: float = 0.0
    maximum: float = 0.0

    def add(self, value: float) -> None:
        """Record one value."""
        self.count += 1
        self.total += value
        if value > self.maximum:
            self.maximum = value

    @property
    def mean(self) -> float:
        """Mean of the window (0 when empty)."""
        return self.total / self.count if self.count else 0.0


@dataclass
class Histogram:
    """Counts of a non-negative quantity in bins of bin_width from 0; the last bin also
    takes everything above it.  Cumulative (never reset)."""

    bin_width: float
    bins: int
    counts: list[int] = field(init=False)

    def __post_init__(self) -> None:
        self.counts = [0] * self.bins

    def add(self, value: float) -> None:
        """Record one value."""
        self.counts[min(int(value / self.bin_width), self.bins - 1)] += 1

    @property
    def total(self) -> int:
        """How many values were recorded."""
        return sum(self.counts)

    def quantile(self, fraction: float) -> float:
        """Upper edge of the bin that holds the given fraction of the values (NaN when
        empty; the last bin's edge for values beyond it)."""
        needed, seen = fraction * self.total, 0
        if needed <= 0.0:
            return math.nan
        for index, count in enumerate(self.counts):
            seen += count
            if seen >= needed:
                return (index + 1) * self.bin_width
        return self.bins * self.bin_width

    def at_or_above(self, value: float) -> int:
        """How many values fell in bins starting at or above value."""
        return sum(self.counts[math.ceil(value / self.bin_width - 1e-9) :])


@dataclass
class LoopStatistics:
    """Counters of a control loop: totals since start plus a window reset by the reporter.

    Times in s.  'late' counts periods whose input had not arrived (the previous value
    was held); 'missed' counts periods the loop could not run on time (timer overrun);
    answer_time, of a loop that sends a sample and waits for its answer (the plant on
    the wall clock), the time from a sample to its answer, for the answers in time.
    """

    nominal_period: float
    cycles: int = 0
    late: int = 0
    missed: int = 0
    compute: WindowStatistic = field(default_factory=WindowStatistic)
    period_error: WindowStatistic = field(default_factory=WindowStatistic)
    answer_time: Histogram = field(init=False)
    _last_start: float | None = None

    def __post_init__(self) -> None:
        self.answer_time = Histogram(
            self.nominal_period / ANSWER_BINS_PER_PERIOD, 2 * ANSWER_BINS_PER_PERIOD
        )

    def cycle(self, start: float, compute_time: float) -> None:
        """Record one executed cycle that started at wall time start (s)."""
        self.cycles += 1
        self.compute.add(compute_time)
        if self._last_start is not None:
            self.period_error.add(abs(start - self._last_start - self.nominal_period))
        self._last_start = start

    def report(self) -> dict[str, float | int]:
        """Figures for a diagnostics message; starts a new window (the answer-time
        figures, when there are answers, are since the start: p50 and p99 to 1/40 of a
        period, and how many took half a period or more)."""
        figures = {
            'cycles': self.cycles,
            'late_inputs': self.late,
            'missed_cycles': self.missed,
            'compute_time_mean_us': round(self.compute.mean * 1e6, 2),
            'compute_time_max_us': round(self.compute.maximum * 1e6, 2),
            'period_jitter_mean_us': round(self.period_error.mean * 1e6, 2),
            'period_jitter_max_us': round(self.period_error.maximum * 1e6, 2),
            'window_cycles': self.compute.count,
        }
        answers = self.answer_time
        if answers.total:
            figures['answer_time_p50_us'] = round(answers.quantile(0.5) * 1e6, 1)
            figures['answer_time_p99_us'] = round(answers.quantile(0.99) * 1e6, 1)
            figures['answers_over_half_period'] = answers.at_or_above(self.nominal_period / 2)
        self.compute = WindowStatistic()
        self.period_error = WindowStatistic()
        return figures
