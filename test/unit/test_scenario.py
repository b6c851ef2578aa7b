"""Unit tests of the host's scenario logic: parse_scenario and ScenarioRunner (no rclpy)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from test_metrics import PERIOD, UM
from tpsys_host.rigs import scenario_file
from tpsys_host.scenario import (
    FAULTS,
    PlannedCommand,
    PlannedFault,
    ScenarioError,
    ScenarioFault,
    ScenarioMove,
    ScenarioRunner,
    load_scenario,
    parse_scenario,
)
from ywagon_servo.servo_core import Reason

STANDSTILL, MOVING, SETTLING, FAULT = 0, 1, 2, 3  # ServoStatus.STATE_*

#: The float fields of ywagon_msgs/ServoState (packed by servo_record_bytes).
SERVO_FLOAT_FIELDS = (
    'reference_position',
    'reference_velocity',
    'reference_acceleration',
    'reference_jerk',
    'measured_position',
    'estimated_position',
    'estimated_velocity',
    'estimated_disturbance',
    'position_error',
    'velocity_error',
    'integral_error',
    'current_feedforward_acceleration',
    'current_feedforward_friction',
    'current_feedforward_cogging',
    'current_disturbance_compensation',
    'current_feedback',
    'current_command',
)


# --- ScenarioRunner ----------------------------------------------------------------------


def servo_record(
    step, move_id=0, state=STANDSTILL, reference_position=0.2, measured_position=None, **extra
):
    """A servo cycle record with every field servo_record_bytes packs."""
    values = dict.fromkeys(SERVO_FLOAT_FIELDS, 0.0)
    values.update(
        reference_position=reference_position,
        measured_position=(reference_position if measured_position is None else measured_position),
    )
    values.update(extra)
    return SimpleNamespace(
        step=step,
        move_id=move_id,
        state=state,
        saturated=False,
        amplifier_enable=True,
        encoder_ticks=round(values['measured_position'] / 0.5e-6),
        encoder_ok=True,
        amplifier_ready=True,
        current_monitor=0.0,
        applied_step=step - 2,
        **values,
    )


def truth_record(step, **fields):
    """A plant truth record with every field truth_record_bytes packs (zeros by default)."""
    values = dict.fromkeys(
        (
            'velocity',
            'acceleration',
            'position',
            'current',
            'motor_force',
            'friction_force',
            'cogging_force',
            'disturbance_force',
            'payload_displacement',
            'scale_displacement',
            'encoder_offset',
        ),
        0.0,
    )
    values.update(stuck=False, reference_late=False, **fields)
    return SimpleNamespace(step=step, **values)


def two_move_scenario(start_time=0.1, hold=0.3):
    """+10 mm then back to 0.2 m absolute."""
    return parse_scenario(
        {
            'name': 'synthetic',
            'start_time': start_time,
            'moves': [{'by': 0.01, 'hold': hold}, {'target': 0.2, 'hold': 0.0502}],
        }
    )


@pytest.mark.parametrize('start_time, start_step', [(0.1, 238), (0.1002, 239), (0.05, 119)])
def test_first_command_starts_at_rounded_start_time(start_time, start_step):
    """The first move starts at round(start_time / period): 0.1 s -> 238, 0.1002 s -> 239."""
    runner = ScenarioRunner(two_move_scenario(start_time), PERIOD, use_truth=False)
    commands = runner.on_servo_record(servo_record(0))
    assert commands == [
        PlannedCommand(1, pytest.approx(0.21), start_step, runner.scenario.moves[0])
    ]
    assert runner.on_servo_record(servo_record(1)) == []
    assert not runner.finished


def test_first_record_too_late_fails_the_scenario():
    """A servo first seen after start_time minus the lead time cannot start in time."""
    runner = ScenarioRunner(two_move_scenario(), PERIOD, use_truth=False)
    assert runner.on_servo_record(servo_record(230)) == []
    assert runner.finished and not runner.result().ok
    assert '230' in runner.result().errors[0]


def feed_move(runner, first_step, steps, move_id, start, target, hold_until, after):
    """Feed a move of `steps` MOVING cycles from first_step, then SETTLING until hold_until.

    after: measured minus target for the cycles after the reference end.
    Returns the commands returned at each step, keyed by step.
    """
    sent = {}
    for k in range(steps):
        position = start + (target - start) * k / steps
        sent[first_step + k] = runner.on_servo_record(
            servo_record(first_step + k, move_id, MOVING, position)
        )
    for j, step in enumerate(range(first_step + steps, hold_until + 1)):
        deviation = after[j] if j < len(after) else 0.0
        sent[step] = runner.on_servo_record(
            servo_record(step, move_id, SETTLING, target, target + deviation)
        )
    return sent


def test_runner_sequences_moves_and_evaluates_them():
    """Next move starts at reference end + round(hold / period); metrics come from the window."""
    runner = ScenarioRunner(two_move_scenario(), PERIOD, use_truth=False)
    first = runner.on_servo_record(servo_record(0))
    assert first[0].start_step == 238
    for step in range(1, 238):
        assert runner.on_servo_record(servo_record(step)) == []
    # move 1: 100 cycles moving (238..337), reference ends at 338, hold 0.3 s = 714 steps
    sent = feed_move(
        runner, 238, 100, 1, 0.2, 0.21, 1051, after=[-2 * UM, 3 * UM, -1.5 * UM, 0.5 * UM]
    )
    planned = {step: commands for step, commands in sent.items() if commands}
    assert list(planned) == [338]
    assert planned[338] == [PlannedCommand(2, 0.2, 338 + 714, runner.scenario.moves[1])]
    result = runner.result()
    assert [m.move_id for m in result.moves] == [1]  # window 238..1051 closed
    move = result.moves[0]
    assert move.start_position == 0.2
    assert move.target_position == pytest.approx(0.21)
    assert move.reference_duration == pytest.approx(100 * PERIOD)
    assert move.overshoot == pytest.approx(3 * UM, abs=1e-15)
    assert move.undershoot == pytest.approx(2 * UM, abs=1e-15)
    assert move.settling_time == pytest.approx(3 * PERIOD)
    assert math.isnan(move.acceleration_error.rms)  # no truth: no acceleration
    assert not runner.finished
    # move 2: 50 cycles (1052..1101), ends at 1102, hold 0.0502 s = 120 steps
    sent = feed_move(runner, 1052, 50, 2, 0.21, 0.2, 1102 + 120 - 1, after=[])
    assert not any(sent.values())
    assert runner.finished and runner.final_step == 1221
    result = runner.result()
    assert result.ok and [m.move_id for m in result.moves] == [1, 2]
    assert result.first_step == 0 and result.last_step == 1221 and result.data_gaps == 0
    assert result.moves[1].overshoot == 0.0
    assert runner.on_servo_record(servo_record(1222)) == []


@pytest.mark.parametrize('early', [0, 9])
def test_a_move_the_servo_begins_early_ends_the_window_before_it(early):
    """On the wall clock the servo begins a move at its start time, which falls `early`
    steps before the planned step when the rig lost that many periods since the command
    was planned: the window of the move before ends where the next one begins (it holds
    none of its lag), and the next move's window starts there."""
    runner = ScenarioRunner(two_move_scenario(), PERIOD, use_truth=False, wall_clock=True)
    runner.on_servo_record(servo_record(0))
    for step in range(1, 238):
        runner.on_servo_record(servo_record(step))
    begins = 338 + 714 - early  # planned at 1052 (reference end 338 + hold 714)
    feed_move(runner, 238, 100, 1, 0.2, 0.21, begins - 1, after=[-2 * UM, 3 * UM])
    # planned to end at 1051: closed only when on time, else when move 2 shows
    assert len(runner.result().moves) == (1 if early == 0 else 0)
    # move 2 begins: the wagon lags its reference by 4 um in the first cycles
    for k in range(50):
        reference = 0.21 - 0.01 * k / 50
        runner.on_servo_record(servo_record(begins + k, 2, MOVING, reference, reference + 4 * UM))
    for step in range(begins + 50, begins + 50 + 120):
        runner.on_servo_record(servo_record(step, 2, SETTLING, 0.2))
    result = runner.result()
    assert runner.finished and result.ok
    first, second = result.moves
    assert first.undershoot == pytest.approx(2 * UM, abs=1e-15)  # not the next move's lag
    assert first.overshoot == pytest.approx(3 * UM, abs=1e-15)
    assert first.settled and first.settling_time == pytest.approx(2 * PERIOD)
    assert second.reference_duration == pytest.approx(50 * PERIOD)
    assert second.position_error.rms == pytest.approx(4 * UM, rel=1e-9)


