"""Which current reference drives each sample period, and when the plant may integrate
it: the +-10 V line from the CMOT to the amplifier, and the amplifier's reference
watchdog (no rclpy).

With ``output_delay_periods`` d the current the servo computes from sample k drives
period k+d (d = 1: a CMOT that writes its DAC at the next sample interrupt).  Before the
servo's first answers the line carries 0 A with the amplifier enabled, as at power-up.

* :class:`ReferenceLine` is the line for a loop that has every answer at once (the
  in-process loop, a replay): send the command of this sample, get the one that drives
  this period.
* :class:`PeriodSchedule` is the plant node's: answers arrive as messages, the sample
  clock ticks, and a period can be integrated once the answer that drives it has come
  and its sample has gone out.  In wall mode a tick whose period is still waiting
  integrates it with the newest reference instead -- the line holds its last value --
  and counts it late; once answers have come, ``timeout_periods`` late periods in a row
  trip the watchdog, which holds the amplifier's output stage off (its ready line low)
  until an answer comes again.  (Before the first answer the plant waits for a servo,
  its amplifier enabled at 0 A: no servo is no servo that died.)  With d = 1 the answer
  to sample k may come up to two periods after the sample left (before the tick that
  must publish sample k+2), with d = 0 one period.
"""

from __future__ import annotations

from collections import deque
from typing import NamedTuple


class Reference(NamedTuple):
    """A current reference as the plant receives it: the step it answers, A, enable line."""

    step: int
    current: float
    enable: bool


#: What drives the periods before the servo's first answers: 0 A, amplifier enabled.
POWER_UP = Reference(-1, 0.0, True)


class ReferenceLine:
    """The commands on their way to the amplifier, for loops that hold every answer.

    delay_periods: d; send() then returns the command sent d samples before.
    """

    def __init__(self, delay_periods: int) -> None:
        self._queue = deque([(POWER_UP.current, POWER_UP.enable)] * delay_periods)

    def send(self, current: float, enable: bool) -> tuple[float, bool]:
        """The command computed from this sample in; the (current A, enable) that drives
        this sample's period out."""
        queue = self._queue
        if not queue:
            return current, enable
        queue.append((current, enable))
        return queue.popleft()


class PeriodSchedule:
    """The plant node's answers and periods; see the module docstring.

    delay_periods: d.  timeout_periods: late periods in a row that trip the watchdog.
    """

    def __init__(self, delay_periods: int, timeout_periods: int) -> None:
        if timeout_periods < 1:
            raise ValueError(f'timeout_periods must be at least 1, got {timeout_periods}')
        self._delay = delay_periods
        self._timeout = timeout_periods
        self._answers: dict[int, Reference] = {}
        #: The newest reference received (POWER_UP before the first).
        self.latest = POWER_UP
        self._missing = 0
        #: Periods integrated on a held reference, since start.
        self.late = 0
        #: The longest run of late periods, since start.
        self.longest_gap = 0
        #: True while the watchdog holds the output stage off.
        self.tripped = False

    def on_reference(self, reference: Reference) -> None:
        """An answer arrived (a duplicate is harmless)."""
        self._answers[reference.step] = reference
        if reference.step >= self.latest.step:
            self.latest = reference

    def driving(self, period: int) -> Reference | None:
        """The answer that drives period if it has come (None: not yet).  Taking it ends
        a run of late periods and a tripped watchdog."""
        source = period - self._delay
        reference: Reference | None = POWER_UP
        if source >= 0:
            reference = self._answers.pop(source, None)
        if reference is not None:
            for step in [s for s in self._answers if s < source]:  # late ones, not needed
                del self._answers[step]
            self._missing = 0
            self.tripped = False
        return reference

    def held(self) -> Reference | None:
        """A period whose answer has not come is integrated now: the newest reference
        (None: the watchdog has tripped, output off).  Before the first answer it is
        POWER_UP, not late."""
        if self.latest is POWER_UP:
            return POWER_UP
        self.late += 1
        self._missing += 1
        self.longest_gap = max(self.longest_gap, self._missing)
        if self._missing >= self._timeout:
            self.tripped = True
        return None if self.tripped else self.latest
