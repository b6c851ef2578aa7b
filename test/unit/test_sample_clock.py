"""When the servo runs a control step: the sim-clock lockstep and the wall-clock sample
clock (ywagon_servo.sample_clock, no rclpy)."""

from __future__ import annotations

import pytest

from ywagon_servo.sample_clock import Lockstep, Wait, WallSampleClock

PERIOD_NS = 420_000


def sample(step: int) -> tuple:
    """An encoder sample of step as the node decodes it: (stamp ns, step, ticks, ...)."""
    return (step * PERIOD_NS, step, 1000 + step, 0)


def answered_lockstep(step: int, wait_for_host: bool = False) -> Lockstep:
    """A lockstep that has answered the sample of step (the host's horizon covers it)."""
    lockstep = Lockstep(wait_for_host)
    lockstep.on_horizon(step, 0)
    assert lockstep.on_sample(sample(step)) is False
    assert lockstep.runnable(step * PERIOD_NS) is None
    lockstep.answer()
    return lockstep


# --- Lockstep ----------------------------------------------------------------------------


@pytest.mark.parametrize('wait_for_host', [False, True])
def test_no_sample_before_the_first_sample(wait_for_host):
    """Without a sample there is nothing to run, whatever the clock says."""
    lockstep = Lockstep(wait_for_host)
    assert lockstep.runnable(10**15) is Wait.NO_SAMPLE
    assert lockstep.answered_step is None and lockstep.host_waits == 0


def test_a_sample_waits_until_the_clock_reaches_its_stamp():
    """A sample runs only once ROS time has reached its stamp."""
    lockstep = Lockstep(False)
    assert lockstep.on_sample(sample(5)) is False
    assert lockstep.runnable(5 * PERIOD_NS - 1) is Wait.CLOCK
    assert lockstep.runnable(5 * PERIOD_NS) is None
    assert lockstep.runnable(5 * PERIOD_NS + 1) is None


def test_answer_returns_the_sample_and_marks_its_step_answered():
    """answer() hands back the runnable sample; after it there is no new sample to run."""
    lockstep = Lockstep(False)
    first = sample(7)
    lockstep.on_sample(first)
    assert lockstep.runnable(10**12) is None  # the first sample may have any step
    assert lockstep.answer() is first
    assert lockstep.answered_step == 7
    assert lockstep.runnable(10**12) is Wait.NO_SAMPLE


def test_answer_without_a_sample_is_an_error():
    """answer() before any sample came raises and leaves nothing answered."""
    lockstep = Lockstep(False)
    with pytest.raises(RuntimeError, match='no sample'):
        lockstep.answer()
    assert lockstep.answered_step is None


def test_a_resent_answered_sample_is_reported_for_a_reanswer():
    """The plant resends an answered sample: on_sample says so, and no new step runs."""
    lockstep = answered_lockstep(3)
    assert lockstep.on_sample(sample(3)) is True
    assert lockstep.runnable(10**12) is Wait.NO_SAMPLE
    assert lockstep.answered_step == 3
    assert lockstep.on_sample(sample(4)) is False, 'the next step is a new sample'
    assert lockstep.runnable(10**12) is None


@pytest.mark.parametrize('step', [5, 6])
def test_a_sample_that_does_not_follow_the_answered_step_is_out_of_order(step):
    """After step 3 only step 4 may run: a later step is out of order."""
    lockstep = answered_lockstep(3)
    assert lockstep.on_sample(sample(step)) is False
    assert lockstep.runnable(10**12) is Wait.OUT_OF_ORDER
    lockstep.on_sample(sample(4))
    assert lockstep.runnable(10**12) is None
    assert lockstep.answer()[1] == 4


def test_a_stale_sample_neither_runs_nor_replaces_the_pending_one():
    """After step 3, with sample 4 pending, a stale sample 2 is ignored: 4 still runs."""
    lockstep = answered_lockstep(3)
    lockstep.on_sample(sample(4))
    assert lockstep.on_sample(sample(2)) is False
    assert lockstep.runnable(10**12) is None and lockstep.answer()[1] == 4


def test_an_out_of_order_sample_is_reported_before_the_host_is_waited_for():
    """With wait_for_host, a sample that can never run (it skips a step) is out of order
    even beyond the horizon, and is not counted as a host wait."""
    lockstep = answered_lockstep(3, wait_for_host=True)
    lockstep.on_sample(sample(6))
    assert lockstep.runnable(10**12) is Wait.OUT_OF_ORDER
    assert lockstep.host_waits == 0


def test_without_wait_for_host_the_horizon_is_ignored():
    """Without wait_for_host a step beyond the horizon with commands missing runs."""
    lockstep = Lockstep(False)
    lockstep.on_horizon(0, 3)
    lockstep.on_sample(sample(10))
    assert lockstep.runnable(10**12) is None
    assert lockstep.host_waits == 0


def test_with_wait_for_host_a_step_beyond_the_horizon_waits():
    """With wait_for_host a step runs once the host's horizon covers it."""
    lockstep = Lockstep(True)
    lockstep.on_sample(sample(0))
    assert lockstep.runnable(0) is Wait.HORIZON, 'no horizon yet: nothing is covered'
    lockstep.on_horizon(0, 0)
    assert lockstep.runnable(0) is None
    lockstep.answer()
    lockstep.on_sample(sample(1))
    assert lockstep.runnable(PERIOD_NS) is Wait.HORIZON
    lockstep.on_horizon(5, 0)
    assert lockstep.runnable(PERIOD_NS) is None


