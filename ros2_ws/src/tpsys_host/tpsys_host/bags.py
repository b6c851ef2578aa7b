"""rosbag2 (MCAP) recordings of ywagon runs: writing, reading, and the records in them (no rclpy).

A bag is what ``ros2 bag record -s mcap`` writes: a directory with ``metadata.yaml`` and
one MCAP file (profile ``ros2``, ``ros2msg`` schemas, CDR messages), readable by the
rosbags library, the mcap library, PlotJuggler and Foxglove.

:class:`BagWriter` writes it as the recording goes: the messages collect in a
zstd-compressed MCAP chunk that is written out at least every ``chunk_period`` seconds
(wall clock) and at close.  A recorder killed with SIGKILL therefore leaves a file
without its summary but with every message up to the last chunk written, and
:class:`Recording` reads such a file too (and says it was not finalised).  close() writes
the summary, the rosbag2 metadata record and metadata.yaml.  The run's rig file and
scenario are stored in the MCAP file's ``ywagon`` metadata record when the bag opens, so
that a bag alone is enough to recompute the run's metrics (``bag metrics``).

The ywagon_msgs definitions are registered in a rosbags type store from the installed
.msg files.  The per-cycle logs come either one message per period (``servo_state``,
``plant_truth``) or in batches of columns (``servo_state_batch``, ``plant_truth_batch``):
:meth:`Recording.records` returns either as one table, a numpy array per field.
"""

from __future__ import annotations

import io
import struct
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from ywagon_common.timebase import NANOSECONDS_PER_SECOND, time_to_ns

#: rosbag2 metadata.yaml version written (Jazzy's).
ROSBAG2_VERSION = 9
#: Name of the MCAP metadata record that holds the run's rig file and scenario.
RUN_METADATA = 'ywagon'
#: What a recording holds by default: the batch logs (delivered reliably with a deep
#: history, so they keep up in both clock modes) and the low-rate topics.
DEFAULT_TOPICS = (
    'servo_state_batch',
    'plant_truth_batch',
    'servo_status',
    'move_command',
    'air_pressure',
    'fault_command',
    '/diagnostics',
)
#: Values of the record fields that bags recorded before a field existed do not carry.
RECORD_DEFAULTS = {
    'servo': {
        'amplifier_enable': True,
        'encoder_ticks': 0,
        'encoder_ok': True,
        'amplifier_ready': True,
        'current_monitor': float('nan'),
        'applied_step': -1,
        'acceleration': float('nan'),
    },
    'truth': {'reference_late': False},
}
#: The per-cycle record streams: name -> (batch topic, per-cycle topic), relative names.
RECORD_STREAMS = {
    'servo': ('servo_state_batch', 'servo_state'),
    'truth': ('plant_truth_batch', 'plant_truth'),
}


def ywagon_msgs_directory() -> Path:
    """The installed share/ywagon_msgs/msg directory."""
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory('ywagon_msgs')) / 'msg'


def ywagon_typestore(msg_directory: Path | None = None) -> Typestore:
    """A Jazzy type store with every ywagon_msgs message registered."""
    directory = msg_directory or ywagon_msgs_directory()
    store = get_typestore(Stores.ROS2_JAZZY)
    types: dict[str, Any] = {}
    for path in sorted(directory.glob('*.msg')):
        types.update(
            get_types_from_msg(path.read_text(encoding='utf-8'), f'ywagon_msgs/msg/{path.stem}')
        )
    store.register(types)
    return store


class BagError(ValueError):
    """A bag cannot be read or written as asked; the message says which and why."""


