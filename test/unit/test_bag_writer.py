"""BagWriter and Recording without ROS: chunks reach the file on time, a file without
its summary reads up to its last chunk, step checks."""

from __future__ import annotations

import numpy as np
import pytest

from tpsys_host.bags import BagError, BagWriter, Recording, check_steps, ywagon_typestore

STORE = ywagon_typestore()


class FakeClock:
    """A monotonic clock the test advances (s)."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def pressure_message(stamp_ns: int, value: float) -> bytes:
    """A serialized sensor_msgs/FluidPressure."""
    msgtype = STORE.types['sensor_msgs/msg/FluidPressure']
    header = STORE.types['std_msgs/msg/Header'](
        stamp=STORE.types['builtin_interfaces/msg/Time'](
            sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9
        ),
        frame_id='',
    )
    message = msgtype(header=header, fluid_pressure=value, variance=0.0)
    return bytes(STORE.serialize_cdr(message, 'sensor_msgs/msg/FluidPressure'))


def test_chunks_reach_the_file_every_chunk_period(tmp_path):
    """Before chunk_period has passed the messages wait in memory; after it, a reader of
    the unfinished file sees them all (not finalised); close() finalises it."""
    clock = FakeClock()
    writer = BagWriter(
        tmp_path / 'bag', STORE, run_metadata={'clock_mode': 'sim'}, chunk_period=0.5, clock=clock
    )
    channel = writer.add_topic('/ywagon/air_pressure', 'sensor_msgs/msg/FluidPressure')
    for index in range(10):
        writer.write(channel, 1_000_000_000 + index, pressure_message(index, 6e5 + index))
    clock.now = 0.4
    writer.flush_if_due()
    assert '/ywagon/air_pressure' not in Recording(tmp_path / 'bag').topics
    clock.now = 0.5
    writer.flush_if_due()
    unfinished = Recording(tmp_path / 'bag')
    assert unfinished.topics['/ywagon/air_pressure'].count == 10
    assert not unfinished.finalised and unfinished.run_metadata == {'clock_mode': 'sim'}
    writer.close()
    finished = Recording(tmp_path / 'bag')
    assert finished.finalised and (tmp_path / 'bag' / 'metadata.yaml').is_file()
    values = [m.fluid_pressure for _, m in finished.messages('/ywagon/air_pressure')]
    assert values == [6e5 + index for index in range(10)]


def test_a_torn_file_reads_up_to_its_last_whole_chunk(tmp_path):
    """A file cut in the middle of a chunk (a kill during a write): the earlier chunks'
    messages are read, the file is marked truncated and not finalised."""
    clock = FakeClock()
    writer = BagWriter(tmp_path / 'bag', STORE, chunk_period=0.5, clock=clock)
    channel = writer.add_topic('/p', 'sensor_msgs/msg/FluidPressure')
    sizes = []
    for chunk in range(3):
        for index in range(5):
            writer.write(channel, chunk * 10 + index, pressure_message(index, float(chunk)))
        clock.now += 0.5
        writer.flush_if_due()
        sizes.append(writer.path.stat().st_size)
    data = writer.path.read_bytes()
    writer.path.write_bytes(data[: (sizes[1] + sizes[2]) // 2])  # inside the third chunk
    torn = Recording(tmp_path / 'bag')
    assert torn.truncated and not torn.finalised
    assert torn.topics['/p'].count == 10


def test_an_existing_bag_directory_is_refused(tmp_path):
    """A recording never overwrites one."""
    (tmp_path / 'bag').mkdir()
    with pytest.raises(BagError, match='already exists'):
        BagWriter(tmp_path / 'bag', STORE)


def test_step_check_finds_gaps_and_duplicates():
    """Gaps as (first, last) missing, duplicates counted, order does not matter."""
    check = check_steps(np.array([0, 1, 2, 5, 6, 6, 9, 3]))
    assert check.gaps == [(4, 4), (7, 8)] and check.missing == 3
    assert check.duplicates == 1 and not check.complete
    assert check_steps(np.arange(5)).complete
