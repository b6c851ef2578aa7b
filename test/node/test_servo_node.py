"""The servo node in a private context, driven by a test node over real DDS."""

from __future__ import annotations

import math
import subprocess

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure
from ywagon_msgs.msg import (
    CommandHorizon,
    CurrentReference,
    EncoderSample,
    MoveCommand,
    ServoState,
    ServoStateBatch,
    ServoStatus,
)

from ros_support import (
    INSTALL,
    assert_batches_match,
    node_environment,
    private_context,
    spin_until,
)
from tpsys_host.orchestrator import domain_lease
from ywagon_common.parameters import ParameterError
from ywagon_common.ros_io import (
    BATCH_QOS,
    COMMAND_QOS,
    LOG_QOS,
    STATUS_QOS,
    control_qos,
    time_from_ns,
)
from ywagon_servo.servo_node import ServoNode

EPOCH_NS = 1_000_000_000
PERIOD_NS = 420_000


class Driver:
    """Plays the plant: publishes /clock and encoder samples, collects the servo's output."""

    def __init__(self, context) -> None:
        self.node = rclpy.create_node('driver', namespace='ywagon', context=context)
        qos = control_qos('best_effort')
        self.clock_pub = self.node.create_publisher(Clock, '/clock', 10)
        self.encoder_pub = self.node.create_publisher(EncoderSample, 'encoder', qos)
        self.command_pub = self.node.create_publisher(MoveCommand, 'move_command', COMMAND_QOS)
        self.references: list[CurrentReference] = []
        self.states: list[ServoState] = []
        self.statuses: list[ServoStatus] = []
        self.node.create_subscription(
            CurrentReference, 'current_reference', self.references.append, qos
        )
        self.node.create_subscription(ServoState, 'servo_state', self.states.append, LOG_QOS)
        self.batches: list[ServoStateBatch] = []
        self.node.create_subscription(
            ServoStateBatch, 'servo_state_batch', self.batches.append, BATCH_QOS
        )
        self.node.create_subscription(
            ServoStatus, 'servo_status', self.statuses.append, STATUS_QOS
        )

    def sample(self, step: int, ticks: int, delay_ns: int = 0) -> None:
        """Publish the clock of step, then its encoder sample (stamped delay_ns late)."""
        stamp = time_from_ns(EPOCH_NS + step * PERIOD_NS + delay_ns)
        self.clock_pub.publish(Clock(clock=stamp))
        # the amplifier ready and following: its monitor reads the last answer's current
        last = self.references[-1] if self.references else None
        msg = EncoderSample(
            step=step,
            ticks=ticks,
            amplifier_ready=True,
            current_monitor=last.current if last else 0.0,
            applied_step=last.step if last else -1,
        )
        msg.header.stamp = stamp
        self.encoder_pub.publish(msg)


@pytest.fixture
def graph():
    """A servo node (sim clock) and a driver node in one private context."""
    with private_context() as (context, _domain):
        servo, driver, executor = _servo_graph(context)
        try:
            yield servo, driver, executor
        finally:
            executor.shutdown()
            servo.destroy_node()
            driver.node.destroy_node()


def run_step(executor, driver, step: int, ticks: int, delay_ns: int = 0) -> CurrentReference:
    """Send one sample (resending while DDS matches) and wait for the servo's answer."""
    count = len(driver.references)
    for _ in range(50):
        driver.sample(step, ticks, delay_ns)
        if spin_until(executor, lambda: len(driver.references) > count, timeout=0.2):
            break
    assert len(driver.references) > count, f'no answer to step {step}'
    return driver.references[-1]


def test_each_sample_is_answered_with_its_step(graph):
    """The control step of sample k answers with step k and the sample's stamp."""
    _servo, driver, executor = graph
    first = run_step(executor, driver, 0, 400_000)
    assert first.step == 0 and first.amplifier_enable
    second = run_step(executor, driver, 1, 400_000)
    assert second.step == 1
    assert second.header.stamp.nanosec == (EPOCH_NS + PERIOD_NS) % 1_000_000_000
    assert spin_until(executor, lambda: len(driver.states) >= 2)
    assert [s.step for s in driver.states[:2]] == [0, 1]
    assert driver.states[0].measured_position == pytest.approx(0.2, abs=1e-12)


