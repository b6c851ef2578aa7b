"""A rosbag2 recorder node: serialized messages of the graph into an MCAP bag.

The ros2 bag recorder is not installable from the registries this project uses, so
this node does its job for our topics.  It subscribes at start to the topics of the
``topics`` parameter whose type it knows (the ywagon topics, with a QoS that matches
their publishers), and to any other listed topic once discovery shows its publisher.
Every POLL_PERIOD it takes the queued serialized (CDR) bytes, without deserializing
them and without a callback per message, and writes them with tpsys_host.bags.BagWriter:
compressed MCAP chunks that reach the file at least every ``chunk_period`` (wall clock),
so a recorder killed with SIGKILL loses at most that much.  SIGINT and SIGTERM finalise
the bag (summary, metadata.yaml).  The default topics are the batch logs, which are
delivered reliably with a deep history and so keep up in both clock modes, and the
low-rate topics; the per-cycle topics (``servo_state``, ``encoder``, ...) can be added.

Log time: a per-cycle or batch message is logged at its stamp (std_msgs/Header.stamp):
the sample instant, so plots of a bag have no reception jitter.  In sim mode every other
message is logged at the newest sample instant seen (their own stamps mix the nodes'
clocks), those that come before the first sample at the first one; in wall mode at the
system time.  ros2 bag would log the reception time.

``rig_file`` and ``scenario_file`` (optional) are stored in the bag, so that the bag alone
is enough to recompute the run's metrics (``ros2 run tpsys_host bag metrics``).
"""

from __future__ import annotations

import struct
from pathlib import Path

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ywagon_common.loop_config import CLOCK_MODES
from ywagon_common.parameters import ParameterError, parameter, parameter_config
from ywagon_common.ros_io import LOG_DEPTH, PolledSubscription
from ywagon_common.ros_runtime import declare_config, run_node, scheduling
from ywagon_common.timebase import NANOSECONDS_PER_SECOND
from tpsys_host.bags import DEFAULT_TOPICS, BagWriter, ywagon_typestore

#: How often the recorder looks for the publishers of topics of unknown type (wall), s.
DISCOVERY_PERIOD = 0.2
#: How often the recorder takes the queued messages (wall clock), s.
POLL_PERIOD = 0.02
#: CDR: 4-byte encapsulation header, then builtin_interfaces/Time (int32 sec, uint32 nanosec).
_STAMP = struct.Struct('<iI')
#: Topics whose stamp is the sample instant of a step (the per-cycle and batch logs).
SAMPLE_STAMPED = (
    'encoder',
    'current_reference',
    'servo_state',
    'plant_truth',
    'servo_state_batch',
    'plant_truth_batch',
    'air_pressure',
    '/clock',
)

_BEST_EFFORT, _RELIABLE, _LATCHED = 'best_effort', 'reliable', 'latched'

#: Topic (relative to the namespace, or absolute) -> (type, delivery of its publisher).
KNOWN_TOPICS = {
    'servo_state_batch': ('ywagon_msgs/msg/ServoStateBatch', _LATCHED),
    'plant_truth_batch': ('ywagon_msgs/msg/PlantTruthBatch', _LATCHED),
    'encoder': ('ywagon_msgs/msg/EncoderSample', _BEST_EFFORT),
    'current_reference': ('ywagon_msgs/msg/CurrentReference', _BEST_EFFORT),
    'servo_state': ('ywagon_msgs/msg/ServoState', _BEST_EFFORT),
    'plant_truth': ('ywagon_msgs/msg/PlantTruth', _BEST_EFFORT),
    'servo_status': ('ywagon_msgs/msg/ServoStatus', _LATCHED),
    'move_command': ('ywagon_msgs/msg/MoveCommand', _LATCHED),
    'air_pressure': ('sensor_msgs/msg/FluidPressure', _LATCHED),
    'fault_command': ('ywagon_msgs/msg/FaultCommand', _LATCHED),
    '/diagnostics': ('diagnostic_msgs/msg/DiagnosticArray', _RELIABLE),
    '/clock': ('rosgraph_msgs/msg/Clock', _BEST_EFFORT),
}


