"""Start and stop the graph twenty times, sim and wall clock, each time killing one node
(chosen at random) at a random moment: the orchestrator names the dead node every time
and leaves no process behind."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import time
from pathlib import Path

import pytest

from ros_support import INSTALL, workspace_processes

ORCHESTRATE = INSTALL / 'tpsys_host' / 'lib' / 'tpsys_host' / 'orchestrate'
RUNS = 20
NODES = ('plant', 'servo', 'host', 'recorder')

pytestmark = pytest.mark.graph


def _children(pid: int) -> dict[int, bytes]:
    """The child processes of pid and their command lines (Linux /proc)."""
    found = {}
    for task in Path(f'/proc/{pid}/task').glob('*'):
        try:
            children = (task / 'children').read_text().split()
        except OSError:  # the thread has ended
            continue
        for child in children:
            try:
                found[int(child)] = Path(f'/proc/{child}/cmdline').read_bytes()
            except OSError:
                pass
    return found


def _node_pid(orchestrator: subprocess.Popen, name: str, timeout: float = 60.0) -> int:
    """The PID of the orchestrator's child running the named node."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and orchestrator.poll() is None:
        for child, command in _children(orchestrator.pid).items():
            # a node is `python .../lib/<package>/<name> --ros-args ...`
            if any(part.endswith(f'/{name}'.encode()) for part in command.split(b'\0')[:2]):
                return child
        time.sleep(0.02)
    raise AssertionError(f'no {name} process appeared')


def _stop(orchestrator: subprocess.Popen) -> None:
    """After a failed run: SIGINT the orchestrator (it stops its nodes), SIGKILL it and
    then each node it left by PID if that does not work."""
    nodes = list(_children(orchestrator.pid))
    orchestrator.send_signal(signal.SIGINT)
    try:
        orchestrator.wait(timeout=30)
    except subprocess.TimeoutExpired:
        orchestrator.kill()
        orchestrator.wait()
    for pid in nodes:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def test_a_random_node_killed_at_a_random_time_is_reported_and_nothing_is_left(tmp_path):
    """Twenty runs (even: sim clock, odd: wall clock), a seeded random node SIGKILLed a
    seeded random 0.2-3 s after it started: each run fails naming that node, and no
    workspace process outlives the run."""
    chooser = random.Random(20261217)
    for run in range(RUNS):
        clock = 'sim' if run % 2 == 0 else 'wall'
        victim, moment = chooser.choice(NODES), chooser.uniform(0.2, 3.0)
        orchestrator = subprocess.Popen(
            [
                str(ORCHESTRATE),
                '--scenario',
                'benchmark_wall',
                '--clock',
                clock,
                '--record',
                str(tmp_path / f'bag{run}'),
                '--log-dir',
                str(tmp_path / f'run{run}'),
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        try:
            pid = _node_pid(orchestrator, victim)
            # the test's input: a random moment of the run, not a wait for an event
            time.sleep(moment)
            os.kill(pid, signal.SIGKILL)
            output, _ = orchestrator.communicate(timeout=120)
        finally:
            if orchestrator.poll() is None:
                _stop(orchestrator)
        assert orchestrator.returncode != 0, f'run {run}: {output}'
        assert f'{victim} died' in output, f'run {run} ({clock}, {victim}): {output}'
        assert workspace_processes() == [], f'run {run}: left running'
