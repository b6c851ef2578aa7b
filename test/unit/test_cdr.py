"""The fast CDR layouts agree with rclpy's own serialization, both ways."""

from __future__ import annotations

import pytest
from hypothesis import given, strategies as st
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from ywagon_msgs.msg import (
    CurrentReference,
    EncoderSample,
    PlantTruth,
    PlantTruthBatch,
    ServoState,
    ServoStateBatch,
)

from ywagon_common.cdr import CdrColumns, CdrLayout

STAMPED = [EncoderSample, CurrentReference, ServoState, PlantTruth]
FLOATS = st.floats(allow_nan=False, allow_infinity=True, width=64)
STRATEGY = {
    'uint64': st.integers(0, 2**64 - 1),
    'int64': st.integers(-(2**63), 2**63 - 1),
    'uint32': st.integers(0, 2**32 - 1),
    'uint8': st.integers(0, 255),
    'boolean': st.booleans(),
    'double': FLOATS,
}
STAMP = st.integers(0, 2**31 - 1).flatmap(
    lambda sec: st.integers(0, 999_999_999).map(lambda ns: sec * 1_000_000_000 + ns)
)


def field_values(msg_type):
    """A strategy for every field after the stamp of msg_type, in order."""
    kinds = list(msg_type.get_fields_and_field_types().values())[1:]
    return st.tuples(*(STRATEGY[kind] for kind in kinds))


def as_message(msg_type, stamp_ns, values):
    """The message object with this stamp and these field values."""
    layout = CdrLayout(msg_type)
    message = msg_type(**dict(zip(layout.field_names, values)))
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    message.header.stamp.sec, message.header.stamp.nanosec = sec, nanosec
    return message


@pytest.mark.parametrize('msg_type', STAMPED, ids=lambda t: t.__name__)
@given(data=st.data())
def test_encode_is_what_rclpy_deserializes(msg_type, data):
    """rclpy reads back exactly the stamp and values we encoded."""
    stamp, values = data.draw(STAMP), data.draw(field_values(msg_type))
    raw = CdrLayout(msg_type).encode(stamp, *values)
    assert deserialize_message(raw, msg_type) == as_message(msg_type, stamp, values)


@pytest.mark.parametrize('msg_type', STAMPED, ids=lambda t: t.__name__)
@given(data=st.data())
def test_decode_reads_what_rclpy_serializes(msg_type, data):
    """Our decoder reads rclpy's serialized bytes, and its length matches ours."""
    stamp, values = data.draw(STAMP), data.draw(field_values(msg_type))
    layout = CdrLayout(msg_type)
    raw = serialize_message(as_message(msg_type, stamp, values))
    assert len(raw) == layout.size
    assert layout.decode(raw) == (stamp, *values)


@pytest.mark.parametrize('msg_type', STAMPED, ids=lambda t: t.__name__)
def test_payload_padded_to_four_bytes_takes_the_fixed_layout(msg_type, monkeypatch):
    """What another process's message arrives as -- the payload padded to a multiple of
    4 bytes (CurrentReference: 37 -> 40) -- is read by the fixed layout, not by rclpy."""
    layout = CdrLayout(msg_type)
    values = tuple(
        1 if kind != 'boolean' else True
        for kind in list(msg_type.get_fields_and_field_types().values())[1:]
    )
    raw = layout.encode(5_000_000_123, *values)
    padded = raw + bytes(-len(raw) % 4)

    def refuse(_raw):
        raise AssertionError('decoded by rclpy, not by the fixed layout')

    monkeypatch.setattr(layout, '_decode_general', refuse)
    assert layout.decode(padded) == (5_000_000_123, *values)
    assert deserialize_message(padded, msg_type) == as_message(msg_type, 5_000_000_123, values)


def test_non_empty_frame_id_falls_back_to_rclpy():
    """A message with a frame_id (another publisher's) still decodes correctly."""
    message = EncoderSample(step=7, ticks=-3, status=1)
    message.header.frame_id = 'scale'
    message.header.stamp.sec = 2
    assert CdrLayout(EncoderSample).decode(serialize_message(message)) == (
        2_000_000_000,
        7,
        -3,
        1,
        False,
        0.0,
        0,
        0.0,
    )


