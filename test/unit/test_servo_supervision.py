"""What the servo watches and how fast it reacts (no rclpy): the faults of its inputs with
their detection latencies in sample periods, checked on the servo's records and, through
the in-process loop, on the plant's truth; the steps a wall clock can skip; the output
delay it knows about; commands it refuses."""

from __future__ import annotations

import dataclasses
import math

import pytest

from test_servo_core import DEFAULT, NO_FRICTION, move, running
from tpsys_host.rigs import load_rig, rig_file
from tpsys_host.scenario import parse_scenario
from tpsys_host.simulation import simulate
from ywagon_servo.estimators import LuenbergerObserver
from ywagon_servo.servo_core import Fault, Profile, Reason, ServoController

AIR = load_rig(rig_file('air_y'))
PERIOD = AIR.servo.sample_period
FAULT_AT = 0.25  # s: the wagon cruises at 2 m/s in the scenario below


def fault_run(fault: str, rig=AIR):
    """A 1 m move on the rig with the fault injected at FAULT_AT (at full speed)."""
    scenario = parse_scenario(
        {
            'name': fault,
            'start_time': 0.05,
            'observe': 0.1,
            'moves': [{'by': 1.0, 'hold': 0.2}],
            'faults': [{'at': FAULT_AT, 'fault': fault}],
        }
    )
    run = simulate(rig, scenario, keep_records=True)
    injected = round(FAULT_AT / PERIOD)
    return run, injected


@pytest.mark.parametrize(
    'fault, latched, latency',
    [
        ('encoder_signal_lost', Fault.ENCODER, 0),  # the sample itself says so
        ('encoder_frozen', Fault.ENCODER, 1),  # the reference moves 0.84 mm a period
        ('amplifier_disabled', Fault.AMPLIFIER, 1),  # ready line low, amplifier_fault_periods 2
    ],
)
def test_an_injected_fault_latches_its_own_fault_within_its_latency(fault, latched, latency):
    """Each input fault is named for what it is, not a following error, within its
    latency; the output is off from then on, and the plant's truth shows no current
    from the period the output delay hands it to."""
    run, injected = fault_run(fault)
    detected = run.result.servo_fault_step
    assert detected == injected + latency
    cycle = run.servo_records[detected]
    assert cycle.fault is latched and not cycle.amplifier_enable
    assert all(
        c.current_command == 0.0 and not c.amplifier_enable for c in run.servo_records[detected:]
    )
    delay = AIR.plant.output_delay_periods
    truths = run.truth_records[detected + 1 + delay :]
    assert truths and all(t.current == 0.0 for t in truths)


def test_a_frozen_counter_is_caught_before_the_following_error_limit():
    """At 2 m/s the following error reaches 2 mm in about three periods; the frozen
    counter is caught in the first (the reference ran encoder_frozen_distance)."""
    run, injected = fault_run('encoder_frozen')
    cycle = run.servo_records[run.result.servo_fault_step]
    assert cycle.fault is Fault.ENCODER
    assert abs(cycle.position_error) < AIR.servo.following_error_limit / 2


def test_a_counter_frozen_at_standstill_is_caught_when_the_current_pushes():
    """The count stops two counts off the target: the integral raises the current; once
    it has pushed harder than static friction and cogging hold for encoder_frozen_time,
    the servo latches ENCODER -- not before."""
    config = dataclasses.replace(NO_FRICTION, encoder_frozen_time=0.02)
    controller, plant = running(config, position=0.1)
    frozen = plant.ticks() + 2
    threshold = (
        1.5 * (config.static_friction + sum(config.cogging_amplitudes)) / config.force_constant
    )
    pushing, fault_step = [], None
    for k in range(1, 4000):
        cycle = controller.update(k, frozen)
        if abs(cycle.current_command) > threshold:
            pushing.append(k)
        if cycle.fault is not Fault.NONE:
            fault_step = k
            break
    assert fault_step is not None and controller.fault_message.startswith('encoder counter frozen')
    frozen_steps = math.ceil(config.encoder_frozen_time / config.sample_period)
    assert fault_step == pushing[0] + frozen_steps


def test_a_slow_move_with_a_stuck_wagon_is_no_frozen_counter():
    """A creeping move (a count every few periods) never trips the frozen check."""
    controller, plant = running(NO_FRICTION, position=0.1)
    assert controller.submit(move(0.1005, max_velocity=0.0005)).accepted
    for k in range(1, 3000):
        cycle = controller.update(k, plant.ticks())
        plant.step(cycle.current_command)
    assert cycle.fault is Fault.NONE


