"""rosbag2 (MCAP) recordings: complete, readable by two libraries, and regression bags."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from ros_support import INSTALL
from tpsys_host.bags import read_messages, ywagon_typestore
from tpsys_host.rigs import load_rig, rig_file, scenario_file
from tpsys_host.scenario import load_scenario, servo_record_bytes, truth_record_bytes
from tpsys_host.simulation import simulate

DATA = Path(__file__).resolve().parent / 'data'
ORCHESTRATE = INSTALL / 'tpsys_host' / 'lib' / 'tpsys_host' / 'orchestrate'
REGRESSION_CASES = [('air_y', 'smoke'), ('ball_y', 'smoke'), ('air_y', 'air_loss')]
RERECORD = 'scripts/record_regression_bags.sh'


def digest_of(records, pack, first: int, last: int) -> str:
    """SHA-256 of the packed records with first <= step <= last, in order."""
    import hashlib
    digest = hashlib.sha256()
    for record in records:
        if first <= record.step <= last:
            digest.update(pack(record))
    return digest.hexdigest()


@pytest.fixture(scope='module')
def store():
    """The rosbags type store with ywagon_msgs registered."""
    return ywagon_typestore()


@pytest.fixture(scope='module')
def recorded_run(tmp_path_factory):
    """The smoke scenario through the graph with --record."""
    tmp_path = tmp_path_factory.mktemp('record')
    bag, results = tmp_path / 'bag', tmp_path / 'results.json'
    completed = subprocess.run([str(ORCHESTRATE), '--scenario', 'smoke', '--record', str(bag),
                                '--results', str(results), '--log-dir', str(tmp_path / 'logs')],
                               capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stdout + completed.stderr
    return bag, json.loads(results.read_text())['results']


@pytest.mark.graph
def test_recorded_bag_holds_every_sample_of_the_run(recorded_run, store):
    """Every ServoState and PlantTruth of the scenario is in the bag, bit for bit."""
    bag, results = recorded_run
    first, last = results['first_step'], results['last_step']
    states = [m for _, m in read_messages(bag, '/ywagon/servo_state', store)]
    truths = [m for _, m in read_messages(bag, '/ywagon/plant_truth', store)]
    steps = [m.step for m in states if first <= m.step <= last]
    assert steps == list(range(first, last + 1))
    assert digest_of(states, servo_record_bytes, first, last) == results['servo_digest']
    assert digest_of(truths, truth_record_bytes, first, last) == results['truth_digest']
    commands = [m for _, m in read_messages(bag, '/ywagon/move_command', store)]
    assert [c.move_id for c in commands] == [1]


@pytest.mark.graph
def test_recorded_bag_is_standard_mcap(recorded_run):
    """The MCAP file decodes with the mcap library's own ROS 2 decoder (ros2msg schemas)."""
    bag, _ = recorded_run
    (mcap_file,) = bag.glob('*.mcap')
    with open(mcap_file, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        encodings = {s.encoding for s in summary.schemas.values()}
        decoded = next(m for _, c, _, m in reader.iter_decoded_messages(
            topics=['/ywagon/encoder']))
    assert encodings == {'ros2msg'}
    assert decoded.ticks > 0 and decoded.header.stamp.sec >= 1


@pytest.mark.parametrize('rig, scenario', REGRESSION_CASES)
def test_regression_bag_matches_the_cores(rig, scenario, store):
    """The committed recording equals a fresh in-process run, every field of every step."""
    bag = DATA / f'{rig}_{scenario}'
    run = simulate(load_rig(rig_file(rig)), load_scenario(scenario_file(scenario)),
                   keep_records=True)
    last = run.result.last_step
    expected = {r.step: r for r in run.servo_records if r.step <= last}
    recorded = {m.step: m for _, m in read_messages(bag, '/ywagon/servo_state', store)
                if m.step <= last}
    assert sorted(recorded) == sorted(expected), f'steps differ; if intended, run {RERECORD}'
    for step in sorted(expected):
        if servo_record_bytes(recorded[step]) != servo_record_bytes(expected[step]):
            differing = [name for name in ('reference_position', 'measured_position',
                                           'estimated_velocity', 'current_command')
                         if getattr(recorded[step], name) != getattr(expected[step], name)]
            pytest.fail(f'{bag.name}: servo state differs from step {step} on ({differing}); '
                        f'if the change is intended, re-record with {RERECORD}')
    truths = {m.step: m for _, m in read_messages(bag, '/ywagon/plant_truth', store)}
    for record in run.truth_records:
        if record.step <= last:
            assert truth_record_bytes(truths[record.step]) == truth_record_bytes(record), \
                f'{bag.name}: plant truth differs at step {record.step}; re-record with {RERECORD}'