def test_with_wait_for_host_a_missing_command_waits():
    """A step inside the horizon waits until every command the host sent has arrived."""
    lockstep = Lockstep(True)
    lockstep.on_horizon(100, 2)
    lockstep.on_sample(sample(0))
    assert lockstep.commands_missing == 2
    lockstep.on_command()
    assert lockstep.runnable(0) is Wait.COMMAND
    assert lockstep.commands_missing == 1
    lockstep.on_command()
    assert lockstep.commands_missing == 0
    assert lockstep.runnable(0) is None


def test_the_horizon_is_reported_before_a_missing_command():
    """A step beyond the horizon with a command missing waits for the horizon."""
    lockstep = Lockstep(True)
    lockstep.on_horizon(3, 1)
    lockstep.on_sample(sample(4))
    assert lockstep.runnable(10**12) is Wait.HORIZON


def test_more_commands_than_announced_miss_none():
    """Commands ahead of the host's horizon message count as no missing command."""
    lockstep = Lockstep(True)
    lockstep.on_horizon(10, 1)
    lockstep.on_command()
    lockstep.on_command()
    assert lockstep.commands_missing == 0
    lockstep.on_sample(sample(0))
    assert lockstep.runnable(0) is None


def test_host_waits_counts_each_waiting_step_once():
    """host_waits counts the steps that waited for the host, not the calls that found
    them waiting, whether for the horizon or a command."""
    lockstep = Lockstep(True)
    lockstep.on_sample(sample(0))
    for _ in range(3):
        assert lockstep.runnable(0) is Wait.HORIZON
    assert lockstep.host_waits == 1
    lockstep.on_horizon(0, 1)
    assert lockstep.runnable(0) is Wait.COMMAND
    assert lockstep.host_waits == 1, 'the same step waiting for a command again'
    lockstep.on_command()
    assert lockstep.runnable(0) is None
    lockstep.answer()
    lockstep.on_sample(sample(1))
    assert lockstep.runnable(PERIOD_NS) is Wait.HORIZON
    assert lockstep.runnable(PERIOD_NS) is Wait.HORIZON
    assert lockstep.host_waits == 2
    lockstep.on_horizon(1, 1)
    assert lockstep.runnable(PERIOD_NS) is None
    lockstep.answer()
    lockstep.on_sample(sample(2))
    lockstep.on_horizon(2, 1)
    assert lockstep.runnable(2 * PERIOD_NS) is None
    assert lockstep.host_waits == 2, 'a step that did not wait is not counted'


def test_a_step_before_its_instant_does_not_count_as_a_host_wait():
    """The clock is checked before the host: a step not yet due is no host wait."""
    lockstep = Lockstep(True)
    lockstep.on_sample(sample(1))
    assert lockstep.runnable(PERIOD_NS - 1) is Wait.CLOCK
    assert lockstep.host_waits == 0
    assert lockstep.runnable(PERIOD_NS) is Wait.HORIZON
    assert lockstep.host_waits == 1


# --- WallSampleClock ---------------------------------------------------------------------


def test_wall_clock_ticks_count_nothing_before_the_first_sample():
    """Before the first sample a tick reports 0 quiet ticks and counts nothing late."""
    clock = WallSampleClock()
    assert [clock.on_tick() for _ in range(3)] == [0, 0, 0]
    assert clock.late == 0 and clock.missed == 0 and clock.step is None


def test_wall_clock_runs_only_newer_samples_and_counts_the_steps_skipped():
    """Only a step newer than the last one run is run; the steps jumped over are missed,
    once, even if they arrive afterwards."""
    clock = WallSampleClock()
    assert clock.on_sample(5) is True
    assert clock.missed == 0, 'the steps before the first sample are not missed'
    assert clock.on_sample(6) is True
    assert clock.on_sample(6) is False
    assert clock.on_sample(4) is False
    assert clock.on_sample(9) is True
    assert clock.missed == 2 and clock.step == 9
    assert clock.on_sample(8) is False, 'an overtaken sample is not run'
    assert clock.missed == 2 and clock.step == 9


def test_wall_clock_tick_counts_the_ticks_in_a_row_without_a_new_sample():
    """on_tick returns the quiet ticks in a row, reset by a new sample; late counts all."""
    clock = WallSampleClock()
    clock.on_sample(0)
    assert [clock.on_tick() for _ in range(4)] == [0, 1, 2, 3]
    assert clock.late == 3
    clock.on_sample(1)
    assert clock.on_tick() == 0
    assert clock.on_tick() == 1
    assert clock.late == 4
    clock.on_sample(2)
    clock.on_sample(3)
    assert clock.on_tick() == 0, 'two samples between ticks are one new step run'
    assert clock.late == 4


def test_wall_clock_an_old_sample_does_not_reset_the_quiet_ticks():
    """A sample of a step already run is no sign of life for the watchdog."""
    clock = WallSampleClock()
    clock.on_sample(3)
    assert clock.on_tick() == 0
    assert clock.on_tick() == 1
    assert clock.on_sample(2) is False
    assert clock.on_sample(3) is False
    assert clock.on_tick() == 2