def test_the_current_monitor_is_held_against_the_command_that_drove_the_period():
    """The monitor may show an older command (the plant held a late answer): checked
    against the step the sample names, the servo sees no fault; a monitor that disagrees
    with that command by more than the tolerance for amplifier_fault_periods samples is
    an AMPLIFIER fault."""
    controller, plant = running(NO_FRICTION, position=0.1)
    assert controller.submit(move(0.2)).accepted
    sent = {}
    for k in range(1, 400):
        applied = max(-1, k - 3)  # two periods late, all along
        monitor = sent.get(applied, 0.0)
        cycle = controller.update(k, plant.ticks(), True, None, True, monitor, applied)
        sent[k] = cycle.current_command
        plant.step(cycle.current_command)
    assert cycle.fault is Fault.NONE
    periods = NO_FRICTION.amplifier_fault_periods
    for extra in range(periods):
        k += 1
        cycle = controller.update(k, plant.ticks(), True, None, True, sent[k - 1] + 2.0, k - 1)
        sent[k] = cycle.current_command
    assert cycle.fault is Fault.AMPLIFIER and 'current monitor' in controller.fault_message


def test_a_current_loop_lagging_fast_commands_is_no_amplifier_fault():
    """A first-order current loop (no overshoot) ends each period between its start and
    the command it follows.  Under commands that swing by some ten amperes a period (a
    read head jittering by 100 counts) it lags the newest by more than the tolerance,
    but never leaves the range of the last commands: no fault, where a check against
    the newest command alone would have latched one."""
    controller, plant = running(NO_FRICTION, position=0.1)
    decay = math.exp(-NO_FRICTION.sample_period / 400e-6)  # a 400 Hz current loop
    tolerance = NO_FRICTION.amplifier_current_tolerance
    sent, current, lag = {}, 0.0, []
    for k in range(1, 200):
        applied = k - 1  # the command of the period that just ended
        if applied in sent:
            current = sent[applied] + (current - sent[applied]) * decay
            lag.append(abs(current - sent[applied]))
        cycle = controller.update(
            k, plant.ticks() + 100 * (k % 2), True, None, True, current, max(-1, applied)
        )
        assert cycle.fault is Fault.NONE, (k, controller.fault_message)
        sent[k] = cycle.current_command
        plant.step(cycle.current_command)
    assert sum(error > tolerance for error in lag) > 100  # the old check's fault


def test_a_gap_in_the_steps_coasts_the_estimator_and_a_long_one_is_an_encoder_fault():
    """Missed samples (wall clock): the observer predicts through them with the current
    held, exactly as its model says; a gap of encoder_timeout latches ENCODER."""
    controller, plant = running(DEFAULT, position=0.1)
    observer = LuenbergerObserver(
        DEFAULT.sample_period, DEFAULT.force_constant, DEFAULT.mass, DEFAULT.observer_poles_hz
    )
    controller.update(1, plant.ticks())
    assert controller.missed_periods == 0
    cycle = controller.update(5, plant.ticks())
    assert controller.missed_periods == 3 and cycle.fault is Fault.NONE
    timeout = math.ceil(DEFAULT.encoder_timeout / DEFAULT.sample_period)
    late = controller.update(5 + timeout + 1, plant.ticks())
    assert late.fault is Fault.ENCODER and 'no encoder sample' in controller.fault_message
    # the coasting itself: x^ = Phi x^ + Gamma u, periods times
    observer.reset(0.1, 0.2)
    expected = observer.estimate(0.0)
    h, g1, g2 = (
        DEFAULT.sample_period,
        *(
            DEFAULT.force_constant / DEFAULT.mass * q
            for q in (DEFAULT.sample_period**2 / 2, DEFAULT.sample_period)
        ),
    )
    position, velocity = expected.position, expected.velocity
    for _ in range(7):
        position, velocity = position + h * velocity + g1 * 1.5, velocity + g2 * 1.5
    observer.coast(1.5, 7)
    assert observer.estimate(0.0)[:2] == pytest.approx((position, velocity), rel=1e-13)


