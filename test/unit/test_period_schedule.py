"""Which current reference drives each sample period: the reference line of the in-process
loops and the plant node's schedule with its watchdog (ywagon_plant.period_schedule)."""

from __future__ import annotations

import pytest

from ywagon_plant.period_schedule import POWER_UP, PeriodSchedule, Reference, ReferenceLine


def answer(step: int) -> Reference:
    """The servo's answer to the sample of step (a current telling the steps apart)."""
    return Reference(step, 0.1 * (step + 1), True)


# --- ReferenceLine -----------------------------------------------------------------------

COMMANDS = [(1.0, True), (-2.0, True), (0.5, False), (3.0, True), (-0.25, True)]


def test_reference_line_without_delay_passes_each_command_at_once():
    """With delay 0 the command of this sample drives this sample's period."""
    line = ReferenceLine(0)
    assert [line.send(*command) for command in COMMANDS] == COMMANDS


@pytest.mark.parametrize('delay', [1, 2])
def test_reference_line_shifts_the_commands_by_the_delay(delay):
    """With delay d the first d periods get 0 A enabled (power-up), then the commands in
    order, d samples late."""
    line = ReferenceLine(delay)
    driven = [line.send(*command) for command in COMMANDS]
    power_up = (POWER_UP.current, POWER_UP.enable)
    assert power_up == (0.0, True)
    assert driven == [power_up] * delay + COMMANDS[:-delay]


# --- PeriodSchedule: answers ---------------------------------------------------------------


@pytest.mark.parametrize('delay', [0, 1])
def test_driving_gives_the_answer_to_sample_period_minus_delay(delay):
    """Period k is driven by the answer to sample k - d, once it has arrived."""
    schedule = PeriodSchedule(delay, timeout_periods=3)
    for period in range(delay):
        assert schedule.driving(period) == POWER_UP
    for period in range(delay, delay + 4):
        assert schedule.driving(period) is None, 'the answer has not come yet'
        schedule.on_reference(answer(period - delay))
        assert schedule.driving(period) == answer(period - delay)
    assert schedule.late == 0 and not schedule.tripped


@pytest.mark.parametrize('delay', [1, 2])
def test_power_up_drives_the_periods_before_the_first_answers(delay):
    """The periods before the delay run on 0 A enabled, whatever has arrived."""
    schedule = PeriodSchedule(delay, timeout_periods=1)
    schedule.on_reference(answer(0))
    assert [schedule.driving(period) for period in range(delay)] == [POWER_UP] * delay
    assert schedule.driving(delay) == answer(0)


def test_driving_takes_only_the_answer_for_its_period():
    """A later answer does not drive an earlier period: the period waits for its own."""
    schedule = PeriodSchedule(1, timeout_periods=3)
    schedule.on_reference(answer(1))
    assert schedule.driving(1) is None
    schedule.on_reference(answer(0))
    assert schedule.driving(1) == answer(0)
    assert schedule.driving(2) == answer(1)


def test_latest_never_goes_back_to_an_older_step():
    """Answers out of order: the newest step stays the latest, duplicates included."""
    schedule = PeriodSchedule(1, timeout_periods=3)
    assert schedule.latest == POWER_UP
    schedule.on_reference(answer(0))
    assert schedule.latest == answer(0)
    schedule.on_reference(answer(3))
    schedule.on_reference(answer(1))
    schedule.on_reference(answer(0))
    assert schedule.latest == answer(3)
    schedule.on_reference(answer(3))
    assert schedule.latest == answer(3)


# --- PeriodSchedule: late periods and the watchdog ---------------------------------------


def test_held_integrates_on_the_newest_reference_and_counts_it_late():
    """A period without its answer runs on the newest reference: late, a gap of one."""
    schedule = PeriodSchedule(1, timeout_periods=3)
    schedule.on_reference(answer(2))
    schedule.on_reference(answer(1))
    assert schedule.held() == answer(2)
    assert schedule.late == 1 and schedule.longest_gap == 1 and not schedule.tripped


