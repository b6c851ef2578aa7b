"""Fast CDR encoding of the per-cycle messages, for publishing and taking them raw.

rclpy converts a message between Python and C field by field on every publish and
take: about 10 us for EncoderSample, 20 us for ServoState, several times per 420 us
period.  The per-cycle messages are a std_msgs/Header (or a builtin_interfaces/Time)
followed by fixed-size fields, so their serialized form (XCDR1, little endian, what
rmw_fastrtps exchanges) is a fixed layout when frame_id is empty -- which it is for
everything the ywagon nodes publish.  CdrLayout packs and unpacks that layout with one
struct call.  Between processes Fast DDS delivers the payload padded to a multiple of
4 bytes (CurrentReference: 37 bytes sent, 40 taken; measured), which the fixed layout
reads as well.  A message with a non-empty frame_id (from some other publisher) is
decoded by rclpy instead, so any valid message is understood.

The layout is derived from the message class's own field list, and the tests compare
it with rclpy's serialization.
"""

from __future__ import annotations

import array
import struct
from collections import namedtuple
from collections.abc import Sequence
from typing import Any

import numpy as np

from ywagon_common.timebase import NANOSECONDS_PER_SECOND, time_to_ns

#: ROS primitive type -> struct code (CDR aligns each primitive to its size).
_CODES = {
    'boolean': '?',
    'octet': 'B',
    'byte': 'B',
    'uint8': 'B',
    'int8': 'b',
    'char': 'B',
    'uint16': 'H',
    'int16': 'h',
    'uint32': 'I',
    'int32': 'i',
    'uint64': 'Q',
    'int64': 'q',
    'float': 'f',
    'float32': 'f',
    'double': 'd',
    'float64': 'd',
}
#: The 4-byte encapsulation header of XCDR1 little endian (0x00 0x01 0x00 0x00).
_ENCAPSULATION = 0x0100
_HEADER_TYPES = ('std_msgs/Header', 'std_msgs/msg/Header')
_TIME_TYPES = ('builtin_interfaces/Time', 'builtin_interfaces/msg/Time')


class CdrLayout:
    """Encoder and decoder of one message type: a stamp, then fixed-size fields.

    msg_type: a ROS message class whose first field is a std_msgs/Header or a
    builtin_interfaces/Time and whose other fields are primitives.  Values are passed in
    the message's field order; the stamp is an integer number of ns.
    """

    def __init__(self, msg_type: type) -> None:
        fields = list(msg_type.get_fields_and_field_types().items())
        first_name, first_type = fields[0]
        if first_type in _HEADER_TYPES:
            prefix, offset, self._header = 'iII1s', 13, True  # sec, nanosec, len 1, NUL
        elif first_type in _TIME_TYPES:
            prefix, offset, self._header = 'iI', 8, False
        else:
            raise TypeError(f'{msg_type.__name__} does not start with a Header or a Time')
        codes = []
        for name, kind in fields[1:]:
            if kind not in _CODES:
                raise TypeError(f'{msg_type.__name__}.{name} ({kind}) is not a primitive')
            code = _CODES[kind]
            size = struct.calcsize(code)
            padding = -offset % size
            codes.append('x' * padding + code)
            offset += padding + size
        self.msg_type = msg_type
        self.field_names = tuple(name for name, _ in fields[1:])
        self._struct = struct.Struct('<I' + prefix + ''.join(codes))
        self._stamp_field = first_name
        #: the lengths of a message with an empty frame_id: as encoded, and as taken
        #: from another process (padded to a multiple of 4 bytes)
        self._fixed_sizes = {self._struct.size, self._struct.size + -self._struct.size % 4}

    @property
    def size(self) -> int:
        """Length of an encoded message with an empty frame_id, in bytes."""
        return self._struct.size

    def encode(self, stamp_ns: int, *values: Any) -> bytes:
        """Serialized message: the stamp (ns) and the field values (frame_id empty)."""
        seconds, nanoseconds = divmod(stamp_ns, NANOSECONDS_PER_SECOND)
        if self._header:
            return self._struct.pack(_ENCAPSULATION, seconds, nanoseconds, 1, b'', *values)
        return self._struct.pack(_ENCAPSULATION, seconds, nanoseconds, *values)

    def decode(self, raw: bytes) -> tuple:
        """(stamp_ns, field values...) of a serialized message of this type."""
        if len(raw) in self._fixed_sizes and (not self._header or raw[12] == 1):
            unpacked = self._struct.unpack_from(raw)
            start = 5 if self._header else 3
            return (unpacked[1] * NANOSECONDS_PER_SECOND + unpacked[2], *unpacked[start:])
        return self._decode_general(raw)

    def _decode_general(self, raw: bytes) -> tuple:
        from rclpy.serialization import deserialize_message

        message = deserialize_message(raw, self.msg_type)
        stamp = message.header.stamp if self._header else getattr(message, self._stamp_field)
        return (time_to_ns(stamp), *(getattr(message, name) for name in self.field_names))