def test_a_fused_accelerometer_without_a_reading_is_an_encoder_fault():
    """kalman_acceleration_noise: the servo needs the reading every sample; a missing one
    (NaN, what a rig without the sensor sends, or none) latches ENCODER at that sample,
    the output off.  A servo that does not fuse it ignores the NaN."""
    fusing = dataclasses.replace(
        DEFAULT,
        velocity_estimator='kalman',
        kalman_acceleration_noise=0.03,
        kalman_input_delay=DEFAULT.output_delay_periods * DEFAULT.sample_period,
    )
    for missing in (math.nan, None):
        controller = ServoController(fusing)
        assert controller.update(0, 200_000, acceleration=0.0).fault is Fault.NONE
        cycle = controller.update(1, 200_000, acceleration=missing)
        assert cycle.fault is Fault.ENCODER and not cycle.amplifier_enable
        assert 'accelerometer' in controller.fault_message
    plain = ServoController(DEFAULT)
    assert plain.update(0, 200_000, acceleration=math.nan).fault is Fault.NONE
    assert plain.update(1, 200_000, acceleration=math.nan).fault is Fault.NONE


def test_the_node_watchdog_latches_the_encoder_fault_once():
    """encoder_timeout(): below the timeout nothing; at it the fault latches once, the
    output off."""
    controller, plant = running(DEFAULT, position=0.1)
    timeout = math.ceil(DEFAULT.encoder_timeout / DEFAULT.sample_period)
    assert not controller.encoder_timeout(timeout - 1)
    assert controller.encoder_timeout(timeout)
    assert not controller.encoder_timeout(timeout + 5)  # latched already
    cycle = controller.update(2, plant.ticks())
    assert cycle.fault is Fault.ENCODER and not cycle.amplifier_enable


def test_with_one_period_of_output_delay_the_estimator_is_fed_the_current_of_its_period():
    """output_delay_periods 1: the observer advances with the command of the step before
    (the one that drives the period), not the one just computed."""
    config = dataclasses.replace(DEFAULT, output_delay_periods=1, velocity_estimator='luenberger')
    controller, plant = running(config, position=0.1)
    assert controller.submit(move(0.2)).accepted
    observer = LuenbergerObserver(
        config.sample_period, config.force_constant, config.mass, config.observer_poles_hz
    )
    cycles = []
    for k in range(1, 200):
        cycles.append(controller.update(k, plant.ticks()))
        plant.step(cycles[-1].current_command)
    # replay the observer on the records: its input at k is the model current of k-1
    observer.reset(cycles[0].estimated_position, cycles[0].estimated_velocity)
    for previous, cycle, following in zip(cycles, cycles[1:], cycles[2:]):
        model_current = (
            previous.current_command
            - previous.current_feedforward_friction
            - previous.current_feedforward_cogging
        )
        observer.advance(cycle.measured_position, model_current)
        assert observer.estimate(0.0).velocity == pytest.approx(
            following.estimated_velocity, rel=1e-12, abs=1e-15
        )


@pytest.mark.parametrize(
    'request_, reason, words',
    [
        (move(0.2, move_id=1), Reason.DUPLICATE_ID, 'move_id 1 is already'),
        (move(0.5, move_id=2, max_velocity=1e-9), Reason.INFEASIBLE, 'max_move_duration'),
        (
            move(
                0.5,
                move_id=3,
                profile=Profile.CAT_EAR,
                cruise_velocity=0.5,
                window_start=0.4,
                window_end=0.3,
            ),
            Reason.INFEASIBLE,
            'must come before',
        ),
    ],
)
def test_commands_the_servo_refuses(request_, reason, words):
    """A duplicate id of a queued move, limits that make a move last longer than
    max_move_duration, a cat-ear window given backwards: refused, with the reason."""
    controller, _ = running(DEFAULT, position=0.1)
    assert controller.submit(move(0.2, move_id=1, start_step=500)).accepted
    response = controller.submit(request_)
    assert not response.accepted and response.reason is reason
    assert words in response.message


def test_a_refused_command_changes_nothing():
    """After a refusal the queued move still runs as planned."""
    controller, plant = running(NO_FRICTION, position=0.1)
    reference = ServoController(NO_FRICTION)
    reference.update(0, plant.ticks())
    for c in (controller, reference):
        assert c.submit(move(0.11, move_id=1, start_step=5)).accepted
    assert not controller.submit(move(0.2, move_id=1)).accepted
    for k in range(1, 50):
        assert controller.update(k, 200_000) == reference.update(k, 200_000)
