"""ROS node of the central computer (TPSys): runs a scenario and evaluates it.

Topics (relative, under the node's namespace, default /ywagon):
  pub move_command  (ywagon_msgs/MoveCommand)   one per move, with its start time
  pub fault_command (ywagon_msgs/FaultCommand)  the scenario's faults, each with its start
                    time, sent once the plant subscribes and a servo record has come
                    (in sim mode command_horizon holds the servo until then)
  pub command_horizon (ywagon_msgs/CommandHorizon)  after each batch: the steps the servo
                    may run (a servo with wait_for_host waits for it in sim mode)
  sub servo_state_batch  (ywagon_msgs/ServoStateBatch)  the servo's per-cycle log
  sub plant_truth_batch  (ywagon_msgs/PlantTruthBatch)  the rig's truth (use_truth)
  sub servo_status  (ywagon_msgs/ServoStatus)   command answers
  sub /diagnostics  (diagnostic_msgs/DiagnosticArray)  the last report of each node

The two per-cycle logs come in batch messages (log_batch_size records each: one
delivery per batch instead of one per period on the loop's critical path), taken every
POLL_PERIOD (no callback per message: see PolledSubscription).  All sequencing is done
by ScenarioRunner on step indices; a batch delays a command by its span plus up to
POLL_PERIOD of wall time, less than the lead a scenario gives every move
(scenario.MINIMUM_LEAD).  In sim mode command_horizon makes that a guarantee: the servo
waits for a host that falls further behind.  When the scenario ends the node writes the
results JSON (results_file: metrics, signal digests, loop timing and the
nodes' last diagnostics), logs the metrics table and exits: 0 when every move was
executed and evaluated, 1 otherwise.
"""

from __future__ import annotations

import json
import os

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.task import Future
from ywagon_msgs.msg import (
    CommandHorizon,
    FaultCommand,
    MoveCommand,
    PlantTruthBatch,
    ServoStateBatch,
    ServoStatus,
)

from ywagon_common.cdr import CdrColumns
from ywagon_common.loop_config import CLOCK_MODES
from ywagon_common.parameters import parameter, parameter_config
from ywagon_common.ros_io import (
    BATCH_QOS,
    COMMAND_QOS,
    STATUS_QOS,
    PolledSubscription,
    time_from_ns,
)
from ywagon_common.ros_runtime import (
    EXIT_FAILURE,
    EXIT_OK,
    declare_config,
    run_node,
    scheduling,
)
from ywagon_common.timebase import NANOSECONDS_PER_SECOND, seconds_to_ns
from tpsys_host.metrics import format_table
from tpsys_host.rigs import DEFAULT_SCENARIO, scenario_file
from tpsys_host.scenario import ScenarioRunner, load_scenario, servo_fault_line
from ywagon_servo.servo_core import command_fields
from tpsys_host.timing import LoopTiming

#: How often the host takes the queued per-cycle records (wall clock), s.
POLL_PERIOD = 0.005


@parameter_config
class HostConfig:
    """Parameters of the host node."""

    clock_mode: str = parameter(
        'sim',
        "'sim': start times follow the servo's stamps (sim time; the host does not "
        "subscribe to /clock, it works on step indices); 'wall': system time",
        choices=CLOCK_MODES,
    )
    sample_period: float = parameter(
        420e-6,
        'servo sample period (to turn start steps into start times)',
        unit='s',
        minimum=50e-6,
        maximum=10e-3,
    )
    scenario: str = parameter(
        DEFAULT_SCENARIO, 'scenario name (installed with tpsys_host) or YAML file path'
    )
    results_file: str = parameter(
        '', 'write the results JSON here when the scenario ends (empty: do not write)'
    )
    use_truth: bool = parameter(
        True,
        "evaluate velocity and acceleration errors against the plant's truth (off: "
        "the servo's estimate, and no acceleration errors)",
    )
    settle_window: float = parameter(
        1e-6,
        'settled when the position stays within this of the target',
        unit='m',
        minimum=1e-9,
        maximum=1e-2,
    )
    linger: bool = parameter(
        False,
        'after the scenario, keep running until stopped (the results written), so '
        'that an orchestrator can stop the control loop before this participant leaves the '
        'graph; off: exit when done (0: ok, 1: failed)',
    )