def test_runner_waits_for_truth_before_evaluating():
    """With use_truth the window is evaluated only when the truth has covered it."""
    scenario = parse_scenario({'start_time': 0.05, 'moves': [{'by': 0.01, 'hold': 0.05}]})
    runner = ScenarioRunner(scenario, PERIOD, use_truth=True)
    assert runner.on_servo_record(servo_record(0))[0].start_step == 119
    for step in range(1, 119):
        runner.on_servo_record(servo_record(step))
    feed_move(runner, 119, 10, 1, 0.2, 0.21, 129 + 119 - 1, after=[])
    assert runner.final_step == 247 and not runner.finished
    for step in range(0, 248):
        runner.on_truth_record(truth_record(step, acceleration=0.5))
        assert runner.finished == (step == 247)
    move = runner.result().moves[0]
    assert move.acceleration_error.rms == pytest.approx(0.5)  # 0 reference, 0.5 true


def test_runner_counts_a_gap_and_places_the_records_around_it():
    """A missing servo record is a gap: the result says so, the window has NaN at its
    step (left out of the moving-phase statistics) and the records after it keep their
    steps (the overshoot and settling after the reference end are exact)."""
    runner = ScenarioRunner(two_move_scenario(), PERIOD, use_truth=False)
    for step in range(238):
        runner.on_servo_record(servo_record(step))
    for k in range(100):
        if k != 50:  # step 288 is lost
            runner.on_servo_record(servo_record(238 + k, 1, MOVING, 0.2 + 0.01 * k / 100))
    after = [-2 * UM, 3 * UM, -1.5 * UM, 0.5 * UM]
    for j, step in enumerate(range(338, 1052)):
        deviation = after[j] if j < len(after) else 0.0
        runner.on_servo_record(servo_record(step, 1, SETTLING, 0.21, 0.21 + deviation))
    result = runner.result()
    assert result.data_gaps == 1 and 'gaps' in result.errors[0]
    move = result.moves[0]
    assert move.position_error.rms == 0.0 and move.position_error.peak == 0.0
    assert move.overshoot == pytest.approx(3 * UM, abs=1e-15)
    assert move.settling_time == pytest.approx(3 * PERIOD)