def test_a_resent_sample_is_answered_again_without_recomputing(graph):
    """A duplicate of an answered sample gets the same reference; the state is not logged twice."""
    _servo, driver, executor = graph
    run_step(executor, driver, 0, 400_000)
    answer = run_step(executor, driver, 1, 400_010)  # 5 um off: a non-zero current
    assert answer.current != 0.0
    assert spin_until(executor, lambda: driver.states and driver.states[-1].step == 1)
    states_before = len(driver.states)
    repeated = run_step(executor, driver, 1, 400_010)
    assert (repeated.step, repeated.current) == (answer.step, answer.current)
    spin_until(executor, lambda: False, timeout=0.2)
    assert len(driver.states) == states_before


def test_rejected_command_says_why_on_the_status_topic(graph):
    """A NaN target is rejected with REASON_NOT_FINITE and a message; nothing changes."""
    _servo, driver, executor = graph
    run_step(executor, driver, 0, 400_000)
    driver.command_pub.publish(MoveCommand(move_id=7, target_position=math.nan))
    assert spin_until(executor, lambda: any(s.command_move_id == 7 for s in driver.statuses))
    status = next(s for s in driver.statuses if s.command_move_id == 7)
    assert status.command_result == ServoStatus.COMMAND_REJECTED
    assert status.command_reason == ServoStatus.REASON_NOT_FINITE
    assert 'NaN' in status.command_message
    assert status.state == ServoStatus.STATE_STANDSTILL


def test_command_before_the_first_sample_is_rejected_as_not_ready(graph):
    """Before any encoder sample the servo cannot schedule a move and says so."""
    _servo, driver, executor = graph
    assert spin_until(executor, lambda: driver.command_pub.get_subscription_count() > 0)
    driver.command_pub.publish(MoveCommand(move_id=3, target_position=0.3))
    assert spin_until(executor, lambda: any(s.command_move_id == 3 for s in driver.statuses))
    status = next(s for s in driver.statuses if s.command_move_id == 3)
    assert status.command_reason == ServoStatus.REASON_NOT_READY


def test_run_time_parameter_changes_are_validated(graph):
    """Writable parameters change the snapshot; bad values and read-only ones are refused."""
    servo, _driver, _executor = graph
    bad = servo.set_parameters([Parameter('friction_coulomb_positive', value=-1.0)])[0]
    assert not bad.successful and 'friction_coulomb_positive' in bad.reason
    read_only = servo.set_parameters([Parameter('mass', value=35.0)])[0]
    assert not read_only.successful
    good = servo.set_parameters([Parameter('feedforward_friction', value=False)])[0]
    assert good.successful
    assert servo._core.config.feedforward_friction is False


def test_cogging_feedforward_is_tuned_at_run_time(graph):
    """The cogging belief is writable (the thesis tuned it on the rig); a change that
    leaves the amplitudes, harmonics and phases of unequal length is refused."""
    servo, _driver, _executor = graph
    result = servo.set_parameters_atomically(
        [
            Parameter('feedforward_cogging', value=True),
            Parameter('cogging_amplitudes', value=[2.5, 3.5]),
        ]
    )
    assert result.successful, result.reason
    assert servo._core.describe()['feedforward.cogging_amplitudes'] == [2.5, 3.5]
    bad = servo.set_parameters([Parameter('cogging_amplitudes', value=[1.0, 2.0, 3.0])])[0]
    assert not bad.successful and 'cogging_phases' in bad.reason
    read_only = servo.set_parameters([Parameter('cogging_table_size', value=64)])[0]
    assert not read_only.successful


def test_unstable_poles_fail_at_declaration_with_name_value_and_range():
    """A positive pole is outside the declared range: the error names all three."""
    with private_context() as (context, _domain):
        with pytest.raises(ParameterError) as error:
            ServoNode(
                context=context,
                parameter_overrides=[Parameter('controller_poles_hz', value=[70.0, -50.0, -40.0])],
            )
    text = str(error.value)
    assert 'controller_poles_hz' in text and '70.0' in text and '-0.01] Hz' in text


def test_out_of_range_scalar_fails_at_declaration():
    """A negative mass is refused by the descriptor's range, naming the parameter."""
    with private_context() as (context, _domain):
        with pytest.raises(InvalidParameterValueException) as error:
            ServoNode(context=context, parameter_overrides=[Parameter('mass', value=-1.0)])
    assert 'mass' in str(error.value) and '-1.0' in str(error.value)