#: ROS primitive type -> (array module typecode, numpy dtype) for sequences.
_SEQUENCE_CODES = {
    'boolean': ('B', '?'),
    'uint8': ('B', 'u1'),
    'octet': ('B', 'u1'),
    'int8': ('b', 'i1'),
    'uint16': ('H', '<u2'),
    'int16': ('h', '<i2'),
    'uint32': ('I', '<u4'),
    'int32': ('i', '<i4'),
    'uint64': ('Q', '<u8'),
    'int64': ('q', '<i8'),
    'float': ('f', '<f4'),
    'double': ('d', '<f8'),
}
_SEQUENCE_PREFIX = 'sequence<'


class CdrColumns:
    """Encoder and decoder of a batch message: a std_msgs/Header, then sequences of primitives.

    Each column is encoded with the array module and decoded with numpy.frombuffer, so a
    batch of many records costs about as much as one record.  Columns are passed and
    returned in the message's field order.  The first column is ``int64[] stamp`` (ns);
    when the others mirror the fields of a per-cycle message (as in ywagon_msgs), a row
    from decode_records equals CdrLayout.decode of that per-cycle message.
    """

    def __init__(self, msg_type: type) -> None:
        fields = list(msg_type.get_fields_and_field_types().items())
        if fields[0][1] not in _HEADER_TYPES or fields[1] != ('stamp', 'sequence<int64>'):
            raise TypeError(
                f'{msg_type.__name__} does not start with a Header and an int64[] stamp'
            )
        self._codes = []
        for name, kind in fields[1:]:
            element = (
                kind[len(_SEQUENCE_PREFIX) : -1] if kind.startswith(_SEQUENCE_PREFIX) else None
            )
            if element not in _SEQUENCE_CODES:
                raise TypeError(
                    f'{msg_type.__name__}.{name} ({kind}) is not a sequence of a primitive type'
                )
            typecode, dtype = _SEQUENCE_CODES[element]
            self._codes.append((typecode, np.dtype(dtype)))
        self.msg_type = msg_type
        self.field_names = tuple(name for name, _ in fields[1:])
        #: A named tuple of one row, stamp_ns first (the stamp column), what
        #: decode_records returns.
        self.record_type = namedtuple(
            f'{msg_type.__name__}Record', ('stamp_ns',) + self.field_names[1:]
        )

    def encode(self, stamp_ns: int, columns: Sequence[Sequence[Any]]) -> bytes:
        """Serialized batch: the header stamp (ns, empty frame_id) and one value list per field."""
        seconds, nanoseconds = divmod(stamp_ns, NANOSECONDS_PER_SECOND)
        parts = [struct.pack('<IiII', _ENCAPSULATION, seconds, nanoseconds, 1), b'\0']
        offset = 13
        for (typecode, dtype), values in zip(self._codes, columns, strict=True):
            padding = -offset % 4
            count = len(values)
            parts.append(b'\0' * padding + struct.pack('<I', count))
            offset += padding + 4
            if count:
                padding = -offset % dtype.itemsize
                data = array.array(typecode, values).tobytes()
                parts.append(b'\0' * padding + data)
                offset += padding + len(data)
        return b''.join(parts)

    def decode(self, raw: bytes) -> tuple:
        """(stamp_ns, one numpy array per field) of a serialized batch."""
        seconds, nanoseconds, name_length = struct.unpack_from('<iII', raw, 4)
        offset = 12 + name_length  # payload offset after the frame_id's characters
        columns = []
        for _, dtype in self._codes:
            offset += -offset % 4
            (count,) = struct.unpack_from('<I', raw, offset + 4)
            offset += 4
            if count:
                offset += -offset % dtype.itemsize
            columns.append(np.frombuffer(raw, dtype, count, offset + 4))
            offset += count * dtype.itemsize
        return (seconds * NANOSECONDS_PER_SECOND + nanoseconds, *columns)

    def decode_records(self, raw: bytes) -> list[tuple]:
        """The rows of a serialized batch as record_type named tuples (Python scalars)."""
        columns = self.decode(raw)[1:]
        return list(map(self.record_type._make, zip(*(column.tolist() for column in columns))))