def test_digests_cover_the_records_up_to_the_final_step():
    """Servo records after the final step (taken while the truth catches up) are not
    digested: the digest equals that of a run fed exactly up to the final step."""
    scenario = parse_scenario({'start_time': 0.05, 'moves': [{'by': 0.01, 'hold': 0.05}]})

    def servo_digest(extra_steps):
        runner = ScenarioRunner(scenario, PERIOD, use_truth=True)
        for step in range(119):
            runner.on_servo_record(servo_record(step))
        feed_move(runner, 119, 10, 1, 0.2, 0.21, 247 + extra_steps, after=[])
        for step in range(248):
            runner.on_truth_record(truth_record(step))
        assert runner.finished and runner.final_step == 247
        return runner.result().servo_digest

    assert servo_digest(5) == servo_digest(0)


def test_runner_reports_a_servo_fault():
    """A FAULT record ends the scenario with an error."""
    runner = ScenarioRunner(two_move_scenario(), PERIOD, use_truth=False)
    runner.on_servo_record(servo_record(0))
    runner.on_servo_record(servo_record(1, state=FAULT))
    assert runner.finished and not runner.result().ok
    assert 'fault' in runner.result().errors[0]


def fault_scenario(at=0.2, observe=0.1):
    """One 10 mm move from 0.1 s, an air-pressure loss at `at`."""
    return parse_scenario(
        {
            'name': 'fault',
            'start_time': 0.1,
            'observe': observe,
            'moves': [{'by': 0.01, 'hold': 0.3}],
            'faults': [{'at': at, 'fault': 'air_pressure_loss'}],
        }
    )