def _qos(delivery: str) -> QoSProfile:
    """A subscription QoS that matches a publisher with this delivery, deep enough to keep up."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=LOG_DEPTH,
        reliability=(
            ReliabilityPolicy.BEST_EFFORT
            if delivery == _BEST_EFFORT
            else ReliabilityPolicy.RELIABLE
        ),
        durability=(
            DurabilityPolicy.TRANSIENT_LOCAL if delivery == _LATCHED else DurabilityPolicy.VOLATILE
        ),
    )


def _message_class(msgtype: str) -> type:
    package, _, name = msgtype.split('/')
    module = __import__(f'{package}.msg', fromlist=[name])
    return getattr(module, name)


@parameter_config
class RecorderConfig:
    """Parameters of the recorder node."""

    output: str = parameter('', 'bag directory to create (must not exist yet)')
    clock_mode: str = parameter(
        'sim',
        "'sim': unstamped messages are logged at the newest stamp seen (sim time); "
        "'wall': at the system time",
        choices=CLOCK_MODES,
    )
    topics: tuple = parameter(
        DEFAULT_TOPICS, 'topics to record, relative to the namespace or absolute'
    )
    rig_file: str = parameter('', 'rig parameter file of the run, stored in the bag')
    scenario_file: str = parameter('', 'scenario file of the run, stored in the bag')
    chunk_period: float = parameter(
        0.5,
        'longest wall time a recorded message waits before it reaches the file (what '
        'a SIGKILL of the recorder can lose)',
        unit='s',
        minimum=0.01,
        maximum=60.0,
    )

    def _check(self) -> None:
        if not self.output:
            raise ParameterError('output', self.output, 'must name the bag directory to write')


class RecorderNode(Node):
    """Writes the raw messages of the listed topics to a rosbag2 MCAP bag."""

    def __init__(self, **node_options) -> None:
        super().__init__('recorder', namespace='ywagon', **node_options)
        self._config: RecorderConfig = declare_config(self, RecorderConfig)
        self._sim = self._config.clock_mode == 'sim'
        self._latest_stamp: int | None = None
        self._early: list[tuple[int, bytes]] = []  # sim: (channel, data) before any sample
        self._store = ywagon_typestore()
        self._writer = BagWriter(
            self._config.output,
            self._store,
            run_metadata=self._run_metadata(),
            chunk_period=self._config.chunk_period,
        )
        self._recorded: list[tuple[PolledSubscription, int, bool]] = []
        self._pending: list[str] = []
        for topic in self._config.topics:
            known = KNOWN_TOPICS.get(topic)
            name = self.resolve_topic_name(topic)
            if known is None:
                self._pending.append(name)
            else:
                self._record(name, *known, sample_stamped=topic in SAMPLE_STAMPED)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self._pending:
            self.create_timer(DISCOVERY_PERIOD, self._discover, clock=steady)
        self.create_timer(POLL_PERIOD, self._write_queued, clock=steady)
        self.get_logger().info(
            f'recording {len(self._config.topics)} topics into {self._config.output}, '
            f'scheduling {scheduling()}'
        )

    def _run_metadata(self) -> dict[str, str]:
        """The texts stored in the bag: clock mode, rig file and scenario of the run."""
        values = {'clock_mode': self._config.clock_mode}
        for key, path in (
            ('rig', self._config.rig_file),
            ('scenario', self._config.scenario_file),
        ):
            if path:
                values[key] = Path(path).read_text(encoding='utf-8')
                values[f'{key}_file'] = str(path)
        return values

    def _record(
        self, topic: str, msgtype: str, delivery: str, *, sample_stamped: bool = False
    ) -> None:
        channel = self._writer.add_topic(topic, msgtype)
        subscription = PolledSubscription(
            self, _message_class(msgtype), topic, _qos(delivery), raw=True
        )
        self._recorded.append((subscription, channel, sample_stamped))

    def _discover(self) -> None:
        found = dict(self.get_topic_names_and_types())
        for topic in list(self._pending):
            types = found.get(topic)
            if not types:
                continue
            self._pending.remove(topic)
            if len(types) != 1 or types[0] not in self._store.types:
                self.get_logger().warning(f'not recording {topic}: type {types} unknown')
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            delivery = _RELIABLE
            if any(p.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for p in publishers):
                delivery = _BEST_EFFORT
            self._record(topic, types[0], delivery)

    def _write_queued(self) -> None:
        # The sample-stamped topics first: they move the sim-mode log time of the others.
        for subscription, channel, sample_stamped in sorted(
            self._recorded, key=lambda item: not item[2]
        ):
            for raw, _ in subscription.take_all():
                if sample_stamped:
                    seconds, nanoseconds = _STAMP.unpack_from(raw, 4)
                    log_time = seconds * NANOSECONDS_PER_SECOND + nanoseconds
                    self._latest_stamp = max(self._latest_stamp or 0, log_time)
                elif not self._sim:
                    log_time = self.get_clock().now().nanoseconds
                elif self._latest_stamp is None:
                    self._early.append((channel, raw))
                    continue
                else:
                    log_time = self._latest_stamp
                self._writer.write(channel, log_time, raw)
        if self._early and self._latest_stamp is not None:
            for channel, raw in self._early:
                self._writer.write(channel, self._latest_stamp, raw)
            self._early.clear()
        self._writer.flush_if_due()

    def destroy_node(self) -> None:
        """Write what is queued, finalise the bag, release the subscriptions."""
        self._write_queued()
        for channel, raw in self._early:  # a run without a single sample
            self._writer.write(channel, 0, raw)
        self._writer.close()
        for subscription, _, _ in self._recorded:
            subscription.destroy()
        self.get_logger().info(f'bag closed: {self._writer.message_count} messages')
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run tpsys_host recorder``."""
    return run_node(RecorderNode, args)
