"""ROS node of the emulated rig: amplifier, motor, wagon and encoder (thin wrapper).

Topics (relative, under the node's namespace, default /ywagon):
  sub current_reference (ywagon_msgs/CurrentReference)  the servo's output
  sub fault_command     (ywagon_msgs/FaultCommand)      faults to inject or clear
  pub encoder           (ywagon_msgs/EncoderSample)     one latch per sample period
  pub plant_truth       (ywagon_msgs/PlantTruth)        the true state, for logs and metrics
  pub plant_truth_batch (ywagon_msgs/PlantTruthBatch)   the same records, log_batch_size
                                                        per message (for the host)
  pub air_pressure      (sensor_msgs/FluidPressure)     air rigs only: absolute supply
                                                        pressure (Pa), every
                                                        air_pressure_period of ROS time
  pub /clock            (rosgraph_msgs/Clock)           sim mode only: the plant is the clock
  pub /diagnostics      (diagnostic_msgs/DiagnosticArray)

Which reference drives each period, and when a period is integrated, is
ywagon_plant.period_schedule (no rclpy): with output_delay_periods d the answer to sample
k drives period k+d, and a period is integrated as soon as its answer has come and its
sample has gone out (with d = 1 at once, while the servo computes: the answer to sample k
drives period k+1).

clock_mode 'sim': lockstep.  The plant publishes the encoder sample of step k, then
/clock at the next sample instant t(k+1), and publishes sample k+1 only when the answer
to sample k has arrived and period k is integrated; if no answer comes within
lockstep_timeout (wall time) it sends the sample and the clock again, so a lost
best-effort message never stalls the loop.  Publishing the clock a period ahead takes
the servo's clock handling off the loop's critical path: its timer has reached t(k)
before sample k arrives.

clock_mode 'wall': a wall-clock timer is the sample clock.  The tick at t(k+1) ends
period k: if it could not be integrated yet (its answer has not come), the tick
integrates it with the newest reference (zero-order hold: the +-10 V line holds its
last value) and counts it late -- reference_timeout of late periods in a row trips the
amplifier's watchdog (output off, ready line low) until answers come again -- then it
publishes sample k+1.  A tick that comes late is counted as a missed cycle but advances
one period, not two: rig time is the ticks of the sample clock, so a stall of this
process pauses the rig with it.  Its /diagnostics give the answer time (sample out to
reference taken, p50 and p99 since the start) and how many answers took half a period or
more: the margin the machine leaves the loop.  It is timed on the plant's thread, so a
stall of the plant counts in it (and delays the next tick as well: such an answer is
not late).

The per-cycle messages are published and taken serialized, with ywagon_common.cdr
(one struct call instead of rclpy's field-by-field conversion).  A batch that is not
full is flushed by a wall-clock timer (BATCH_FLUSH_PERIOD), so the last records of a
loop that stops still arrive.

A FaultCommand takes effect at the first sample instant at or after its start_time
(zero: at once, i.e. from the current step on), so in sim mode a fault scheduled ahead
lands on the same step in every run.  air_pressure is published once per
air_pressure_period of ROS time, at the first sample instant of each (in sim mode the
multiples of it), stamped like the encoder sample.
"""

from __future__ import annotations

import operator
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMessage
from sensor_msgs.msg import FluidPressure
from ywagon_msgs.msg import (
    CurrentReference,
    EncoderSample,
    FaultCommand,
    PlantTruth,
    PlantTruthBatch,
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
    time_from_ns,
)
from ywagon_common.ros_runtime import (
    LOOP_NICENESS,
    ConfigParameters,
    declare_config,
    run_node,
    scheduling,
)
from ywagon_common.timebase import NANOSECONDS_PER_SECOND, TimeBase, time_to_ns
from ywagon_plant.config import PlantConfig, PlantLoopConfig
from ywagon_plant.plant_model import FaultKind, WagonPlant
from ywagon_plant.period_schedule import PeriodSchedule, Reference