def test_before_the_first_answer_the_plant_waits_for_a_servo_without_a_watchdog():
    """No answer yet: the periods run on POWER_UP (0 A, enabled), none counts late and
    the watchdog cannot trip -- it supervises a servo that has answered."""
    schedule = PeriodSchedule(0, timeout_periods=2)
    assert all(schedule.held() == POWER_UP for _ in range(10))
    assert schedule.late == 0 and not schedule.tripped
    schedule.on_reference(answer(10))
    assert schedule.driving(10) == answer(10)
    assert schedule.held() == answer(10) and schedule.held() is None and schedule.tripped


def test_watchdog_trips_after_timeout_late_periods_in_a_row_and_resets_on_an_answer():
    """timeout late periods in a row trip the watchdog (None: output off); a period that
    finds its answer ends the run and the trip, and the next run counts from one."""
    schedule = PeriodSchedule(1, timeout_periods=3)
    assert schedule.driving(0) == POWER_UP
    schedule.on_reference(answer(0))
    assert schedule.driving(1) == answer(0)
    assert schedule.driving(2) is None
    assert schedule.held() == answer(0)
    assert schedule.held() == answer(0)
    assert not schedule.tripped
    assert schedule.held() is None, 'the third late period in a row trips the watchdog'
    assert schedule.tripped
    assert schedule.held() is None
    assert schedule.late == 4 and schedule.longest_gap == 4
    schedule.on_reference(answer(5))
    assert schedule.driving(6) == answer(5)
    assert not schedule.tripped
    assert schedule.held() == answer(5), 'a new run of late periods starts at one'
    assert schedule.held() == answer(5)
    assert not schedule.tripped
    assert schedule.late == 6 and schedule.longest_gap == 4


def test_a_timeout_of_one_trips_at_the_first_late_period():
    """timeout_periods = 1: one late period already holds the output off."""
    schedule = PeriodSchedule(0, timeout_periods=1)
    schedule.on_reference(answer(0))
    assert schedule.driving(0) == answer(0)
    assert schedule.held() is None and schedule.tripped
    schedule.on_reference(answer(2))
    assert schedule.driving(2) == answer(2) and not schedule.tripped


def test_a_missing_answer_does_not_reset_the_watchdog():
    """Only a period that finds its answer resets the run: a miss keeps it going."""
    schedule = PeriodSchedule(0, timeout_periods=2)
    schedule.on_reference(answer(0))
    assert schedule.driving(0) == answer(0)
    assert schedule.held() == answer(0)
    assert schedule.driving(2) is None
    assert schedule.held() is None and schedule.tripped


def test_an_answer_after_its_late_period_does_not_drive_a_later_period():
    """The answer to a period already run late is not used as a later period's answer
    (only as the newest held value), and is dropped once a later answer is taken."""
    schedule = PeriodSchedule(1, timeout_periods=5)
    schedule.on_reference(answer(0))
    assert schedule.driving(1) == answer(0)
    assert schedule.driving(2) is None
    assert schedule.held() == answer(0)  # period 2 ran late on answer 0
    schedule.on_reference(answer(1))  # ... then its answer came
    assert schedule.driving(3) is None, 'period 3 needs the answer to sample 2'
    assert schedule.held() == answer(1)  # the line holds the newest value
    schedule.on_reference(answer(3))
    assert schedule.driving(4) == answer(3)
    assert schedule.driving(2) is None, 'the late answer 1 was dropped with answer 3'


@pytest.mark.parametrize('timeout', [0, -1])
def test_a_timeout_below_one_period_is_refused(timeout):
    """The watchdog needs at least one late period to trip on."""
    with pytest.raises(ValueError, match=f'timeout_periods must be at least 1, got {timeout}'):
        PeriodSchedule(1, timeout)