def test_clock_layout_has_no_header():
    """rosgraph_msgs/Clock starts with a Time: 4 + 8 bytes, read back by rclpy."""
    layout = CdrLayout(Clock)
    raw = layout.encode(1_000_420_000)
    assert layout.size == 12
    decoded = deserialize_message(raw, Clock)
    assert (decoded.clock.sec, decoded.clock.nanosec) == (1, 420_000)
    assert layout.decode(serialize_message(decoded)) == (1_000_420_000,)


def test_types_that_are_not_fixed_layouts_are_refused():
    """A message that does not start with a stamp, or has a string field, is refused."""
    with pytest.raises(TypeError, match='Header or a Time'):
        CdrLayout(String)


BATCHES = [ServoStateBatch, PlantTruthBatch]
BATCH_OF = [(ServoStateBatch, ServoState), (PlantTruthBatch, PlantTruth)]


def batch_columns(msg_type, count):
    """A strategy for the columns of a batch of count records, in field order."""
    kinds = [
        kind[len('sequence<') : -1]
        for kind in list(msg_type.get_fields_and_field_types().values())[1:]
    ]
    return st.tuples(*(st.lists(STRATEGY[kind], min_size=count, max_size=count) for kind in kinds))


@pytest.mark.parametrize('msg_type', BATCHES, ids=lambda t: t.__name__)
@given(data=st.data())
def test_batch_encoding_round_trips_through_rclpy(msg_type, data):
    """rclpy reads our batch columns back, and we read rclpy's, for 0 to 30 records."""
    count = data.draw(st.integers(0, 30))
    stamp, columns = data.draw(STAMP), data.draw(batch_columns(msg_type, count))
    layout = CdrColumns(msg_type)
    message = deserialize_message(layout.encode(stamp, columns), msg_type)
    assert message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec == stamp
    for name, column in zip(layout.field_names, columns):
        assert list(getattr(message, name)) == list(column), name
    decoded = layout.decode(serialize_message(message))
    assert decoded[0] == stamp
    for values, column in zip(decoded[1:], columns):
        assert values.tolist() == list(column)


@pytest.mark.parametrize('batch, record', BATCH_OF, ids=['ServoState', 'PlantTruth'])
def test_batch_has_a_column_for_every_field_of_its_record(batch, record):
    """The batch message mirrors the per-cycle one: a stamp column, then each field."""
    record_fields = list(record.get_fields_and_field_types().items())[1:]
    batch_fields = list(batch.get_fields_and_field_types().items())[1:]
    assert batch_fields[0] == ('stamp', 'sequence<int64>')
    assert batch_fields[1:] == [(name, f'sequence<{kind}>') for name, kind in record_fields]


def test_batch_with_a_frame_id_decodes():
    """A batch from another publisher, with a frame_id, still decodes (offsets shift)."""
    message = PlantTruthBatch(step=[3, 4], position=[0.1, 0.2])
    message.header.frame_id = 'rig'
    decoded = CdrColumns(PlantTruthBatch).decode(serialize_message(message))
    names = CdrColumns(PlantTruthBatch).field_names
    assert decoded[1 + names.index('step')].tolist() == [3, 4]
    assert decoded[1 + names.index('position')].tolist() == [0.1, 0.2]


@pytest.mark.parametrize('batch, record', BATCH_OF, ids=['ServoState', 'PlantTruth'])
@given(data=st.data())
def test_batch_rows_are_the_per_cycle_records(batch, record, data):
    """decode_records of a batch gives what decode gives for each message alone, as
    records named stamp_ns and the message's fields."""
    rows = data.draw(st.lists(st.tuples(STAMP, field_values(record)), min_size=1, max_size=8))
    single = CdrLayout(record)
    expected = [single.decode(single.encode(stamp, *values)) for stamp, values in rows]
    columns = tuple(zip(*((stamp, *values) for stamp, values in rows)))
    layout = CdrColumns(batch)
    decoded = layout.decode_records(layout.encode(rows[-1][0], columns))
    assert [tuple(row) for row in decoded] == expected
    assert decoded[0]._fields == ('stamp_ns',) + single.field_names
    assert all(type(a) is type(b) for a, b in zip(decoded[0], expected[0]))


def test_batch_without_a_stamp_column_is_refused():
    """A batch type must start with a Header and an int64[] stamp."""
    with pytest.raises(TypeError, match='int64\\[\\] stamp'):
        CdrColumns(ServoState)
