"""ROS node of the CMOT controller card: a timer at the sample period (thin wrapper).

Topics (relative, under the node's namespace, default /ywagon):
  sub encoder            (ywagon_msgs/EncoderSample)     latched counter from the plant
  sub move_command       (ywagon_msgs/MoveCommand)       from the host (TPSys)
  sub command_horizon    (ywagon_msgs/CommandHorizon)    the host's promise (wait_for_host)
  sub air_pressure       (sensor_msgs/FluidPressure)     the air supply (air rigs; best
                                                         effort in wall mode): below
                                                         air_pressure_min the servo stops;
                                                         a step uses the newest reading
                                                         from before its sample instant
  pub current_reference  (ywagon_msgs/CurrentReference)  the +-10 V line, as a current
  pub servo_state        (ywagon_msgs/ServoState)        every term of every period
  pub servo_state_batch  (ywagon_msgs/ServoStateBatch)   the same records, log_batch_size
                                                         per message (for the host)
  pub servo_status       (ywagon_msgs/ServoStatus)       state, command answers, faults
  pub /diagnostics       (diagnostic_msgs/DiagnosticArray)

When a control step runs is decided by ywagon_servo.sample_clock (no rclpy), fed by
this node's callbacks:

clock_mode 'sim': the timer runs on ROS time from /clock (use_sim_time is set).  The
control step of sample k runs once the sample has arrived and ROS time has reached its
instant, whichever comes last: the sample's arrival checks ROS time, and each timer tick
(ROS time advancing) checks for a waiting sample.  (Waiting for the tick alone cost ~60 us
a period, the EventsExecutor's timer dispatch, and once in some fifty runs a lost tick
stalled the loop.)  A sample that was already answered (the plant resent it) is answered
again with the same reference.  With wait_for_host the host is part of the lockstep too:
the step of sample k also waits until the host's command_horizon covers k, so a move
command always arrives before its start step however far the host falls behind.

clock_mode 'wall': the plant's wall-clock timer is the sample clock, as the CMOT's
counter latch is, and the step a sample carries is the servo's time base: the control
step runs when a latched sample arrives (like the CMOT's latch interrupt), so that its
reference reaches the plant within the same period, and a sample that never came is a
period the core coasts over.
The servo's timer, on the system clock, supervises: a tick without a new sample counts
as a late input, and no sample for encoder_timeout latches the encoder fault and
switches the amplifier off (the watchdog of a CMOT whose counter interrupt stops).

Which air_pressure reading a step uses, and whether it is stale, is judged on the
servo's own clock.  In sim mode that is the sample instant: a reading counts from the
first step after its stamp (sim runs stay reproducible, see sampled_input).  In wall
mode it is the count of control steps: a reading counts from the step after its
arrival.  The plant, a Python process, can stall for a few hundred ms (measured: in
about one of 25 --realtime starts a publish inside Fast DDS slept 333 ms); its ticks
and readings then pause together, and wall-clock stamps would call the next reading
stale although the rig's time never passed.  Readings that stop while the steps go on
are stale on both clocks.

The per-cycle messages are taken and published serialized, with ywagon_common.cdr.  A
batch that is not full is flushed by a wall-clock timer (BATCH_FLUSH_PERIOD).
"""

from __future__ import annotations

import operator
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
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

from ywagon_common.cdr import CdrLayout
from ywagon_common.loop_config import LoopConfig
from ywagon_common.loop_statistics import LoopStatistics
from ywagon_common.ros_io import (
    BATCH_FLUSH_PERIOD,
    COMMAND_QOS_LIVE,
    LOG_QOS,
    STATUS_QOS,
    BatchPublisher,
    control_qos,
    deliver_before_exit,
    diagnostic_status,
)
from ywagon_common.ros_runtime import (
    LOOP_NICENESS,
    ConfigParameters,
    declare_config,
    run_node,
    scheduling,
)
from ywagon_common.timebase import NANOSECONDS_PER_SECOND, TimeBase, seconds_to_ns, time_to_ns
from ywagon_servo.config import ServoConfig, ServoLoopConfig
from ywagon_servo.sample_clock import Lockstep, Wait, WallSampleClock
from ywagon_servo.sampled_input import SampledInput
from ywagon_servo.servo_core import (
    CommandResponse,
    CommandResult,
    Fault,
    Reason,
    ServoController,
    ServoCycle,
    move_request,
)

#: Period of the unconditional status message (wall clock), s.
STATUS_PERIOD = 0.1