class PlantNode(Node):
    """Publishes the encoder, integrates the wagon; all physics lives in WagonPlant."""

    def __init__(self, **node_options) -> None:
        super().__init__('plant', namespace='ywagon', **node_options)
        self._loop: LoopConfig = declare_config(self, LoopConfig)
        self._plant_loop: PlantLoopConfig = declare_config(self, PlantLoopConfig)
        config: PlantConfig = ConfigParameters(self, PlantConfig).config
        self._plant = WagonPlant(config)
        self._sim = self._loop.clock_mode == 'sim'
        epoch = self._plant_loop.sim_epoch if self._sim else 0.0
        self._timebase = TimeBase.from_seconds(config.sample_period, epoch)
        self._stats = LoopStatistics(config.sample_period)
        self._resends = 0

        self._encoder_pub = self.create_publisher(
            EncoderSample, 'encoder', control_qos(self._loop.control_reliability)
        )
        self._truth_pub = self.create_publisher(PlantTruth, 'plant_truth', LOG_QOS)
        self._truth_batch = BatchPublisher(
            self, PlantTruthBatch, 'plant_truth_batch', self._loop.log_batch_size
        )
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._encoder_layout = CdrLayout(EncoderSample)
        self._truth_layout = CdrLayout(PlantTruth)
        self._truth_values = operator.attrgetter(*self._truth_layout.field_names)
        self._reference_layout = CdrLayout(CurrentReference)
        self._pressure_pub = None
        if config.air_bearings:
            self._pressure_pub = self.create_publisher(FluidPressure, 'air_pressure', STATUS_QOS)
            self._pressure_msg = FluidPressure()
            self._pressure_msg.header.frame_id = 'air_supply'
            self._pressure_every = max(
                1, round(self._plant_loop.air_pressure_period / config.sample_period)
            )
            self._next_pressure_step = 0
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_subscription(
            CurrentReference,
            'current_reference',
            self._on_reference,
            control_qos(self._loop.control_reliability),
            raw=True,
        )
        self.create_subscription(
            FaultCommand, 'fault_command', self._on_fault_command, COMMAND_QOS_LIVE
        )
        self._started = False
        self._schedule = PeriodSchedule(
            config.output_delay_periods,
            max(1, round(self._plant_loop.reference_timeout / config.sample_period)),
        )
        self._published: int | None = None  # step of the sample published last
        self._published_at = 0.0  # perf_counter() when it went out (s)
        self._answered: int | None = None  # the last sample whose answer was timed
        self._sample_raw = self._clock_raw = b''  # its messages, for a resend
        self._integration_time = 0.0  # s integrating periods since the last cycle record
        self._applied_step = -1  # the step whose reference drove the period just ended
        if self._sim:
            self._clock_pub = self.create_publisher(ClockMessage, '/clock', 10)
            self._clock_layout = CdrLayout(ClockMessage)
            self._progress_seen = -1
            self.create_timer(
                self._plant_loop.lockstep_timeout, self._on_lockstep_watchdog, clock=steady
            )
            self._start_when_subscribed()
        else:
            self._last_tick: float | None = None
            self.create_timer(
                (self._timebase.period_ns + 0.5) / NANOSECONDS_PER_SECOND,
                self._on_wall_tick,
                clock=steady,
            )
        self._window_start = (time.monotonic(), self._plant.step)
        self.create_timer(BATCH_FLUSH_PERIOD, self._truth_batch.flush, clock=steady)
        self.create_timer(self._loop.diagnostics_period, self._publish_diagnostics, clock=steady)
        self.get_logger().info(
            f'plant ready: clock_mode={self._loop.clock_mode}, friction={config.friction_model}, '
            f'mass={config.mass} kg, period={config.sample_period * 1e6:.0f} us, '
            f'{config.substeps} sub-steps, scheduling {scheduling()}'
        )

    # --------------------------------------------------------------- publishing
    def _publish_sample(self) -> None:
        """Publish the encoder latch of the plant's instant, /clock a period ahead (sim),
        then the truth; the sample is then the one published last."""
        truth = self._plant.truth()
        stamp_ns = (
            self._timebase.time_ns(truth.step) if self._sim else self.get_clock().now().nanoseconds
        )
        reading = self._plant.latch()
        status = EncoderSample.STATUS_OK if reading.signal_ok else EncoderSample.STATUS_SIGNAL_LOST
        self._sample_raw = self._encoder_layout.encode(
            stamp_ns,
            reading.step,
            reading.ticks,
            status,
            reading.amplifier_ready,
            reading.current,
            self._applied_step,
            reading.acceleration,
        )
        self._encoder_pub.publish(self._sample_raw)
        if self._sim:
            self._clock_raw = self._clock_layout.encode(self._timebase.time_ns(truth.step + 1))
            self._clock_pub.publish(self._clock_raw)
        else:
            self._published_at = time.perf_counter()  # the answer time's start
        self._published = truth.step
        values = self._truth_values(truth)
        self._truth_pub.publish(self._truth_layout.encode(stamp_ns, *values))
        self._truth_batch.add((stamp_ns, *values))
        if self._pressure_pub is not None and truth.step >= self._next_pressure_step:
            self._pressure_msg.header.stamp = time_from_ns(stamp_ns)
            self._pressure_msg.fluid_pressure = self._plant.air_pressure
            self._pressure_pub.publish(self._pressure_msg)
            self._next_pressure_step = (
                truth.step // self._pressure_every + 1
            ) * self._pressure_every

    # --------------------------------------------------------------- faults
    def _on_fault_command(self, msg: FaultCommand) -> None:
        """Schedule a fault at the first step at or after msg.start_time (zero: now)."""
        try:
            kind = FaultKind(msg.fault)
        except ValueError:
            self.get_logger().warning(f'fault command ignored: unknown fault {msg.fault}')
            return
        step = self._plant.step
        start_ns = time_to_ns(msg.start_time)
        if start_ns > 0:
            now_ns = None if self._sim else self.get_clock().now().nanoseconds
            wanted = self._timebase.start_step(start_ns, step, now_ns)
            if wanted < step:  # (only in sim time: on the wall clock never before now)
                self.get_logger().warning(
                    f'fault command {kind.name} for step {wanted} arrived at step {step}: '
                    'applied late (a sim run with it is not reproducible)'
                )
            step = max(step, wanted)
        try:
            self._plant.schedule_fault(step, kind, msg.inject)
        except ValueError as err:
            self.get_logger().warning(f'fault command {kind.name} ignored: {err}')
            return
        self.get_logger().info(
            f"fault {kind.name} {'injected' if msg.inject else 'cleared'} at step {step}"
        )

    def _advance(self, reference: Reference | None, late: bool = False) -> None:
        """Integrate the plant's next period with reference (None: amplifier off).
        late: the reference is held from an earlier period (its answer came late)."""
        started = time.perf_counter()
        if reference is None:
            self._plant.update(0.0, False, late)
            self._applied_step = -1
        else:
            self._plant.update(reference.current, reference.enable, late)
            self._applied_step = reference.step
        self._integration_time += time.perf_counter() - started

    def _integrate_ready(self) -> None:
        """Integrate the periods whose sample is out and whose answer has come."""
        schedule, plant = self._schedule, self._plant
        while self._published is not None and plant.step <= self._published:
            tripped = schedule.tripped
            reference = schedule.driving(plant.step)
            if reference is None:
                return
            if tripped:
                plant.trip_reference_watchdog(False)
                self.get_logger().warning(
                    f'current references again at step {plant.step}: amplifier watchdog reset'
                )
            self._advance(reference)

    def _on_reference(self, raw: bytes) -> None:
        reference = Reference._make(self._reference_layout.decode(raw)[1:])
        if not self._started:
            return
        self._schedule.on_reference(reference)
        if not self._sim:
            if reference.step == self._published and self._answered != reference.step:
                self._stats.answer_time.add(time.perf_counter() - self._published_at)
                self._answered = reference.step
            self._integrate_ready()
            return
        if reference.step != self._published:
            return  # a duplicate of an answered step, or an answer to a resent sample
        self._integration_time = 0.0
        started = time.perf_counter()
        self._integrate_ready()  # (delay 0: the period this answer drives)
        self._publish_sample()
        self._integrate_ready()  # (delay 1: the next period, while the servo computes)
        self._stats.cycle(started, self._integration_time)

    def _subscribed(self) -> bool:
        """True once the encoder and the truth log have their expected subscribers."""
        truth_subscribers = (
            self._truth_pub.get_subscription_count()
            + self._truth_batch.publisher.get_subscription_count()
        )
        return (
            self._encoder_pub.get_subscription_count() >= self._loop.wait_for_subscribers
            and truth_subscribers >= self._loop.wait_for_log_subscribers
        )

    def _start_when_subscribed(self) -> None:
        """Sim mode: publish step 0 once the subscribers are there."""
        if self._subscribed():
            self._started = True
            self._publish_sample()
            self._integrate_ready()

    def _on_lockstep_watchdog(self) -> None:
        if not self._started:
            self._start_when_subscribed()
            return
        if self._published == self._progress_seen:
            self._resends += 1  # the sample again, not the truth: that went out reliably
            self._encoder_pub.publish(self._sample_raw)
            self._clock_pub.publish(self._clock_raw)
        self._progress_seen = self._published

    # --------------------------------------------------------------- wall mode
    def _on_wall_tick(self) -> None:
        if not self._started:
            # The rig's time starts when the servo listens: an air-bearing wagon left
            # without current drifts on its cogging force.
            self._started = self._subscribed()
            if not self._started:
                return
        now = time.perf_counter()
        integration, self._integration_time = self._integration_time, 0.0
        if self._last_tick is not None:  # (the first tick publishes sample 0 as it is)
            self._stats.missed += max(
                0, round((now - self._last_tick) / self._timebase.period) - 1
            )
            self._integrate_late()
        self._last_tick = now
        self._publish_sample()
        self._integrate_ready()
        # compute time: the tick's own work plus the period's integration on arrival
        self._stats.cycle(now, time.perf_counter() - now + integration)

    def _integrate_late(self) -> None:
        """The tick ends the published period: integrate it now if its answer has not
        come, on the held reference (the watchdog may trip)."""
        schedule = self._schedule
        while self._plant.step <= self._published:
            tripped = schedule.tripped
            reference = schedule.held()
            self._stats.late = schedule.late
            if schedule.tripped and not tripped:
                self._plant.trip_reference_watchdog(True)
                self.get_logger().error(
                    f'no current reference for {self._plant_loop.reference_timeout * 1e3:g} '
                    f'ms at step {self._plant.step}: amplifier watchdog, output off'
                )
            self._advance(reference, late=True)

    # --------------------------------------------------------------- diagnostics
    def _publish_diagnostics(self) -> None:
        now = time.monotonic()
        wall_start, step_start = self._window_start
        steps = self._plant.step - step_start
        self._window_start = (now, self._plant.step)
        values = self._stats.report()
        elapsed = now - wall_start
        values['step'] = self._plant.step
        values['real_time_factor'] = (
            round(steps * self._timebase.period / elapsed, 4) if elapsed > 0 else 0.0
        )
        if self._sim:
            values['lockstep_resends'] = self._resends
        values['faults'] = ','.join(sorted(f.name for f in self._plant.faults)) or 'none'
        values['amplifier_watchdog'] = 'tripped' if self._plant.watchdog_tripped else 'ok'
        if not self._sim:
            values['longest_reference_gap'] = self._schedule.longest_gap  # periods
        if self._plant.air_pressure is not None:
            values['air_pressure'] = round(self._plant.air_pressure, 1)
        level = DiagnosticStatus.OK
        message = f'{self._loop.clock_mode} clock, step {self._plant.step}'
        if self._sim and steps == 0:
            level, message = DiagnosticStatus.WARN, 'waiting for the servo (no progress)'
        elif self._plant.watchdog_tripped:
            level, message = DiagnosticStatus.ERROR, 'no current references: amplifier off'
        elif self._plant.faults:
            level, message = DiagnosticStatus.WARN, f"faults injected: {values['faults']}"
        array = DiagnosticArray()
        array.header.stamp = self.get_clock().now().to_msg()
        array.status = [
            diagnostic_status('ywagon plant: loop', 'ywagon_plant', level, message, values)
        ]
        self._diagnostics_pub.publish(array)

    def destroy_node(self) -> None:
        """Deliver the last records to the log subscribers, then destroy the node."""
        publishers = [self._truth_pub] + ([self._pressure_pub] if self._pressure_pub else [])
        deliver_before_exit(publishers, [self._truth_batch])
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run ywagon_plant plant``."""
    return run_node(PlantNode, args, niceness=LOOP_NICENESS)