def test_a_servo_fault_after_the_injection_ends_the_scenario_after_observe():
    """The servo faults (step 600) after the injected fault (step 476): no error, the
    interrupted move has no metrics, the records go on for observe (0.1 s, 238 steps)."""
    runner = ScenarioRunner(fault_scenario(), PERIOD, use_truth=False)
    assert runner.faults == [PlannedFault(FAULTS['air_pressure_loss'], True, 476)]
    runner.on_servo_record(servo_record(0))
    for step in range(1, 238):
        runner.on_servo_record(servo_record(step))
    for step in range(238, 600):
        runner.on_servo_record(servo_record(step, 1, MOVING))
    for step in range(600, 838):
        assert runner.on_servo_record(servo_record(step, 1, FAULT)) == []
        assert not runner.finished
    runner.on_servo_record(servo_record(838, 1, FAULT))
    assert runner.finished
    result = runner.result()
    assert result.ok and result.moves == []
    assert result.servo_fault_step == 600 and result.last_step == 838
    assert result.as_dict()['servo_fault_step'] == 600


def test_a_servo_fault_before_the_injection_still_fails():
    """A servo fault before any injected fault is an error, as without faults."""
    runner = ScenarioRunner(fault_scenario(at=0.3), PERIOD, use_truth=False)
    for step in range(300):
        runner.on_servo_record(servo_record(step))
    runner.on_servo_record(servo_record(300, 0, FAULT))
    assert runner.finished and not runner.result().ok
    assert 'fault at step 300' in runner.result().errors[0]
    assert runner.result().servo_fault_step is None


def test_a_move_evaluated_before_the_fault_keeps_its_metrics():
    """The fault comes in the second move: the first, evaluated before, keeps its metrics."""
    scenario = parse_scenario(
        {
            'start_time': 0.05,
            'observe': 0.05,
            'moves': [{'by': 0.01, 'hold': 0.05}, {'by': 0.01, 'hold': 0.05}],
            'faults': [{'at': 0.2, 'fault': 'encoder_signal_lost'}],
        }
    )
    runner = ScenarioRunner(scenario, PERIOD, use_truth=False)
    for step in range(119):
        runner.on_servo_record(servo_record(step))
    sent = feed_move(runner, 119, 10, 1, 0.2, 0.21, 247, after=[])
    assert [c.move_id for c in sent[129]] == [2] and runner.result().moves[0].move_id == 1
    for step in range(248, 500):
        runner.on_servo_record(servo_record(step, 2, MOVING if step < 480 else FAULT, 0.21))
    assert runner.result().servo_fault_step == 480
    assert [m.move_id for m in runner.result().moves] == [1]


def test_a_command_refused_for_an_injected_fault_is_no_error_once_the_fault_shows():
    """The next move's command was in flight when the injected fault came: the servo
    refuses it (REASON_FAULT_ACTIVE); the fault records then end the scenario normally.
    Without a fault in the records the refusal is an error."""
    for fault_seen in (True, False):
        runner = ScenarioRunner(fault_scenario(), PERIOD, use_truth=False)
        for step in range(500):
            runner.on_servo_record(
                servo_record(step, 1 if step >= 238 else 0, MOVING if step >= 238 else STANDSTILL)
            )
        runner.on_command_rejected(
            2, 'servo in fault (ENCODER); send STOP to clear it', Reason.FAULT_ACTIVE
        )
        assert not runner.finished
        if fault_seen:
            for step in range(500, 739):
                runner.on_servo_record(servo_record(step, 1, FAULT))
            assert runner.finished and runner.result().ok
        else:
            assert 'move 2 rejected' in runner.result().errors[0]