class ServoNode(Node):
    """Turns encoder samples and move commands into ServoController calls."""

    def __init__(self, **node_options) -> None:
        super().__init__('servo', namespace='ywagon', **node_options)
        self._loop: LoopConfig = declare_config(self, LoopConfig)
        self._servo_loop: ServoLoopConfig = declare_config(self, ServoLoopConfig)
        self._sim = self._loop.clock_mode == 'sim'
        self._wait_for_host = self._sim and self._servo_loop.wait_for_host
        self._lockstep = Lockstep(self._wait_for_host)
        if self._sim:
            self.set_parameters([Parameter('use_sim_time', value=True)])
        self._servo_parameters = ConfigParameters(self, ServoConfig, on_change=self._reconfigure)
        config = self._servo_parameters.config
        self._core = ServoController(config)
        self._wall = WallSampleClock()
        self._period_ns = TimeBase.from_seconds(config.sample_period).period_ns
        #: sim: the plant's time base, known from its first sample; wall: only its period
        #: counts (commands' start stamps in periods from now)
        self._timebase: TimeBase | None = None if self._sim else TimeBase(self._period_ns)
        self._stats = LoopStatistics(config.sample_period)
        self._period_s = config.sample_period
        #: Control steps whose compute time exceeded the sample period, since start.
        self._overruns = 0

        reliability = self._loop.control_reliability
        self._reference_pub = self.create_publisher(
            CurrentReference, 'current_reference', control_qos(reliability)
        )
        self._state_pub = self.create_publisher(ServoState, 'servo_state', LOG_QOS)
        self._state_batch = BatchPublisher(
            self, ServoStateBatch, 'servo_state_batch', self._loop.log_batch_size
        )
        self._status_pub = self.create_publisher(ServoStatus, 'servo_status', STATUS_QOS)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(
            EncoderSample, 'encoder', self._on_encoder, control_qos(reliability), raw=True
        )
        self.create_subscription(
            MoveCommand, 'move_command', self._on_move_command, COMMAND_QOS_LIVE
        )
        if self._wait_for_host:
            self.create_subscription(
                CommandHorizon, 'command_horizon', self._on_horizon, STATUS_QOS
            )
        self._air_pressure = SampledInput(seconds_to_ns(self._servo_loop.air_pressure_timeout))
        # Wall mode: best effort (the sensor-data profile), a lost reading is replaced by
        # the next one an air_pressure_period later, while a reliable one holds back the
        # readings behind it until it is repaired -- measured: ~340 ms, once in six
        # --realtime wall runs.  Sim mode: reliable, every reading arrives (in the lockstep
        # before the next sample) and the run stays reproducible.
        self.create_subscription(
            FluidPressure,
            'air_pressure',
            self._on_air_pressure,
            STATUS_QOS if self._sim else qos_profile_sensor_data,
        )

        self._encoder_layout = CdrLayout(EncoderSample)
        self._reference_layout = CdrLayout(CurrentReference)
        self._state_layout = CdrLayout(ServoState)
        if self._state_layout.field_names[-1] != 'compute_time':
            raise TypeError('ServoState must end with compute_time (filled by the node)')
        self._state_values = operator.attrgetter(*self._state_layout.field_names[:-1])
        self._reference_raw = b''
        self._subscribers_ready = (
            self._loop.wait_for_subscribers == 0 and self._loop.wait_for_log_subscribers == 0
        )
        self._tick_ns = 0
        self._last_cycle: ServoCycle | None = None
        self._status_key: tuple | None = None
        self._response = CommandResponse(0, CommandResult.NONE, Reason.NONE, '')
        self.create_timer((self._period_ns + 0.5) / NANOSECONDS_PER_SECOND, self._on_tick)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(STATUS_PERIOD, self._publish_status, clock=steady)
        self.create_timer(BATCH_FLUSH_PERIOD, self._state_batch.flush, clock=steady)
        self.create_timer(self._loop.diagnostics_period, self._publish_diagnostics, clock=steady)
        l1, l2, l3 = self._core.gains
        feedforward = [
            name
            for name in ('acceleration', 'friction', 'cogging')
            if getattr(config, f'feedforward_{name}')
        ]
        self.get_logger().info(
            f'servo ready: clock_mode={self._loop.clock_mode}, '
            f'period={config.sample_period * 1e6:.0f} us, '
            f'poles={list(config.controller_poles_hz)} Hz, '
            f'gains L=[{l1:.6g}, {l2:.6g}, {l3:.6g}], estimator={config.velocity_estimator}, '
            f'feedforward={feedforward}, scheduling {scheduling()}'
        )

    def _reconfigure(self, config: ServoConfig) -> None:
        self._core.reconfigure(config)

    # --------------------------------------------------------------- inputs
    def _on_air_pressure(self, msg: FluidPressure) -> None:
        step = self._wall.step if self._wall.step is not None else -1
        instant_ns = (
            time_to_ns(msg.header.stamp) if self._sim else step * self._period_ns
        )  # after this step, before the next
        self._air_pressure.add(instant_ns, msg.fluid_pressure)

    def _on_encoder(self, raw: bytes) -> None:
        # stamp, step, ticks, status, amplifier ready, current monitor, applied step,
        # acceleration
        sample = self._encoder_layout.decode(raw)
        if self._sim:
            if self._lockstep.on_sample(sample):
                self._reference_pub.publish(self._reference_raw)  # the plant missed our answer
                return
            self._try_sim_step()
            return
        started = time.perf_counter()
        if self._wall.on_sample(sample[1]):
            self._run_cycle(sample[1], sample, sample[0], started)

    def _on_tick(self) -> None:
        if self._sim:
            self._tick_ns = self.get_clock().now().nanoseconds
            self._try_sim_step()
            return
        periods = self._wall.on_tick()
        if self._core.encoder_timeout(periods):
            # The plant holds its last reference: tell it to switch the output off.
            step = self._wall.step + periods
            self._reference_raw = self._reference_layout.encode(
                self.get_clock().now().nanoseconds, step, 0.0, False
            )
            self._reference_pub.publish(self._reference_raw)
            self.get_logger().error(f'fault encoder at step {step}: {self._core.fault_message}')
            self._publish_status()

    def _try_sim_step(self) -> None:
        wait = self._lockstep.runnable(self._tick_ns)
        if wait is Wait.CLOCK:
            self._tick_ns = self.get_clock().now().nanoseconds
            wait = self._lockstep.runnable(self._tick_ns)
        if wait is Wait.NO_SAMPLE or wait is Wait.CLOCK:
            return  # the next sample, or the timer (ROS time advancing), will call again
        if not self._subscribers_ready and not self._check_subscribers():
            return  # the plant resends the sample until we answer
        if wait is Wait.HORIZON or wait is Wait.COMMAND:
            # the host needs the records it has not seen yet to move its horizon on
            self._state_batch.flush()
            if wait is Wait.COMMAND:
                self.get_logger().warning(
                    f'step {self._lockstep.sample[1]} waits for a move command: '
                    f'{self._lockstep.commands_missing} the host sent have not arrived',
                    throttle_duration_sec=1.0,
                )
            return  # the horizon or the command that completes it will call again
        if wait is Wait.OUT_OF_ORDER:
            self.get_logger().error(
                f'encoder sample {self._lockstep.sample[1]} does not follow '
                f'{self._lockstep.answered_step}; ignored',
                throttle_duration_sec=1.0,
            )
            return
        sample = self._lockstep.answer()
        stamp_ns, step = sample[0], sample[1]
        if self._timebase is None:
            self._timebase = TimeBase(self._period_ns, stamp_ns - step * self._period_ns)
        self._run_cycle(step, sample, stamp_ns, time.perf_counter())

    def _check_subscribers(self) -> bool:
        """True once our per-cycle topics are matched and the host's commands can reach us."""
        log_subscribers = (
            self._state_pub.get_subscription_count()
            + self._state_batch.publisher.get_subscription_count()
        )
        self._subscribers_ready = (
            self._reference_pub.get_subscription_count() >= self._loop.wait_for_subscribers
            and log_subscribers >= self._loop.wait_for_log_subscribers
            and self.count_publishers(self.resolve_topic_name('move_command')) >= 1
        )
        return self._subscribers_ready

    def _on_horizon(self, msg: CommandHorizon) -> None:
        self._lockstep.on_horizon(msg.last_step, msg.commands_sent)
        self._try_sim_step()

    def _on_move_command(self, msg: MoveCommand) -> None:
        self._lockstep.on_command()
        start_ns = time_to_ns(msg.start_time)
        current = self._last_cycle.step if self._last_cycle is not None else None
        if current is None:
            self._response = CommandResponse(
                msg.move_id,
                CommandResult.REJECTED,
                Reason.NOT_READY,
                'no encoder sample yet: the servo is not running',
            )
        else:
            start_step = 0
            if start_ns > 0:
                now_ns = None if self._sim else self.get_clock().now().nanoseconds
                start_step = self._timebase.start_step(start_ns, current, now_ns)
            self._response = self._core.submit(move_request(msg, start_step), current)
        if self._response.result is CommandResult.REJECTED:
            self.get_logger().warning(f'move {msg.move_id} rejected: {self._response.message}')
        self._publish_status()
        if self._wait_for_host:
            self._try_sim_step()

    # --------------------------------------------------------------- control step
    def _run_cycle(self, step: int, sample: tuple, stamp_ns: int, started: float) -> None:
        """The control step; stamp_ns stamps its output (the sample instant in sim mode)."""
        instant_ns = sample[0] if self._sim else step * self._period_ns
        cycle = self._core.update(
            step,
            sample[2],
            sample[3] == EncoderSample.STATUS_OK,
            self._air_pressure.value_at(instant_ns),
            sample[4],
            sample[5],
            sample[6],
            sample[7],
        )
        compute = time.perf_counter() - started
        if compute > self._period_s:
            self._overruns += 1
        self._reference_raw = self._reference_layout.encode(
            stamp_ns, sample[1], cycle.current_command, cycle.amplifier_enable
        )
        self._reference_pub.publish(self._reference_raw)
        self._stats.cycle(started, compute)
        self._last_cycle = cycle
        values = self._state_values(cycle)
        self._state_pub.publish(self._state_layout.encode(stamp_ns, *values, compute))
        self._state_batch.add((stamp_ns, *values, compute))
        key = (cycle.state, cycle.in_position, cycle.fault, cycle.move_id)
        if key != self._status_key:
            if cycle.fault is not Fault.NONE and (
                self._status_key is None or self._status_key[2] is not cycle.fault
            ):
                self.get_logger().error(
                    f'fault {cycle.fault.name.lower()} at step {step}: '
                    f'{self._core.fault_message}; position error '
                    f'{cycle.position_error:.3g} m, current {cycle.current_command:.3g} A'
                )
            self._status_key = key
            self._publish_status()

    # --------------------------------------------------------------- status
    def _publish_status(self) -> None:
        cycle = self._last_cycle
        msg = ServoStatus()
        msg.header.stamp = self.get_clock().now().to_msg()
        response = self._response
        msg.command_move_id = response.move_id
        msg.command_result = int(response.result)
        msg.command_reason = int(response.reason)
        msg.command_message = response.message
        if cycle is not None:
            msg.step = cycle.step
            # state and fault from the core: its watchdog can latch between steps
            msg.state = int(self._core.state)
            msg.in_position = cycle.in_position
            msg.active_move_id = cycle.move_id
            msg.fault = int(self._core.fault)
            msg.fault_message = self._core.fault_message
            msg.position = cycle.measured_position
            msg.target_position = cycle.target_position
        self._status_pub.publish(msg)

    def _publish_diagnostics(self) -> None:
        cycle = self._last_cycle
        air_pressure = self._air_pressure.newest
        if not self._sim:
            self._stats.late, self._stats.missed = self._wall.late, self._wall.missed
        values = {
            'clock_mode': self._loop.clock_mode,
            'step': cycle.step if cycle else -1,
            **self._stats.report(),
            'compute_overruns': self._overruns,
            **self._core.describe(),
            'air_pressure': 'none' if air_pressure is None else air_pressure,
        }
        if self._wait_for_host:
            values['host_waits'] = self._lockstep.host_waits

        level, message = DiagnosticStatus.OK, 'running'
        if cycle is None:
            level, message = DiagnosticStatus.WARN, 'waiting for encoder samples'
        elif self._core.fault is not Fault.NONE:
            level, message = (
                DiagnosticStatus.ERROR,
                f'fault: {self._core.fault.name.lower()}: {self._core.fault_message}',
            )
        elif values['late_inputs'] or values['missed_cycles'] or values['compute_overruns']:
            level, message = (
                DiagnosticStatus.WARN,
                'late inputs, missed cycles or control steps longer than the period',
            )
        array = DiagnosticArray()
        array.header.stamp = self.get_clock().now().to_msg()
        array.status = [
            diagnostic_status('ywagon servo: control loop', 'ywagon_servo', level, message, values)
        ]
        self._diagnostics_pub.publish(array)

    def destroy_node(self) -> None:
        """Deliver the last records and status to the subscribers, then destroy the node."""
        deliver_before_exit([self._state_pub, self._status_pub], [self._state_batch])
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run ywagon_servo servo``."""
    return run_node(ServoNode, args, niceness=LOOP_NICENESS)
