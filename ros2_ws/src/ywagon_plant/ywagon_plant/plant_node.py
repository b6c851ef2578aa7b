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

clock_mode 'sim': lockstep.  The plant publishes the encoder sample of step k, then
/clock at the next sample instant t(k+1) -- the time up to which it is about to
integrate -- and advances to k+1 only when the current reference of step k arrives; if
none comes within lockstep_timeout (wall time) it sends both again, so a lost
best-effort message never stalls the loop.  Publishing the clock a period ahead takes
the servo's clock handling off the loop's critical path: its timer has reached t(k)
before sample k arrives.  clock_mode 'wall': a wall-clock timer is the sample clock.
The reference that answers sample k is applied to period k as soon as it arrives (the
plant integrates the period then, off the sample clock's path), and the tick at t(k+1)
only publishes the sample it left; when no answer came by the tick, the tick integrates
with the newest reference (zero-order hold) and counts a late input.  A tick that comes
late is counted as a missed cycle but still advances one period, not two: the servo
steps once per sample, and a period it never saw would put the wagon ahead of its
reference by the distance moved in it (0.42 mm at 1 m/s).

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
from ywagon_msgs.msg import CurrentReference, EncoderSample, FaultCommand, PlantTruth, \
    PlantTruthBatch

from ywagon_common.cdr import CdrLayout
from ywagon_common.loop_config import LoopConfig
from ywagon_common.loop_statistics import LoopStatistics
from ywagon_common.ros_io import BATCH_FLUSH_PERIOD, COMMAND_QOS_LIVE, LOG_QOS, \
    STATUS_QOS, BatchPublisher, control_qos, deliver_before_exit, diagnostic_status, \
    time_from_ns, time_to_ns
from ywagon_common.ros_runtime import ConfigParameters, declare_config, run_node, \
    scheduling
from ywagon_common.timebase import TimeBase
from ywagon_plant.config import PlantConfig, PlantLoopConfig
from ywagon_plant.plant_model import FaultKind, PlantSample, WagonPlant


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
            EncoderSample, 'encoder', control_qos(self._loop.control_reliability))
        self._truth_pub = self.create_publisher(PlantTruth, 'plant_truth', LOG_QOS)
        self._truth_batch = BatchPublisher(self, PlantTruthBatch, 'plant_truth_batch',
                                           self._loop.log_batch_size)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._encoder_layout = CdrLayout(EncoderSample)
        self._truth_layout = CdrLayout(PlantTruth)
        self._truth_values = operator.attrgetter(*self._truth_layout.field_names)
        self._reference_layout = CdrLayout(CurrentReference)
        self._pressure_pub = None
        if config.air_bearings:
            self._pressure_pub = self.create_publisher(FluidPressure, 'air_pressure',
                                                       STATUS_QOS)
            self._pressure_msg = FluidPressure()
            self._pressure_msg.header.frame_id = 'air_supply'
            self._pressure_every = max(1, round(self._plant_loop.air_pressure_period
                                                / config.sample_period))
            self._next_pressure_step = 0
        self._latest_reference: tuple[int, float, bool] | None = None  # step, A, enable
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_subscription(CurrentReference, 'current_reference', self._on_reference,
                                 control_qos(self._loop.control_reliability), raw=True)
        self.create_subscription(FaultCommand, 'fault_command', self._on_fault_command,
                                 COMMAND_QOS_LIVE)
        self._started = False
        if self._sim:
            self._clock_pub = self.create_publisher(ClockMessage, '/clock', 10)
            self._clock_layout = CdrLayout(ClockMessage)
            self._progress_seen = -1
            self.create_timer(self._plant_loop.lockstep_timeout, self._on_lockstep_watchdog,
                              clock=steady)
            self._start_when_subscribed()
        else:
            self._last_tick: float | None = None
            self._integrated = False  # period of the current sample integrated already
            self._integration_time = 0.0  # s, of that period, when the answer arrived
            self.create_timer((self._timebase.period_ns + 0.5) * 1e-9, self._on_wall_tick,
                              clock=steady)
        self._window_start = (time.monotonic(), self._plant.step)
        self.create_timer(BATCH_FLUSH_PERIOD, self._truth_batch.flush, clock=steady)
        self.create_timer(self._loop.diagnostics_period, self._publish_diagnostics,
                          clock=steady)
        self.get_logger().info(
            f'plant ready: clock_mode={self._loop.clock_mode}, friction={config.friction_model}, '
            f'mass={config.mass} kg, period={config.sample_period * 1e6:.0f} us, '
            f'{config.substeps} sub-steps, scheduling {scheduling()}')

    # --------------------------------------------------------------- publishing
    def _publish_sample(self, truth: PlantSample, resend: bool = False) -> None:
        """Publish the encoder latch, /clock a period ahead (sim), then the truth.

        resend: the lockstep watchdog's repeat of an unanswered sample; the truth went out
        reliably the first time and is not logged twice.
        """
        stamp_ns = (self._timebase.time_ns(truth.step) if self._sim
                    else self.get_clock().now().nanoseconds)
        reading = self._plant.latch()
        status = EncoderSample.STATUS_OK if reading.signal_ok \
            else EncoderSample.STATUS_SIGNAL_LOST
        self._encoder_pub.publish(self._encoder_layout.encode(stamp_ns, reading.step,
                                                              reading.ticks, status))
        if self._sim:
            self._clock_pub.publish(
                self._clock_layout.encode(self._timebase.time_ns(truth.step + 1)))
        if resend:
            return
        values = self._truth_values(truth)
        self._truth_pub.publish(self._truth_layout.encode(stamp_ns, *values))
        self._truth_batch.add((stamp_ns, *values))
        if self._pressure_pub is not None and truth.step >= self._next_pressure_step:
            self._pressure_msg.header.stamp = time_from_ns(stamp_ns)
            self._pressure_msg.fluid_pressure = self._plant.air_pressure
            self._pressure_pub.publish(self._pressure_msg)
            self._next_pressure_step = (truth.step // self._pressure_every + 1) \
                * self._pressure_every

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
            if self._sim:
                wanted = self._timebase.first_step_at_or_after(start_ns)
                if wanted < step:
                    self.get_logger().warning(
                        f'fault command {kind.name} for step {wanted} arrived at step {step}: '
                        'applied late (a sim run with it is not reproducible)')
                step = max(step, wanted)
            else:
                delay_ns = start_ns - self.get_clock().now().nanoseconds
                step += max(0, -(-delay_ns // self._timebase.period_ns))
        try:
            self._plant.schedule_fault(step, kind, msg.inject)
        except ValueError as err:
            self.get_logger().warning(f'fault command {kind.name} ignored: {err}')
            return
        self.get_logger().info(
            f"fault {kind.name} {'injected' if msg.inject else 'cleared'} at step {step}")

    def _advance(self, reference: tuple[int, float, bool] | None) -> PlantSample:
        """Integrate one period with reference (None: amplifier off); the new truth."""
        if reference is None:
            return self._plant.update(0.0, False)
        return self._plant.update(reference[1], reference[2])

    def _on_reference(self, raw: bytes) -> None:
        reference = self._reference_layout.decode(raw)[1:]  # step, current, enable
        if not self._sim:
            self._latest_reference = reference
            if self._started and not self._integrated and reference[0] == self._plant.step:
                self._integrated = True
                started = time.perf_counter()
                self._advance(reference)
                self._integration_time = time.perf_counter() - started
            return
        if reference[0] != self._plant.step:
            return  # a duplicate of an answered step, or an answer to a resent sample
        started = time.perf_counter()
        truth = self._advance(reference)
        self._stats.cycle(started, time.perf_counter() - started)
        self._publish_sample(truth)

    def _subscribed(self) -> bool:
        """True once the encoder and the truth log have their expected subscribers."""
        truth_subscribers = (self._truth_pub.get_subscription_count()
                             + self._truth_batch.publisher.get_subscription_count())
        return (self._encoder_pub.get_subscription_count() >= self._loop.wait_for_subscribers
                and truth_subscribers >= self._loop.wait_for_log_subscribers)

    def _start_when_subscribed(self) -> None:
        """Sim mode: publish step 0 once the subscribers are there."""
        if self._subscribed():
            self._started = True
            self._publish_sample(self._plant.truth())

    def _on_lockstep_watchdog(self) -> None:
        if not self._started:
            self._start_when_subscribed()
            return
        if self._plant.step == self._progress_seen:
            self._resends += 1
            self._publish_sample(self._plant.truth(), resend=True)
        self._progress_seen = self._plant.step

    # --------------------------------------------------------------- wall mode
    def _on_wall_tick(self) -> None:
        if not self._started:
            # The rig's time starts when the servo listens: an air-bearing wagon left
            # without current drifts on its cogging force.
            self._started = self._subscribed()
            if not self._started:
                return
        now = time.perf_counter()
        integration = self._integration_time
        if self._last_tick is not None:  # (the first tick publishes sample 0 as it is)
            self._stats.missed += max(0, round((now - self._last_tick)
                                               / self._timebase.period) - 1)
            if not self._integrated:
                self._stats.late += 1
                self._advance(self._latest_reference)
        self._last_tick = now
        self._integrated = False
        self._integration_time = 0.0
        self._publish_sample(self._plant.truth())
        # compute time: the tick's own work plus the period's integration on arrival
        self._stats.cycle(now, time.perf_counter() - now + integration)

    # --------------------------------------------------------------- diagnostics
    def _publish_diagnostics(self) -> None:
        now = time.monotonic()
        wall_start, step_start = self._window_start
        steps = self._plant.step - step_start
        self._window_start = (now, self._plant.step)
        values = self._stats.report()
        elapsed = now - wall_start
        values['step'] = self._plant.step
        values['real_time_factor'] = round(steps * self._timebase.period / elapsed, 4) \
            if elapsed > 0 else 0.0
        if self._sim:
            values['lockstep_resends'] = self._resends
        values['faults'] = ','.join(sorted(f.name for f in self._plant.faults)) or 'none'
        if self._plant.air_pressure is not None:
            values['air_pressure'] = round(self._plant.air_pressure, 1)
        level = DiagnosticStatus.OK
        message = f'{self._loop.clock_mode} clock, step {self._plant.step}'
        if self._sim and steps == 0:
            level, message = DiagnosticStatus.WARN, 'waiting for the servo (no progress)'
        elif self._plant.faults:
            level, message = DiagnosticStatus.WARN, f"faults injected: {values['faults']}"
        array = DiagnosticArray()
        array.header.stamp = self.get_clock().now().to_msg()
        array.status = [diagnostic_status('ywagon plant: loop', 'ywagon_plant', level,
                                          message, values)]
        self._diagnostics_pub.publish(array)

    def destroy_node(self) -> None:
        """Deliver the last records to the log subscribers, then destroy the node."""
        publishers = [self._truth_pub] + ([self._pressure_pub] if self._pressure_pub else [])
        deliver_before_exit(publishers, [self._truth_batch])
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run ywagon_plant plant``."""
    return run_node(PlantNode, args)
