"""QoS profiles, time conversions, diagnostics and polled subscriptions of the nodes."""

from __future__ import annotations

from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.type_support import check_is_valid_msg_type

from ywagon_common.cdr import CdrColumns
from ywagon_common.timebase import NANOSECONDS_PER_SECOND

#: Depth of the per-cycle log topics: 0.42 s of samples at 420 us.
LOG_DEPTH = 1000


def control_qos(reliability: str, depth: int = 10) -> QoSProfile:
    """Encoder samples and current references.

    A few deep: a sample that arrives while the servo is busy with the previous one
    waits; in wall mode it still reaches the plant in time when it drives the next
    period (output_delay_periods 1), and sample_clock skips one that is overtaken.
    """
    policy = (
        ReliabilityPolicy.RELIABLE if reliability == 'reliable' else ReliabilityPolicy.BEST_EFFORT
    )
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=policy)


#: Per-cycle logs (servo_state, plant_truth): for live views -- ros2 topic echo,
#: PlotJuggler -- best effort, as sensor data: a subscriber that cannot keep up at 2.4 kHz
#: (a Python echo cannot, on 2 cores) then costs the loop no repair traffic, where a
#: reliable one made the servo's answers stop for ~0.3 s.  The complete record is the
#: batch topics (BATCH_QOS), which the host and the recorder take.
LOG_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=LOG_DEPTH,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)

#: Batches of the per-cycle logs (servo_state_batch, plant_truth_batch): every record
#: matters to the host and the bags.  Reliable and transient-local, so a subscriber that
#: matches late (discovery takes a few ms while the sim-clock loop already runs) still
#: gets the records it missed; with log_batch_size >= 10 the history spans at least
#: LOG_DEPTH records.
BATCH_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

#: Servo status: late joiners get the latest.
STATUS_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

#: Move and fault commands as published: reliable, and kept for a recorder that matches
#: after a command went out (discovery of a new reader can lag the graph's view of it).
COMMAND_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=50,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

#: Move and fault commands as the servo and plant take them: volatile, so a node that
#: (re)starts never executes commands sent before it was there.
COMMAND_QOS_LIVE = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=50, reliability=ReliabilityPolicy.RELIABLE
)


def time_from_ns(nanoseconds: int) -> Time:
    """builtin_interfaces/Time from integer nanoseconds."""
    seconds, rest = divmod(nanoseconds, NANOSECONDS_PER_SECOND)
    return Time(sec=seconds, nanosec=rest)


def diagnostic_status(
    name: str, hardware_id: str, level: int, message: str, values: dict
) -> DiagnosticStatus:
    """A DiagnosticStatus with the values as key/value strings."""
    return DiagnosticStatus(
        level=level,
        name=name,
        message=message,
        hardware_id=hardware_id,
        values=[KeyValue(key=key, value=str(value)) for key, value in values.items()],
    )


class PolledSubscription:
    """A subscription whose messages a node takes in batches, instead of a callback each.

    At 2.4 kHz a callback per message costs a wake-up, an executor dispatch and a Python
    call.  A node that needs the messages only in bulk (the host, the recorder) takes them
    from a timer instead.  The subscription is created with rclpy's C binding and not
    given to the executor, so the executor never wakes up for it; for DDS and the ROS
    graph it is an ordinary subscription of the node.  Call destroy() before the node.
    """

    def __init__(
        self, node: Node, msg_type: type, topic: str, qos: QoSProfile, *, raw: bool = False
    ) -> None:
        check_is_valid_msg_type(msg_type)
        with node.handle:
            self._handle = _rclpy.Subscription(
                node.handle, msg_type, topic, qos.get_c_qos_profile()
            )
        self.msg_type = msg_type
        self.raw = raw
        self.topic = node.resolve_topic_name(topic)

    def take_all(self) -> list[tuple[Any, int]]:
        """Every queued message (bytes when raw) with its reception time (ns, system clock)."""
        taken = []
        with self._handle:
            while True:
                item = self._handle.take_message(self.msg_type, self.raw)
                if item is None:
                    return taken
                message, info = item
                taken.append((message, info['received_timestamp']))

    def destroy(self) -> None:
        """Release the subscription."""
        self._handle.destroy_when_not_in_use()


#: How often a node publishes a batch that is not yet full (wall clock), s.
BATCH_FLUSH_PERIOD = 0.05


class BatchPublisher:
    """Publishes per-cycle records in batches: one message per batch_size records.

    A subscriber that needs every record but not a wake-up every period (the host) takes
    the batch topic: one delivery per batch instead of batch_size.  add() costs a list
    append; the batch is encoded (CdrColumns) and published when full, or by flush()
    (the nodes flush every BATCH_FLUSH_PERIOD of wall time, so a loop that stops still delivers its
    last records).  Rows are (stamp_ns, field values...) in the batch message's order.
    """

    def __init__(self, node: Node, msg_type: type, topic: str, batch_size: int) -> None:
        self.publisher = node.create_publisher(msg_type, topic, BATCH_QOS)
        self._layout = CdrColumns(msg_type)
        self._batch_size = batch_size
        self._rows: list[tuple] = []

    def add(self, row: tuple) -> None:
        """Queue one record; publish the batch once it holds batch_size records."""
        self._rows.append(row)
        if len(self._rows) >= self._batch_size:
            self.flush()

    def flush(self) -> None:
        """Publish the queued records now (nothing when none are queued)."""
        rows = self._rows
        if rows:
            self._rows = []
            self.publisher.publish(self._layout.encode(rows[-1][0], tuple(zip(*rows))))


#: How long a stopping node waits for its log subscribers to acknowledge its last records, s.
FINAL_ACK_TIMEOUT = 2.0


def deliver_before_exit(publishers: list, batches: list[BatchPublisher]) -> None:
    """At shutdown: publish the batches' last records, then wait (FINAL_ACK_TIMEOUT at
    most) until every reliable subscriber has acknowledged what was published -- a
    recorder that runs behind would otherwise lose the records still in flight when the
    publishing process goes away."""
    for batch in batches:
        batch.flush()
    deadline = Duration(seconds=FINAL_ACK_TIMEOUT)
    for publisher in publishers + [batch.publisher for batch in batches]:
        publisher.wait_for_all_acked(deadline)
