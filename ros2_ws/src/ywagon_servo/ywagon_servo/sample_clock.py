"""When the servo runs a control step: the lockstep (sim clock) and the plant's sample
clock seen from the servo (wall clock).  No rclpy: the node feeds these classes its
messages and clock readings and acts on their answers.

Sim clock (:class:`Lockstep`).  The plant publishes the sample of step k and waits for its
answer.  The servo runs step k once the sample has arrived, ROS time has reached its
instant, and -- with wait_for_host -- the host's command_horizon covers k and every
command the host has sent has arrived.  A sample that was already answered (the plant
resent it after a lost answer) is answered again, without a new control step.

Wall clock (:class:`WallSampleClock`).  The plant's timer is the sample clock and each
sample carries its step: the servo runs the newest sample it has, whatever steps came in
between (a lost or skipped sample is a period the servo missed, and its core coasts over
it).  The servo's own timer, one tick a period, counts the ticks in a row at which no new
sample had come: the encoder watchdog's measure.  Ticks, not elapsed time: after a stall
of the servo itself its first tick may run before the samples queued meanwhile, and the
samples have not stopped for that.
"""

from __future__ import annotations

from enum import Enum


class Wait(Enum):
    """Why the lockstep cannot run a step yet."""

    NO_SAMPLE = 'no new sample'
    CLOCK = 'ROS time has not reached the sample instant'
    HORIZON = "the host's command horizon does not cover the step"
    COMMAND = 'a move command the host has sent has not arrived'
    OUT_OF_ORDER = 'the sample does not follow the step answered last'


class Lockstep:
    """The sim-clock gate of the control step; see the module docstring.

    wait_for_host: also wait for the host's horizon and its commands.
    """

    def __init__(self, wait_for_host: bool) -> None:
        self._wait_for_host = wait_for_host
        #: (stamp ns, step, ...) of the newest sample received, or None.
        self.sample: tuple | None = None
        #: The step answered last (None before the first).
        self.answered_step: int | None = None
        self._horizon = (-1, 0)  # (last_step, commands_sent) of the host's promise
        self._commands_received = 0
        #: Steps that had to wait for the host, since start.
        self.host_waits = 0
        self._waited_step: int | None = None

    def on_sample(self, sample: tuple) -> bool:
        """A sample (stamp ns, step, ...) arrived; True when its step was answered already
        (the caller answers it again).  One older than that is ignored."""
        answered = self.answered_step
        if answered is not None and sample[1] <= answered:
            return sample[1] == answered
        self.sample = sample
        return False

    def on_horizon(self, last_step: int, commands_sent: int) -> None:
        """The host's command_horizon."""
        self._horizon = (last_step, commands_sent)

    def on_command(self) -> None:
        """A move command arrived."""
        self._commands_received += 1

    @property
    def commands_missing(self) -> int:
        """Commands the host has sent that have not arrived."""
        return max(0, self._horizon[1] - self._commands_received)

    def runnable(self, clock_ns: int) -> Wait | None:
        """None when the sample can be run now (ROS time clock_ns), else why not.

        The first time a step waits for the host it counts in host_waits.
        """
        sample = self.sample
        if sample is None or sample[1] == self.answered_step:
            return Wait.NO_SAMPLE
        if clock_ns < sample[0]:
            return Wait.CLOCK
        step = sample[1]
        if self.answered_step is not None and step != self.answered_step + 1:
            return Wait.OUT_OF_ORDER
        if self._wait_for_host:
            last_step, commands_sent = self._horizon
            if step > last_step or self._commands_received < commands_sent:
                if step != self._waited_step:
                    self._waited_step = step
                    self.host_waits += 1
                return Wait.HORIZON if step > last_step else Wait.COMMAND
        return None

    def answer(self) -> tuple:
        """Mark the runnable sample answered; returns it.  Raises RuntimeError without one."""
        sample = self.sample
        if sample is None:
            raise RuntimeError('no sample to answer: runnable() said NO_SAMPLE')
        self.answered_step = sample[1]
        return sample


class WallSampleClock:
    """The plant's sample clock as the servo sees it in wall mode; see the module docstring."""

    def __init__(self) -> None:
        #: The step run last (None before the first sample).
        self.step: int | None = None
        self._ticked_step: int | None = None
        self._quiet_ticks = 0
        #: Steps the plant sampled that the servo never ran (lost or overtaken), since start.
        self.missed = 0
        #: Timer ticks at which no new sample had come since the tick before.
        self.late = 0

    def on_sample(self, step: int) -> bool:
        """A sample of step arrived: True to run it (it is newer than the last)."""
        if self.step is not None and step <= self.step:
            return False
        if self.step is not None:
            self.missed += step - self.step - 1
        self.step = step
        return True

    def on_tick(self) -> int:
        """The servo's timer ticked: the ticks in a row, this one included, without a new
        sample (0 before the first sample), for the encoder watchdog."""
        if self.step is None:
            return 0
        if self.step == self._ticked_step:
            self.late += 1
            self._quiet_ticks += 1
        else:
            self._quiet_ticks = 0
        self._ticked_step = self.step
        return self._quiet_ticks
