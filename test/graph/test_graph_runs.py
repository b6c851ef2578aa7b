"""Whole-graph tests through the orchestrator: three node processes over real DDS."""

from __future__ import annotations

import json
import re
import math
import os
import subprocess
import sys

import pytest

from ros_support import INSTALL
from tpsys_host.orchestrator import REALTIME_PRIORITY, loop_cpus
from tpsys_host.rigs import load_rig, rig_file, scenario_file
from tpsys_host.scenario import load_scenario
from tpsys_host.simulation import simulate

ORCHESTRATE = INSTALL / 'tpsys_host' / 'lib' / 'tpsys_host' / 'orchestrate'

pytestmark = pytest.mark.graph


def orchestrate(tmp_path, name: str, *arguments: str) -> tuple[int, dict, str]:
    """Run the orchestrator; return its exit code, its results JSON and its output."""
    results = tmp_path / f'{name}.json'
    completed = subprocess.run(
        [
            str(ORCHESTRATE),
            '--results',
            str(results),
            '--log-dir',
            str(tmp_path / name),
            '--timeout',
            '240',
            *arguments,
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    output = completed.stdout + completed.stderr
    summary = json.loads(results.read_text()) if results.exists() else {}
    return completed.returncode, summary, output


@pytest.fixture(scope='module')
def two_sim_runs(tmp_path_factory):
    """The smoke scenario on the air rig, twice, in sim mode."""
    tmp_path = tmp_path_factory.mktemp('sim')
    return [orchestrate(tmp_path, f'run{i}', '--scenario', 'smoke') for i in (1, 2)]


def test_sim_run_completes_and_settles(two_sim_runs):
    """A 10 mm move through the graph completes, settles, and has plausible metrics."""
    code, summary, output = two_sim_runs[0]
    assert code == 0, output
    assert summary['exit_codes'] == {'host': 0, 'servo': 0, 'plant': 0}
    results = summary['results']
    assert results['ok'] and results['data_gaps'] == 0
    (move,) = results['moves']
    assert math.isclose(move['target_position'] - move['start_position'], 0.01, abs_tol=1e-12)
    assert move['settled']
    assert 0.0 <= move['settling_time'] < 0.15
    # A few um at most: the encoder has 0.5 um counts, the move is gentle.
    assert 0.0 <= move['overshoot'] < 20e-6 and 0.0 <= move['undershoot'] < 20e-6
    assert 0.0 < move['position_error']['rms'] <= move['position_error']['peak'] < 50e-6
    assert move['reference_duration'] > 0.05
    assert 'move' in output and 'ok in' in output  # the table and the verdict are printed


def test_two_sim_runs_are_bit_identical(two_sim_runs):
    """Two sim-clock runs of the same scenario give bit-identical signals and metrics."""
    (_, first, _), (_, second, _) = two_sim_runs
    assert first['results']['servo_digest'] == second['results']['servo_digest']
    assert first['results']['truth_digest'] == second['results']['truth_digest']
    assert first['results']['moves'] == second['results']['moves']
    assert first['ros_domain_id'] != 0


def test_graph_equals_in_process_loop(two_sim_runs):
    """The cores looped in-process give the same signals as the graph in sim mode."""
    _, summary, _ = two_sim_runs[0]
    run = simulate(load_rig(rig_file('air_y')), load_scenario(scenario_file('smoke')))
    assert run.result.servo_digest == summary['results']['servo_digest']
    assert run.result.truth_digest == summary['results']['truth_digest']
    assert run.result.last_step == summary['results']['last_step']
    assert [m.as_dict() for m in run.result.moves] == summary['results']['moves']


def test_an_air_supply_loss_is_stopped_in_the_graph_as_in_process(tmp_path):
    """air_loss (thesis §8.2): the scenario's FaultCommand cuts the supply at full speed,
    the servo detects it from the plant's air_pressure readings and stops the wagon.  The
    graph equals the in-process loop bit for bit, the fault's step included (what the
    stop does is checked on the in-process loop: test_fault_scenarios)."""
    code, summary, output = orchestrate(tmp_path, 'air_loss', '--scenario', 'air_loss')
    assert code == 0, output
    results = summary['results']
    run = simulate(load_rig(rig_file('air_y')), load_scenario(scenario_file('air_loss')))
    assert results['ok'] and run.result.ok, output
    assert results['servo_fault_step'] == run.result.servo_fault_step is not None
    assert results['servo_digest'] == run.result.servo_digest
    assert results['truth_digest'] == run.result.truth_digest
    assert results['last_step'] == run.result.last_step
    assert results['moves'] == []  # the move was interrupted: no metrics
    assert 'servo fault at step' in output


def wall_smoke(tmp_path) -> str:
    """The smoke scenario's move with a hold of a second, for the wall clock: the run's
    verdict fails a host that runs over 20 % of the periods late, and in the smoke
    scenario's quarter second one stall of some 70 ms on the shared host does that (seen
    once in a CI run: 159 of 642 periods late, and 20 of 20 passes alone after it)."""
    scenario = tmp_path / 'wall_smoke.yaml'
    scenario.write_text('name: wall_smoke\nstart_time: 0.05\nmoves:\n  - {by: 0.01, hold: 1.0}\n')
    return str(scenario)


def test_wall_clock_run_completes(tmp_path):
    """In wall-clock mode the same move runs in real time and settles."""
    code, summary, output = orchestrate(
        tmp_path, 'wall', '--scenario', wall_smoke(tmp_path), '--clock', 'wall'
    )
    assert code == 0, output
    plant_cpu = loop_cpus()['plant']
    if plant_cpu is not None:  # pinned by default; the host shares the plant's CPU
        for node in ('plant', 'host'):
            ready = (tmp_path / 'wall' / f'{node}.err').read_text()
            assert f'on CPUs [{plant_cpu}]' in ready, node
    # (the answer time joins the line once the plant has sent a /diagnostics report: 1 s)
    assert re.search(r'wall clock: \d+ of \d+ periods late \([\d.]+ %\), \d+ missed', output)
    (move,) = summary['results']['moves']
    # Real time on a shared 2-core machine: late and missed cycles degrade the loop, so
    # only check that the move is executed and the wagon comes to rest near the target.
    assert move['settled'] and move['overshoot'] < 0.5e-3


def realtime_permitted() -> bool:
    """Whether this user may give a process SCHED_FIFO (tried on a short-lived child)."""
    probe = subprocess.run(
        [
            sys.executable,
            '-c',
            'import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))',
        ],
        capture_output=True,
    )
    return probe.returncode == 0


def test_realtime_wall_clock_run_gives_plant_and_servo_fifo_priority(tmp_path):
    """--realtime: plant and servo run SCHED_FIFO, each on a CPU of its own (their ready
    lines say so)."""
    if not realtime_permitted():
        pytest.skip('SCHED_FIFO not permitted here')
    code, summary, output = orchestrate(
        tmp_path, 'realtime', '--scenario', wall_smoke(tmp_path), '--clock', 'wall', '--realtime'
    )
    assert code == 0, output
    cpus = loop_cpus()
    for node, priority in REALTIME_PRIORITY.items():
        expected = f'scheduling SCHED_FIFO {priority}'
        if cpus[node] is not None:
            expected += f' on CPUs [{cpus[node]}]'
        assert expected in (tmp_path / 'realtime' / f'{node}.err').read_text(), node
    (move,) = summary['results']['moves']
    assert move['settled']


def test_no_pin_leaves_the_loop_nodes_on_every_cpu(tmp_path):
    """--no-pin: plant and servo may run on any CPU (their ready lines name none)."""
    code, _summary, output = orchestrate(tmp_path, 'free', '--scenario', 'smoke', '--no-pin')
    assert code == 0, output
    unrestricted = len(os.sched_getaffinity(0)) == os.cpu_count()  # (not under taskset)
    for node in ('plant', 'servo'):
        ready = (tmp_path / 'free' / f'{node}.err').read_text()
        assert 'scheduling SCHED_OTHER' in ready, node
        assert ('on CPUs' not in ready) or not unrestricted, node


def test_a_move_the_servo_would_refuse_stops_the_run_before_it_starts(tmp_path):
    """A target outside the travel: one line naming the move and the travel, exit code
    2, and no node was started (the servo's own check, run before the graph)."""
    scenario = tmp_path / 'bad.yaml'
    scenario.write_text('name: bad\nstart_time: 0.05\nmoves:\n  - {target: 5.0, hold: 0.05}\n')
    code, summary, output = orchestrate(tmp_path, 'bad', '--scenario', str(scenario))
    assert code == 2 and summary == {}
    assert "error: scenario 'bad', move 1: target 5.000000 m outside travel" in output
    assert not (tmp_path / 'bad' / 'servo.err').exists()


def test_a_servo_fault_is_reported_with_the_servo_s_own_log_line(tmp_path):
    """A following-error limit of 1 um faults the servo in the first move: the run fails,
    and its output has the servo's ERROR line saying which limit, under its name."""
    rig = tmp_path / 'tight_rig.yaml'
    text = rig_file('air_y').read_text()
    assert text.count('/**/servo:\n  ros__parameters:\n') == 1
    rig.write_text(
        text.replace(
            '/**/servo:\n  ros__parameters:\n',
            '/**/servo:\n  ros__parameters:\n    following_error_limit: 1.0e-6\n',
        )
    )
    code, summary, output = orchestrate(
        tmp_path, 'tight', '--rig', str(rig), '--scenario', 'smoke'
    )
    assert code == 1
    errors = summary['results']['errors']
    assert any('servo fault at step' in error for error in errors), errors
    assert any(
        line.startswith('servo: [ERROR]') and 'following_error_limit 1e-06 m' in line
        for line in output.splitlines()
    ), output


def test_bad_rig_parameter_is_reported_before_any_node_starts(tmp_path):
    """A rig file with an out-of-range value fails with the name, value and range."""
    rig = tmp_path / 'bad_rig.yaml'
    rig.write_text(rig_file('air_y').read_text().replace('mass: 30.0', 'mass: -30.0', 1))
    completed = subprocess.run(
        [str(ORCHESTRATE), '--rig', str(rig), '--scenario', 'smoke'],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert completed.returncode != 0
    assert "parameter 'mass' = -30.0" in completed.stderr
    assert '[0.1, 500] kg' in completed.stderr
