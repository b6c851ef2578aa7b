"""rosbag2 (MCAP) recordings: complete, readable by three readers, the bag tool on them,
and what survives an interrupted recording."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader

from ros_support import INSTALL
from tpsys_host.bag_tool import info_text
from tpsys_host.bags import Recording, check_steps
from tpsys_host.scenario import servo_record_bytes, truth_record_bytes

BIN = INSTALL / 'tpsys_host' / 'lib' / 'tpsys_host'
ORCHESTRATE, BAG = BIN / 'orchestrate', BIN / 'bag'

pytestmark = pytest.mark.graph


def digest_of(rows, pack, first: int, last: int) -> str:
    """SHA-256 of the packed records with first <= step <= last, in order."""
    import hashlib

    digest = hashlib.sha256()
    for row in rows:
        if first <= row.step <= last:
            digest.update(pack(row))
    return digest.hexdigest()


@pytest.fixture(scope='module')
def recorded_run(tmp_path_factory):
    """The smoke scenario through the graph with --record (the per-cycle topics too)."""
    tmp_path = tmp_path_factory.mktemp('record')
    bag, results = tmp_path / 'bag', tmp_path / 'results.json'
    completed = subprocess.run(
        [
            str(ORCHESTRATE),
            '--scenario',
            'smoke',
            '--record',
            str(bag),
            '--record-topics',
            'servo_state_batch,plant_truth_batch,servo_state,servo_status,'
            'move_command,air_pressure,/diagnostics',
            '--results',
            str(results),
            '--log-dir',
            str(tmp_path / 'logs'),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert completed.returncode == 0, completed.stdout + completed.stderr
    return bag, json.loads(results.read_text())['results']


def test_recorded_bag_holds_every_record_of_the_run(recorded_run):
    """Every servo and plant record of the scenario is in the bag, bit for bit, and it
    is finalised."""
    bag, results = recorded_run
    recording = Recording(bag)
    assert recording.finalised and not recording.truncated
    first, last = results['first_step'], results['last_step']
    servo, truth = recording.records('servo'), recording.records('truth')
    for table in (servo, truth):
        check = check_steps(table.steps)
        assert check.complete and check.first == 0 and check.last >= last
    assert digest_of(servo.rows(), servo_record_bytes, first, last) == results['servo_digest']
    assert digest_of(truth.rows(), truth_record_bytes, first, last) == results['truth_digest']
    commands = [m for _, m in recording.messages('/ywagon/move_command')]
    assert [c.move_id for c in commands] == [1]
    # the per-cycle topic is best effort (a live view): what came is the batches' records
    rows = {row.step: row for row in servo.rows()}
    per_cycle = [m for _, m in recording.messages('/ywagon/servo_state')]
    assert len(per_cycle) > last // 2
    assert [m.step for m in per_cycle] == sorted(m.step for m in per_cycle)
    for message in per_cycle[::50]:
        assert message.current_command == rows[message.step].current_command


def test_recorded_bag_reads_with_the_mcap_and_rosbags_libraries(recorded_run):
    """The MCAP file decodes with the mcap library's own ROS 2 decoder (ros2msg schemas),
    and the bag opens with rosbags' rosbag2 reader (metadata.yaml) with the same counts."""
    bag, _ = recorded_run
    (mcap_file,) = bag.glob('*.mcap')
    with open(mcap_file, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        encodings = {s.encoding for s in summary.schemas.values()}
        decoded = next(
            m for _, _, _, m in reader.iter_decoded_messages(topics=['/ywagon/servo_state_batch'])
        )
    assert encodings == {'ros2msg'}
    assert len(decoded.step) > 0 and decoded.header.stamp.sec >= 1
    recording = Recording(bag)
    with Reader(bag) as rosbags_reader:
        counts = {c.topic: c.msgcount for c in rosbags_reader.connections}
    assert counts == {name: topic.count for name, topic in recording.topics.items()}


def test_bag_info_names_topics_counts_and_completeness(recorded_run):
    """bag info: finalised, each topic with its type and count, the record streams complete."""
    bag, results = recorded_run
    completed = subprocess.run(
        [str(BAG), 'info', str(bag)], capture_output=True, text=True, timeout=60
    )
    assert completed.returncode == 0, completed.stderr
    text = completed.stdout
    assert 'finalised' in text and 'NOT finalised' not in text
    assert 'scenario smoke' in text and 'rig air_y' in text
    line = next(li for li in text.splitlines() if li.startswith('/ywagon/servo_state_batch'))
    assert 'ywagon_msgs/msg/ServoStateBatch' in line and line.endswith('complete')
    assert f"steps 0..{results['last_step']}" in text or 'steps 0..' in line


def test_bag_metrics_equal_what_the_run_reported(recorded_run, tmp_path):
    """bag metrics recomputes every move's metrics from the recording alone: equal to the
    run's own results, field for field, and its digests too."""
    bag, results = recorded_run
    out = tmp_path / 'metrics.json'
    completed = subprocess.run(
        [str(BAG), 'metrics', str(bag), '--json', str(out)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert completed.returncode == 0, completed.stderr
    recomputed = json.loads(out.read_text())
    assert recomputed['moves'] == results['moves']
    assert recomputed['servo_digest'] == results['servo_digest']
    assert 'move' in completed.stdout and 'settle' in completed.stdout


def test_bag_plot_writes_a_png(recorded_run, tmp_path):
    """bag plot: a PNG of position, tracking error and current."""
    bag, _ = recorded_run
    out = tmp_path / 'run.png'
    completed = subprocess.run(
        [str(BAG), 'plot', str(bag), str(out)], capture_output=True, text=True, timeout=120
    )
    assert completed.returncode == 0, completed.stderr
    assert out.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and out.stat().st_size > 20_000


def test_bag_export_writes_a_csv_per_topic_with_a_row_per_record(recorded_run, tmp_path):
    """bag export: one CSV per topic, a time column and one column per field; the batch
    topics have one row per record, in step order."""
    bag, _ = recorded_run
    completed = subprocess.run(
        [str(BAG), 'export', str(bag), str(tmp_path / 'csv')],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert completed.returncode == 0, completed.stderr
    recording = Recording(bag)
    with open(tmp_path / 'csv' / 'ywagon__servo_state_batch.csv', encoding='utf-8') as stream:
        rows = list(csv.DictReader(stream))
    table = recording.records('servo')
    assert [int(row['step']) for row in rows] == table.steps.tolist()
    assert set(table.fields) <= set(rows[0]) and 'time' in rows[0]
    assert float(rows[5]['current_command']) == table.columns['current_command'][5]
    written = {path.name for path in (tmp_path / 'csv').iterdir()}
    assert {'ywagon__move_command.csv', 'diagnostics.csv'} <= written


def test_bag_tool_refuses_a_directory_without_a_bag(tmp_path):
    """A clear error, exit code 2, for a path that holds no MCAP file."""
    completed = subprocess.run(
        [str(BAG), 'info', str(tmp_path)], capture_output=True, text=True, timeout=60
    )
    assert completed.returncode == 2 and 'no MCAP file' in completed.stderr


# --------------------------------------------------------------------- interrupted recordings
def _children(pid: int) -> list[int]:
    """PIDs of a process's children (Linux /proc)."""
    children = []
    for task in Path(f'/proc/{pid}/task').iterdir():
        text = (task / 'children').read_text().split()
        children.extend(int(child) for child in text)
    return children


def _recorder_pid(orchestrator: subprocess.Popen, timeout: float = 60.0) -> int:
    """The recorder process the orchestrator started."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for child in _children(orchestrator.pid):
            command = Path(f'/proc/{child}/cmdline').read_bytes()
            if b'tpsys_host/recorder' in command:
                return child
        time.sleep(0.05)
    raise AssertionError('the orchestrator started no recorder')


def _wait_for_records(bag: Path, seconds: float, timeout: float = 120.0) -> None:
    """Until the bag's file holds at least `seconds` of servo records (the run is going)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        files = list(bag.glob('*.mcap'))
        if files and files[0].stat().st_size > 0:
            try:
                records = Recording(bag).records('servo')
                if len(records) and records.steps.max() * 420e-6 >= seconds:
                    return
            except ValueError:
                pass
        time.sleep(0.1)
    raise AssertionError(f'no {seconds} s of records in {bag} within {timeout} s')


def _start_recorded_run(tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    bag = tmp_path / 'bag'
    process = subprocess.Popen(
        [
            str(ORCHESTRATE),
            '--scenario',
            'seed_steps',
            '--record',
            str(bag),
            '--log-dir',
            str(tmp_path / 'logs'),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    return process, bag


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_run_leaves_a_finalised_bag(tmp_path, sig):
    """SIGINT or SIGTERM to the orchestrator mid-run: the nodes stop, the bag is finalised
    (summary, metadata.yaml) and holds every record up to the interruption."""
    process, bag = _start_recorded_run(tmp_path)
    try:
        _wait_for_records(bag, 0.5)
        process.send_signal(sig)
        output, _ = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode != 0 and 'interrupted' in output, output
    recording = Recording(bag)
    assert recording.finalised and not recording.truncated
    for stream in ('servo', 'truth'):
        check = check_steps(recording.records(stream).steps)
        assert check.complete and check.first == 0 and check.last * 420e-6 >= 0.5, check
    assert 'NOT finalised' not in info_text(recording)


def test_a_killed_recorder_leaves_every_chunk_written_before(tmp_path):
    """SIGKILL of the recorder mid-run: the MCAP file has no summary, but it still gives
    every message that was in the file before the kill, with complete steps from the
    first; bag info says the file was not finalised (BagWriter's unit test shows the
    chunks reach the file every chunk_period)."""
    process, bag = _start_recorded_run(tmp_path)
    try:
        recorder = _recorder_pid(process)
        _wait_for_records(bag, 1.0)
        before = Recording(bag).records('servo').steps.max()
        os.kill(recorder, signal.SIGKILL)
        output, _ = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert 'recorder died' in output, output
    recording = Recording(bag)
    assert not recording.finalised
    check = check_steps(recording.records('servo').steps)
    assert check.complete and check.first == 0 and check.last >= before, check
    assert 'NOT finalised' in info_text(recording)