class HostNode(Node):
    """Sends the scenario's moves and evaluates them; exits when done."""

    def __init__(self, **node_options) -> None:
        super().__init__('host', namespace='ywagon', **node_options)
        self._config: HostConfig = declare_config(self, HostConfig)
        scenario = load_scenario(scenario_file(self._config.scenario))
        self._use_truth = self._config.use_truth
        self._runner = ScenarioRunner(
            scenario,
            self._config.sample_period,
            use_truth=self._use_truth,
            wall_clock=self._config.clock_mode == 'wall',
            settle_window=self._config.settle_window,
        )
        self._period_ns = seconds_to_ns(self._config.sample_period)
        self.finished = Future()
        self._done = False
        self._timing = LoopTiming(self._config.sample_period)
        self._diagnostics: dict[str, dict[str, str]] = {}
        self._planned_ids: set[int] = set()
        self._command_pub = self.create_publisher(MoveCommand, 'move_command', COMMAND_QOS)
        self._fault_pub = self.create_publisher(FaultCommand, 'fault_command', COMMAND_QOS)
        self._faults_sent = False
        self._newest_record: tuple | None = None
        self._horizon_pub = self.create_publisher(CommandHorizon, 'command_horizon', STATUS_QOS)
        self._commands_sent = 0
        self._last_step = -1  # of the newest servo record taken
        self._publish_horizon()
        self._states = PolledSubscription(
            self, ServoStateBatch, 'servo_state_batch', BATCH_QOS, raw=True
        )
        self._state_layout = CdrColumns(ServoStateBatch)
        self._truths = (
            PolledSubscription(self, PlantTruthBatch, 'plant_truth_batch', BATCH_QOS, raw=True)
            if self._use_truth
            else None
        )
        self._truth_layout = CdrColumns(PlantTruthBatch)
        self.create_timer(
            POLL_PERIOD, self._take_records, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )
        self.create_subscription(ServoStatus, 'servo_status', self._on_status, STATUS_QOS)
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 10)
        self.get_logger().info(
            f"host ready: scenario '{scenario.name}' with "
            f'{len(scenario.moves)} moves, waiting for the servo, scheduling {scheduling()}'
        )

    def _take_records(self) -> None:
        for raw, received_ns in self._states.take_all():
            records = self._state_layout.decode_records(raw)
            self._timing.add_records(records, received_ns / NANOSECONDS_PER_SECOND)
            for record in records:
                self._on_state(record)
            if records and records[-1].step > self._last_step:
                self._last_step, self._newest_record = records[-1].step, records[-1]
                if self._faults_sent:  # else the servo waits (at most a lead past step 0)
                    self._publish_horizon()
        if not self._faults_sent and self._newest_record is not None:
            self._send_faults(self._newest_record)
            if self._faults_sent:
                self._publish_horizon()
        if self._truths is not None:
            on_truth_record = self._runner.on_truth_record
            for raw, _ in self._truths.take_all():
                for record in self._truth_layout.decode_records(raw):
                    on_truth_record(record)
        self._finish_if_done()

    def _on_state(self, record: tuple) -> None:
        """One ServoState record (attributes named as the message's fields)."""
        for command in self._runner.on_servo_record(record):
            start_ns = self._start_ns(record, command.start_step)
            if self._command_pub.get_subscription_count() == 0:
                self.get_logger().error(
                    f'move {command.move_id}: no servo subscribed to move_command, the '
                    'command is lost'
                )
            self._planned_ids.add(command.move_id)
            self._commands_sent += 1
            self._command_pub.publish(
                MoveCommand(start_time=time_from_ns(start_ns), **command_fields(command.request()))
            )

    def _start_ns(self, record: tuple, step: int) -> int:
        """Time of a later step from a record's stamp, its sample instant: sim time, or in
        wall mode the servo's system clock at that step (the batch came some ms later)."""
        return record.stamp_ns + (step - record.step) * self._period_ns

    def _send_faults(self, record: tuple) -> None:
        """The scenario's fault commands, timed from a servo record's stamp (as moves are),
        once the plant subscribes; the scenario fails if that is too late for one."""
        faults = self._runner.faults
        if faults and self._fault_pub.get_subscription_count() == 0:
            self.get_logger().warning(
                'waiting for the plant to subscribe to fault_command', throttle_duration_sec=1.0
            )
            return  # try again at the next poll
        self._faults_sent = True
        # the plant may be up to a lead past the newest record
        late = [
            fault.step for fault in faults if fault.step <= record.step + self._runner.lead_steps
        ]
        if late:
            self._runner.abort(
                f'the faults could not be sent a lead ahead of the loop: the newest record '
                f'is step {record.step}, the first fault step {late[0]} (the host saw the '
                'servo or the plant subscribed too late)'
            )
            return
        for fault in faults:
            self._fault_pub.publish(
                FaultCommand(
                    fault=fault.fault,
                    inject=fault.inject,
                    start_time=time_from_ns(self._start_ns(record, fault.step)),
                )
            )

    def _publish_horizon(self) -> None:
        """Promise: every command still to come starts after the newest record + the lead."""
        msg = CommandHorizon(
            last_step=self._last_step + self._runner.lead_steps, commands_sent=self._commands_sent
        )
        msg.header.stamp = self.get_clock().now().to_msg()
        self._horizon_pub.publish(msg)

    def _on_status(self, msg: ServoStatus) -> None:
        if (
            msg.command_result == ServoStatus.COMMAND_REJECTED
            and msg.command_move_id in self._planned_ids
        ):
            self._planned_ids.discard(msg.command_move_id)
            self._runner.on_command_rejected(
                msg.command_move_id, msg.command_message, msg.command_reason
            )
            self._finish_if_done()

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            self._diagnostics[status.name] = {v.key: v.value for v in status.values}

    def _finish_if_done(self) -> None:
        if not self._runner.finished or self._done:
            return
        result = self._runner.result()
        if self._config.results_file:
            document = result.as_dict()
            document['timing'] = self._timing.summary(
                result.first_step, result.last_step, self._config.clock_mode == 'wall'
            )
            document['diagnostics'] = self._diagnostics
            temporary = f'{self._config.results_file}.tmp'
            with open(temporary, 'w', encoding='utf-8') as stream:
                json.dump(document, stream, indent=2)
            os.replace(temporary, self._config.results_file)  # whole, or not there
        fault_line = servo_fault_line(result.servo_fault_step, self._config.sample_period)
        self.get_logger().info(
            'scenario finished\n'
            + format_table(result.moves)
            + (f'\n{fault_line}' if fault_line else '')
        )
        for error in result.errors:
            self.get_logger().error(error)
        self._done = True
        if not self._config.linger:
            self.finished.set_result(EXIT_OK if result.ok else EXIT_FAILURE)

    def destroy_node(self) -> None:
        """Release the polled subscriptions, then the node."""
        self._states.destroy()
        if self._truths is not None:
            self._truths.destroy()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run tpsys_host host``."""
    return run_node(HostNode, args)