def _servo_graph(context, **overrides):
    """A servo node with parameter overrides and a driver, matched; (servo, driver, executor)."""
    servo = ServoNode(
        context=context,
        parameter_overrides=[Parameter(name, value=value) for name, value in overrides.items()],
    )
    driver = Driver(context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(servo)
    executor.add_node(driver.node)
    assert spin_until(
        executor,
        lambda: driver.encoder_pub.get_subscription_count() > 0
        and servo.count_subscribers('/clock') > 0
        and driver.node.count_publishers('current_reference') > 0,
    )
    return servo, driver, executor


def test_an_air_supply_below_its_limit_latches_the_fault_and_keeps_the_output_on():
    """An air_pressure reading (sensor_msgs/FluidPressure) below air_pressure_min, stamped
    at step 2's instant: the first step after it (3) latches FAULT_AIR_PRESSURE with a
    message saying why, whenever the reading arrived; the servo keeps driving (it holds
    the wagon) and refuses moves."""
    with private_context() as (context, _domain):
        servo, driver, executor = _servo_graph(context, air_pressure_min=6.0e5)
        pressure_pub = driver.node.create_publisher(FluidPressure, 'air_pressure', STATUS_QOS)
        try:
            assert run_step(executor, driver, 0, 400_000).amplifier_enable
            assert spin_until(executor, lambda: pressure_pub.get_subscription_count() > 0)
            low = FluidPressure(fluid_pressure=5.9e5)
            low.header.stamp = time_from_ns(EPOCH_NS + 2 * PERIOD_NS)
            pressure_pub.publish(low)
            answers = [run_step(executor, driver, step, 400_000) for step in range(1, 8)]
            assert all(answer.amplifier_enable for answer in answers)
            assert spin_until(
                executor,
                lambda: any(s.fault == ServoStatus.FAULT_AIR_PRESSURE for s in driver.statuses),
            )
            status = next(s for s in driver.statuses if s.fault == ServoStatus.FAULT_AIR_PRESSURE)
            assert status.state == ServoStatus.STATE_FAULT and status.step == 3
            assert 'air_pressure_min' in status.fault_message
            driver.command_pub.publish(MoveCommand(move_id=6, target_position=0.25))
            assert spin_until(
                executor, lambda: any(s.command_move_id == 6 for s in driver.statuses)
            )
            answered = next(s for s in driver.statuses if s.command_move_id == 6)
            assert answered.command_reason == ServoStatus.REASON_FAULT_ACTIVE
        finally:
            executor.shutdown()
            servo.destroy_node()
            driver.node.destroy_node()


def test_in_wall_mode_air_readings_age_in_control_steps_not_in_stamps():
    """Wall mode: a reading counts from the step after its arrival and is stale once it is
    older than air_pressure_timeout in control steps.  The plant stalls 0.4 s (forty
    timeouts) after step 0: by the stamps the reading would be stale at step 1, but the
    rig's time paused with the plant.  It is stale at the step by which the timeout's
    worth of steps (10 ms: 23.8 periods) has passed since its arrival before step 0: 23."""
    with private_context() as (context, _domain):
        servo = ServoNode(
            context=context,
            parameter_overrides=[
                Parameter('clock_mode', value='wall'),
                Parameter('air_pressure_min', value=6.0e5),
                Parameter('air_pressure_timeout', value=0.01),
            ],
        )
        driver = Driver(context)
        pressure_pub = driver.node.create_publisher(FluidPressure, 'air_pressure', STATUS_QOS)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(servo)
        executor.add_node(driver.node)
        try:
            assert spin_until(
                executor,
                lambda: driver.encoder_pub.get_subscription_count() > 0
                and pressure_pub.get_subscription_count() > 0
                and driver.node.count_publishers('current_reference') > 0,
            )
            good = FluidPressure(fluid_pressure=7.0e5)
            good.header.stamp = time_from_ns(EPOCH_NS)
            for _ in range(50):  # best effort: a reading sent before the match is lost
                pressure_pub.publish(good)
                if spin_until(executor, lambda: servo._air_pressure.newest == 7.0e5, timeout=0.2):
                    break
            assert servo._air_pressure.newest == 7.0e5
            run_step(executor, driver, 0, 0)
            for step in range(1, 26):
                run_step(executor, driver, step, 0, delay_ns=400_000_000)
            assert spin_until(
                executor,
                lambda: any(s.fault == ServoStatus.FAULT_AIR_PRESSURE for s in driver.statuses),
            )
            status = next(s for s in driver.statuses if s.fault == ServoStatus.FAULT_AIR_PRESSURE)
            assert status.step == 23 and 'readings stopped' in status.fault_message
        finally:
            executor.shutdown()
            servo.destroy_node()
            driver.node.destroy_node()


def test_every_servo_state_field_is_filled():
    """With the dual observer and cogging feedforward, a move fills every ServoState term:
    disturbance estimate, cogging current, feedback, compute time."""
    with private_context() as (context, _domain):
        servo, driver, executor = _servo_graph(
            context,
            velocity_estimator='dual_observer',
            feedforward_cogging=True,
            log_batch_size=10,
        )
        try:
            run_step(executor, driver, 0, 400_000)
            driver.command_pub.publish(MoveCommand(move_id=4, target_position=0.2005))
            assert spin_until(
                executor, lambda: any(s.command_move_id == 4 for s in driver.statuses)
            )
            ticks = 400_000
            for step in range(1, 60):
                reference = run_step(executor, driver, step, ticks)
                ticks += round(reference.current * 2)  # a crude plant: the wagon moves
            assert spin_until(executor, lambda: driver.states and driver.states[-1].step == 59)
            moving = [s for s in driver.states if s.move_id == 4]
            assert moving
            for name in (
                'reference_velocity',
                'reference_acceleration',
                'reference_jerk',
                'estimated_velocity',
                'estimated_disturbance',
                'position_error',
                'velocity_error',
                'integral_error',
                'current_feedforward_acceleration',
                'current_feedforward_friction',
                'current_feedforward_cogging',
                'current_feedback',
                'current_command',
                'compute_time',
            ):
                assert any(getattr(s, name) != 0.0 for s in moving), name
                assert all(math.isfinite(getattr(s, name)) for s in moving), name
            # servo_state_batch: the same records, up to 10 a message (the flush timer
            # publishes the batches that are not full, the last one among them).
            assert spin_until(
                executor, lambda: driver.batches and driver.batches[-1].step[-1] == 59
            )
            sizes = [len(b.step) for b in driver.batches]
            assert sum(sizes) == 60 and max(sizes) == 10
            assert_batches_match(driver.batches, driver.states, range(60))
        finally:
            executor.shutdown()
            servo.destroy_node()
            driver.node.destroy_node()


def test_diagnostics_report_cycle_statistics_configuration_and_faults():
    """/diagnostics carries compute-time statistics, overruns, the estimator with its
    design values, the feedforward switches, poles, gains and the fault record."""
    with private_context() as (context, _domain):
        servo, driver, executor = _servo_graph(
            context, diagnostics_period=0.1, velocity_estimator='integral_observer'
        )
        reports = []
        driver.node.create_subscription(DiagnosticArray, '/diagnostics', reports.append, 10)
        try:
            for step in range(20):
                run_step(executor, driver, step, 400_000)
            assert spin_until(
                executor, lambda: any(int(_value(r, 'cycles') or 0) >= 20 for r in reports)
            )
            report = next(r for r in reports if int(_value(r, 'cycles') or 0) >= 20)
            status = report.status[0]
            assert status.level == DiagnosticStatus.OK, status.message
            assert float(_value(report, 'compute_time_mean_us')) > 0.0
            assert float(_value(report, 'compute_time_max_us')) >= float(
                _value(report, 'compute_time_mean_us')
            )
            assert _value(report, 'compute_overruns') is not None
            assert _value(report, 'estimator') == 'integral_observer'
            assert _value(report, 'estimator.integral_observer_gains') is not None
            assert _value(report, 'estimator.observer_poles_hz') == '[-100.0, -100.0]'
            assert _value(report, 'controller_poles_hz') == '[-70.0, -50.0, -40.0]'
            gains = [float(g) for g in _value(report, 'gains').strip('[]').split(',')]
            assert gains == pytest.approx(list(servo._core.gains))
            assert _value(report, 'feedforward.acceleration') == 'True'
            assert _value(report, 'feedforward.cogging') == 'False'
            assert _value(report, 'fault') == 'none'
            assert _value(report, 'faults_since_start') == '0'
            assert _value(report, 'air_pressure_min') == '0.0'
            assert _value(report, 'air_pressure') == 'none'  # no reading (a ball rig)
        finally:
            executor.shutdown()
            servo.destroy_node()
            driver.node.destroy_node()


def _value(report, key):
    """The value of key in the first status of a DiagnosticArray, or None."""
    return next((kv.value for kv in report.status[0].values if kv.key == key), None)


def test_an_unstable_estimator_fails_at_start_up_naming_the_parameter():
    """A design the control_design/estimator code rejects (ValueError) is a ParameterError
    of the node naming the parameter, not a traceback from the first control step."""
    with private_context() as (context, _domain):
        with pytest.raises(ParameterError) as error:
            ServoNode(
                context=context,
                parameter_overrides=[
                    Parameter('velocity_estimator', value='dual_observer'),
                    Parameter('disturbance_observer_cutoff', value=400.0),
                ],
            )
    text = str(error.value)
    assert "'disturbance_observer_cutoff' = 400.0" in text and 'unstable' in text


def test_a_pole_placement_failure_names_controller_poles_hz(monkeypatch):
    """A ValueError raised by control_design during start-up names controller_poles_hz."""
    from ywagon_servo import servo_core

    def unreachable(*_args):
        raise ValueError('the model is not reachable: its poles cannot be placed')

    monkeypatch.setattr(servo_core, 'state_feedback_gains', unreachable)
    with private_context() as (context, _domain):
        with pytest.raises(ParameterError, match="'controller_poles_hz'.*not reachable"):
            ServoNode(context=context)


@pytest.mark.graph
def test_the_servo_executable_exits_2_with_one_line_naming_the_parameter():
    """`servo` with an unstable integral-observer gain: exit code 2, one FATAL line."""
    executable = INSTALL / 'ywagon_servo' / 'lib' / 'ywagon_servo' / 'servo'
    with domain_lease(None) as domain:
        completed = subprocess.run(
            [
                str(executable),
                '--ros-args',
                '-p',
                'velocity_estimator:=integral_observer',
                '-p',
                'integral_observer_gains:=[1.0, 100.0]',
            ],
            env=node_environment(domain),
            capture_output=True,
            text=True,
            timeout=60,
        )
    assert completed.returncode == 2, completed.stderr
    fatal = [line for line in completed.stderr.splitlines() if line.startswith('[FATAL]')]
    assert len(fatal) == 1
    assert "parameter 'integral_observer_gains' = [1.0, 100.0]" in fatal[0]
    assert 'unstable' in fatal[0] and 'Traceback' not in completed.stderr


def test_a_missed_timer_tick_does_not_stall_the_lockstep(graph):
    """If ROS time passed a sample without a timer tick, the sample's arrival steps it."""
    servo, driver, executor = graph
    run_step(executor, driver, 0, 400_000)
    stamp = EPOCH_NS + PERIOD_NS
    driver.clock_pub.publish(Clock(clock=time_from_ns(stamp)))
    assert spin_until(executor, lambda: servo.get_clock().now().nanoseconds >= stamp)
    servo._tick_ns = 0  # as if the EventsExecutor had lost the timer's wake-up
    answer = run_step(executor, driver, 1, 400_000)
    assert answer.step == 1


def test_with_wait_for_host_a_step_waits_for_the_horizon_and_the_promised_commands():
    """wait_for_host: no answer beyond the host's last_step, nor while a command it says it
    sent is missing; each answer comes once the horizon covers the step."""
    with private_context() as (context, _domain):
        servo, driver, executor = _servo_graph(context, wait_for_host=True)
        horizon_pub = driver.node.create_publisher(CommandHorizon, 'command_horizon', STATUS_QOS)
        try:
            assert spin_until(executor, lambda: horizon_pub.get_subscription_count() > 0)
            for _ in range(5):  # no horizon yet: sample 0 is not answered
                driver.sample(0, 400_000)
                spin_until(executor, lambda: False, timeout=0.05)
            assert not driver.references
            horizon_pub.publish(CommandHorizon(last_step=1, commands_sent=0))
            assert run_step(executor, driver, 0, 400_000).step == 0
            assert run_step(executor, driver, 1, 400_000).step == 1
            for _ in range(5):  # step 2 is beyond last_step
                driver.sample(2, 400_000)
                spin_until(executor, lambda: False, timeout=0.05)
            assert [r.step for r in driver.references] == [0, 1]
            # The horizon covers step 2 but promises a command that has not come yet.
            horizon_pub.publish(CommandHorizon(last_step=10, commands_sent=1))
            spin_until(executor, lambda: False, timeout=0.2)
            assert [r.step for r in driver.references] == [0, 1]
            start = time_from_ns(EPOCH_NS + 5 * PERIOD_NS)
            driver.command_pub.publish(
                MoveCommand(move_id=7, target_position=0.2005, start_time=start)
            )
            assert spin_until(
                executor, lambda: driver.references and driver.references[-1].step == 2
            )
            for step in range(3, 7):
                run_step(executor, driver, step, 400_000)
            assert spin_until(executor, lambda: driver.states and driver.states[-1].step == 6)
            move_of_step = {s.step: s.move_id for s in driver.states}
            assert (move_of_step[4], move_of_step[5]) == (0, 7)  # on time, at its start step
        finally:
            executor.shutdown()
            servo.destroy_node()
            driver.node.destroy_node()