def test_other_refusals_still_fail_a_fault_scenario():
    """A refusal for another reason fails the scenario at once, faults or not."""
    runner = ScenarioRunner(fault_scenario(), PERIOD, use_truth=False)
    runner.on_servo_record(servo_record(0))
    runner.on_command_rejected(1, 'target outside travel', 3)
    assert runner.finished and 'target outside travel' in runner.result().errors[0]


def test_a_servo_fault_after_the_final_step_does_not_move_the_end():
    """Servo records run ahead of the truth; a fault record past the final step (the
    scenario is over once the truth catches up) is not observed."""
    scenario = parse_scenario(
        {
            'start_time': 0.05,
            'moves': [{'by': 0.01, 'hold': 0.05}],
            'faults': [{'at': 0.5, 'fault': 'encoder_signal_lost'}],
        }
    )
    runner = ScenarioRunner(scenario, PERIOD, use_truth=True)
    for step in range(119):
        runner.on_servo_record(servo_record(step))
    feed_move(runner, 119, 10, 1, 0.2, 0.21, 247, after=[])
    runner.on_servo_record(servo_record(248, 1, FAULT, 0.21))
    for step in range(249):
        runner.on_truth_record(truth_record(step))
    result = runner.result()
    assert runner.finished and result.ok and result.servo_fault_step is None
    assert result.last_step == 247 and [m.move_id for m in result.moves] == [1]


def test_only_clearing_faults_leaves_a_servo_fault_an_error():
    """A fault list that only clears injects nothing: a servo fault still fails."""
    scenario = parse_scenario(
        {'moves': [GOOD], 'faults': [{'at': 0.2, 'fault': 'encoder_frozen', 'inject': False}]}
    )
    runner = ScenarioRunner(scenario, PERIOD, use_truth=False)
    for step in range(500):
        runner.on_servo_record(servo_record(step))
    runner.on_servo_record(servo_record(500, 0, FAULT))
    assert runner.finished and not runner.result().ok


def test_a_late_start_shifts_the_faults_with_the_first_move():
    """Wall clock, first record at step 300: the first move starts at 300 + lead instead
    of 238, and the fault (planned at 476) moves by the same 181 steps."""
    runner = ScenarioRunner(fault_scenario(), PERIOD, use_truth=False, wall_clock=True)
    (command,) = runner.on_servo_record(servo_record(300))
    assert command.start_step == 300 + runner.lead_steps
    assert runner.faults == [
        PlannedFault(FAULTS['air_pressure_loss'], True, 476 + command.start_step - 238)
    ]


@pytest.mark.parametrize(
    'faults, words',
    [
        ('air', ['faults', 'list']),
        ([{'at': 0.2, 'fault': 'vacuum_loss'}], ['fault 1', 'air_pressure_loss']),
        ([{'at': 0.05, 'fault': 'encoder_frozen'}], ['fault 1', 'at', '0.1']),
        ([{'at': 0.2, 'fault': 'encoder_frozen', 'inject': 'yes'}], ['inject']),
        ([{'at': 0.2, 'fault': 'encoder_frozen', 'when': 1}], ['fault 1', 'mapping']),
    ],
    ids=['not_a_list', 'unknown_fault', 'too_early', 'inject_not_bool', 'unknown_key'],
)
def test_parse_scenario_rejects_bad_faults(faults, words):
    """Each invalid fault entry is rejected with a message naming it and the problem."""
    with pytest.raises(ScenarioError) as caught:
        parse_scenario({'moves': [GOOD], 'faults': faults}, 'bad')
    for word in words:
        assert word in str(caught.value)


def test_parse_scenario_reads_faults_and_observe():
    """faults and observe as given; a clear is inject: false."""
    scenario = parse_scenario(
        {
            'moves': [GOOD],
            'observe': 0.4,
            'faults': [
                {'at': 0.3, 'fault': 'air_pressure_loss'},
                {'at': 0.9, 'fault': 'air_pressure_loss', 'inject': False},
            ],
        }
    )
    assert scenario.faults == (
        ScenarioFault(0.3, 'air_pressure_loss'),
        ScenarioFault(0.9, 'air_pressure_loss', False),
    )
    assert scenario.observe == 0.4