# ------------------------------------------------------------------------------ writing
class BagWriter:
    """A rosbag2 bag written as it goes; see the module docstring.

    Parameters
    ----------
    directory
        The bag directory to create (must not exist).
    store
        Type store that knows every message type to be written.
    run_metadata
        Text values stored in the ``ywagon`` metadata record at once (e.g. the rig file).
    chunk_period
        Longest wall time (s) a written message waits in memory before its chunk goes
        to the file.
    clock
        Monotonic clock (s), for the chunk period.
    """

    def __init__(
        self,
        directory: str | Path,
        store: Typestore,
        *,
        run_metadata: dict[str, str] | None = None,
        chunk_period: float = 0.5,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.directory = Path(directory)
        if self.directory.exists():
            raise BagError(f'bag directory {self.directory} already exists')
        self.directory.mkdir(parents=True)
        self.path = self.directory / f'{self.directory.name}.mcap'
        self._stream = open(self.path, 'wb')
        self._writer = Writer(
            self._stream, compression=CompressionType.ZSTD, chunk_size=4 * 1024 * 1024
        )
        self._writer.start(profile='ros2', library='ywagon recorder')
        self._store = store
        self._run_metadata = dict(run_metadata or {})
        if self._run_metadata:
            self._writer.add_metadata(RUN_METADATA, self._run_metadata)
        self._writer.flush()
        self._schemas: dict[str, int] = {}
        self._channels: list[int] = []
        self._topics: list[dict[str, Any]] = []
        self._counts: list[int] = []
        self._first_time: int | None = None
        self._last_time = 0
        self._chunk_period = chunk_period
        self._clock = clock
        self._flushed_at = clock()
        self._pending = False

    def add_topic(self, topic: str, msgtype: str, offered_qos_profiles: str = '') -> int:
        """Register a topic; returns the channel to write its messages to."""
        if msgtype not in self._schemas:
            definition, _ = self._store.generate_msgdef(msgtype, ros_version=2)
            self._schemas[msgtype] = self._writer.register_schema(
                msgtype, 'ros2msg', definition.encode()
            )
        self._channels.append(
            self._writer.register_channel(
                topic,
                'cdr',
                self._schemas[msgtype],
                {'offered_qos_profiles': offered_qos_profiles},
            )
        )
        self._topics.append(
            {
                'name': topic,
                'type': msgtype,
                'serialization_format': 'cdr',
                'offered_qos_profiles': offered_qos_profiles,
                'type_description_hash': self._store.hash_rihs01(msgtype),
            }
        )
        self._counts.append(0)
        return len(self._topics) - 1

    def write(self, channel: int, log_time: int, data: bytes) -> None:
        """Write one serialized (CDR) message of a channel (from add_topic) at a log time (ns)."""
        self._writer.add_message(
            self._channels[channel], log_time=log_time, data=data, publish_time=log_time
        )
        self._counts[channel] += 1
        if self._first_time is None or log_time < self._first_time:
            self._first_time = log_time
        self._last_time = max(self._last_time, log_time)
        self._pending = True

    def flush_if_due(self) -> None:
        """Write the chunk in memory to the file if it is chunk_period old."""
        now = self._clock()
        if self._pending and now - self._flushed_at >= self._chunk_period:
            self._writer.flush()
            self._flushed_at, self._pending = now, False

    @property
    def message_count(self) -> int:
        """Messages written so far."""
        return sum(self._counts)

    def close(self) -> None:
        """Write the last chunk, the summary and metadata.yaml; the bag is then finalised."""
        start = self._first_time or 0
        duration = max(0, self._last_time - start)
        information = {
            'version': ROSBAG2_VERSION,
            'storage_identifier': 'mcap',
            'relative_file_paths': [self.path.name],
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': self.message_count,
            'topics_with_message_count': [
                {'topic_metadata': topic, 'message_count': count}
                for topic, count in zip(self._topics, self._counts)
            ],
            'compression_format': '',
            'compression_mode': '',
            'files': [
                {
                    'path': self.path.name,
                    'starting_time': {'nanoseconds_since_epoch': start},
                    'duration': {'nanoseconds': duration},
                    'message_count': self.message_count,
                }
            ],
            'custom_data': self._run_metadata or None,
            'ros_distro': 'jazzy',
        }
        self._writer.add_metadata('rosbag2', {'serialized_metadata': yaml.safe_dump(information)})
        self._writer.finish()
        self._stream.close()
        temporary = self.directory / 'metadata.yaml.tmp'
        temporary.write_text(
            yaml.safe_dump({'rosbag2_bagfile_information': information}), encoding='utf-8'
        )
        temporary.replace(self.directory / 'metadata.yaml')


# ------------------------------------------------------------------------------ reading
@dataclass(frozen=True)
class TopicSummary:
    """A topic of a bag: its type and how many messages of it were read."""

    name: str
    msgtype: str
    count: int


def typestore_of_schemas(schemas: Iterable[tuple[str, str, bytes]]) -> Typestore:
    """A Jazzy type store with the message definitions a bag carries ((name, encoding,
    data) of its ros2msg schemas): a bag decodes as it was written, whatever the
    installed ywagon_msgs look like today."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types: dict[str, Any] = {}
    for name, encoding, data in schemas:
        if encoding == 'ros2msg' and name not in store.types:
            types.update(
                {
                    key: value
                    for key, value in get_types_from_msg(data.decode(), name).items()
                    if key not in store.types
                }
            )
    store.register(types)
    return store


class Recording:
    """A bag read whole: its topics, raw messages, run metadata, and whether it was finalised.

    path: the bag directory (or its MCAP file).  The file is read linearly, so a file
    whose writer was killed yields every message of its complete chunks; a torn last
    record is dropped and ``finalised`` is False.  Messages are decoded with the
    definitions the bag carries (store: another type store instead).  Raises BagError
    for a path that holds no MCAP file.
    """

    def __init__(self, path: str | Path, store: Typestore | None = None) -> None:
        path = Path(path)
        files = sorted(path.glob('*.mcap')) if path.is_dir() else [path]
        if not files or not files[0].is_file():
            raise BagError(f'no MCAP file in {path}')
        self.path = files[0]
        self.directory = self.path.parent
        self.run_metadata: dict[str, str] = {}
        self.truncated = False
        has_header = has_footer = False
        channels: dict[int, tuple[str, str]] = {}
        schemas: dict[int, Schema] = {}
        self._messages: list[tuple[str, int, bytes]] = []
        data = self.path.read_bytes()
        reader = StreamReader(io.BytesIO(data), skip_magic=False, emit_chunks=False)
        try:
            for record in reader.records:
                if isinstance(record, Message):
                    topic, _ = channels[record.channel_id]
                    self._messages.append((topic, record.log_time, record.data))
                elif isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    schema = schemas.get(record.schema_id)
                    channels[record.id] = (record.topic, schema.name if schema else '')
                elif isinstance(record, Metadata) and record.name == RUN_METADATA:
                    self.run_metadata = dict(record.metadata)
                elif isinstance(record, Footer):
                    has_footer = True
                elif isinstance(record, Header):
                    has_header = True
        except (McapError, EOFError, ValueError, KeyError, struct.error) as err:
            if not has_header:
                raise BagError(f'{self.path} is not a readable MCAP file: {err}') from err
            self.truncated = True  # the writer stopped inside a record (see above)
        self.finalised = has_footer and (self.directory / 'metadata.yaml').is_file()
        self.store = store or typestore_of_schemas(
            (schema.name, schema.encoding, schema.data) for schema in schemas.values()
        )
        counts: dict[str, int] = {}
        for topic, _, _ in self._messages:
            counts[topic] = counts.get(topic, 0) + 1
        self.topics = {
            topic: TopicSummary(topic, msgtype, counts.get(topic, 0))
            for topic, msgtype in channels.values()
        }

    def topic_named(self, relative: str) -> str | None:
        """The full name of the topic ending in /relative (e.g. 'servo_state'), if any."""
        matches = [
            name
            for name in self.topics
            if name == relative or name.endswith('/' + relative.lstrip('/'))
        ]
        return matches[0] if matches else None

    def raw(self, topic: str) -> Iterator[tuple[int, bytes]]:
        """(log time in ns, CDR bytes) of each message of a topic, in file order."""
        for name, log_time, data in self._messages:
            if name == topic:
                yield log_time, data

    def messages(self, topic: str) -> Iterator[tuple[int, Any]]:
        """(log time in ns, deserialized message) of each message of a topic, in file order."""
        if topic not in self.topics:
            raise BagError(f'no topic {topic!r} in {self.directory}; it has {sorted(self.topics)}')
        msgtype = self.topics[topic].msgtype
        for log_time, data in self.raw(topic):
            yield log_time, self.store.deserialize_cdr(data, msgtype)

    @property
    def duration(self) -> float:
        """Seconds from the first to the last log time (0 for an empty bag)."""
        if not self._messages:
            return 0.0
        times = [log_time for _, log_time, _ in self._messages]
        return (max(times) - min(times)) / NANOSECONDS_PER_SECOND

    def records(self, stream: str) -> 'RecordTable':
        """The servo ('servo') or plant ('truth') records of the run, batch topic preferred.

        Raises BagError if the bag has neither topic of the stream.
        """
        batch, single = RECORD_STREAMS[stream]
        batch_topic, single_topic = self.topic_named(batch), self.topic_named(single)
        if batch_topic is not None and self.topics[batch_topic].count:
            return RecordTable.from_batches(m for _, m in self.messages(batch_topic))
        if single_topic is not None:
            return RecordTable.from_messages(m for _, m in self.messages(single_topic))
        raise BagError(f'{self.directory} has no {batch} or {single} topic')


def message_fields(message: Any) -> list[str]:
    """The field names of a rosbags message, in definition order."""
    return [name for name in message.__dataclass_fields__ if name != '__msgtype__']


class RecordTable:
    """Per-cycle records as columns: a numpy array per field, one entry per record, in the
    order recorded, with ``stamp`` (ns, the header stamp) first."""

    def __init__(self, columns: dict[str, np.ndarray]) -> None:
        self.columns = columns
        self.fields = tuple(columns)

    @classmethod
    def from_batches(cls, batches: Iterable[Any]) -> 'RecordTable':
        """From batch messages: each array field is a column, concatenated."""
        parts: dict[str, list[np.ndarray]] = {}
        for batch in batches:
            for name in message_fields(batch):
                if name != 'header':
                    parts.setdefault(name, []).append(np.asarray(getattr(batch, name)))
        return cls({name: np.concatenate(arrays) for name, arrays in parts.items()})

    @classmethod
    def from_messages(cls, messages: Iterable[Any]) -> 'RecordTable':
        """From per-cycle messages: the header stamp and each field."""
        rows: dict[str, list[Any]] = {}
        for message in messages:
            rows.setdefault('stamp', []).append(time_to_ns(message.header.stamp))
            for name in message_fields(message):
                if name != 'header':
                    rows.setdefault(name, []).append(getattr(message, name))
        return cls({name: np.asarray(values) for name, values in rows.items()})

    def __len__(self) -> int:
        return len(self.columns['step']) if 'step' in self.columns else 0

    @property
    def steps(self) -> np.ndarray:
        """The step index of each record."""
        return self.columns['step'].astype(np.int64)

    def rows(self, defaults: dict[str, Any] | None = None) -> Iterator[Any]:
        """The records as named tuples (attributes named as the fields); defaults: values
        for fields a bag of an older message version does not have."""
        from collections import namedtuple

        missing = {
            name: value for name, value in (defaults or {}).items() if name not in self.columns
        }
        row_type = namedtuple('Record', self.fields + tuple(missing))
        columns = [column.tolist() for column in self.columns.values()]
        columns += [[value] * len(self) for value in missing.values()]
        for values in zip(*columns):
            yield row_type(*values)


@dataclass(frozen=True)
class StepCheck:
    """Step indices of a record stream: range, missing steps (in gaps) and duplicates."""

    count: int
    first: int | None
    last: int | None
    gaps: list[tuple[int, int]]  # (first missing, last missing) of each gap
    duplicates: int

    @property
    def missing(self) -> int:
        """Steps missing between first and last."""
        return sum(last - first + 1 for first, last in self.gaps)

    @property
    def complete(self) -> bool:
        """Every step from first to last once."""
        return not self.gaps and not self.duplicates


def check_steps(steps: np.ndarray) -> StepCheck:
    """Gaps and duplicates of a sequence of step indices (in recorded order)."""
    if steps.size == 0:
        return StepCheck(0, None, None, [], 0)
    unique = np.unique(steps)
    duplicates = int(steps.size - unique.size)
    jumps = np.flatnonzero(np.diff(unique) > 1)
    gaps = [(int(unique[i]) + 1, int(unique[i + 1]) - 1) for i in jumps]
    return StepCheck(int(steps.size), int(unique[0]), int(unique[-1]), gaps, duplicates)