def test_parse_scenario_rejects_unknown_top_level_keys():
    """A misspelt top-level key (e.g. fault for faults) is an error, not ignored."""
    with pytest.raises(ScenarioError, match='fault'):
        parse_scenario({'moves': [GOOD], 'fault': []})


def test_servo_digest_depends_on_every_packed_field():
    """Same records give the same digest; a change in one packed field changes it."""

    def digest(change=None):
        runner = ScenarioRunner(two_move_scenario(), PERIOD, use_truth=False)
        for step in range(20):
            extra = dict(change) if change and step == 10 else {}
            runner.on_servo_record(servo_record(step, **extra))
        return runner.result().servo_digest

    reference = digest()
    assert digest() == reference
    assert digest({'current_feedback': 1e-9}) != reference
    assert digest({'reference_jerk': -1.0}) != reference


# --- parse_scenario ----------------------------------------------------------------------


def test_parse_scenario_defaults():
    """A minimal scenario gets the defaults."""
    scenario = parse_scenario({'moves': [{'by': 0.1, 'hold': 0.3}]}, 'mine')
    assert scenario.name == 'mine' and scenario.start_time == 0.1
    assert scenario.moves == (ScenarioMove(hold=0.3, by=0.1),)
    assert scenario.moves[0].profile == 'point_to_point'


def test_installed_default_scenario_loads():
    """The installed default scenario: +0.1 m, -0.1 m, +1 mm."""
    scenario = load_scenario(scenario_file('default'))
    assert scenario.name == 'default'
    assert [m.by for m in scenario.moves] == [0.1, -0.1, 0.001]


@pytest.mark.parametrize('document', [{}, {'moves': []}, {'moves': 'by 0.1'}, []])
def test_parse_scenario_rejects_empty_moves(document):
    """A scenario needs a non-empty list of moves."""
    with pytest.raises(ScenarioError, match='moves'):
        parse_scenario(document, 'bad')


GOOD = {'by': 0.1, 'hold': 0.3}


@pytest.mark.parametrize(
    'entry, words',
    [
        ({'by': 0.1, 'target': 0.3, 'hold': 0.3}, ['target', 'by']),
        ({'hold': 0.3}, ['target', 'by']),
        ({'by': 0.1, 'hold': 0.049}, ['hold', '0.05']),
        ({'by': 0.1}, ['hold']),
        ({'by': 0.1, 'hold': 0.3, 'speed': 1.0}, ['unknown', 'speed']),
        ({'by': 'far', 'hold': 0.3}, ['by', 'far']),
        ({'by': 0.1, 'hold': '0.3'}, ['hold']),
        ({'by': True, 'hold': 0.3}, ['by']),
        ({'by': 0.1, 'hold': 0.3, 'max_velocity': math.nan}, ['max_velocity']),
        ({'by': 0.1, 'hold': 0.3, 'profile': 'trapezoid'}, ['profile']),
        ('by 0.1', ['mapping']),
    ],
    ids=[
        'both',
        'neither',
        'short_hold',
        'no_hold',
        'unknown_key',
        'string',
        'string_hold',
        'bool',
        'nan',
        'profile',
        'not_mapping',
    ],
)
def test_parse_scenario_rejects_bad_move(entry, words):
    """Each invalid move is rejected with a message naming the move and the problem."""
    with pytest.raises(ScenarioError) as caught:
        parse_scenario({'moves': [GOOD, GOOD, entry]}, 'bad')
    message = str(caught.value)
    assert 'move 3' in message
    for word in words:
        assert word in message


def test_parse_scenario_rejects_early_start():
    """start_time below the 0.05 s lead is rejected."""
    with pytest.raises(ScenarioError, match='start_time'):
        parse_scenario({'start_time': 0.01, 'moves': [GOOD]})


def test_parse_scenario_rejects_unhashable_profile():
    """A list given as profile is a ScenarioError naming the move."""
    with pytest.raises(ScenarioError, match='move 1'):
        parse_scenario({'moves': [{'by': 0.1, 'hold': 0.3, 'profile': ['point_to_point']}]})
