"""Each node executable stops cleanly on SIGINT and SIGTERM: exit 0, no traceback."""

from __future__ import annotations

import signal
import subprocess
import time

import pytest

from ros_support import INSTALL, node_environment
from tpsys_host.orchestrator import domain_lease
from tpsys_host.rigs import rig_file

pytestmark = pytest.mark.graph

NODES = {
    'plant': ('ywagon_plant', 'plant', []),
    'servo': ('ywagon_servo', 'servo', []),
    'host': ('tpsys_host', 'host', []),
    'recorder': ('tpsys_host', 'recorder', ['-p', 'output:={bag}']),
}


def wait_for_text(path, text: str, process: subprocess.Popen, timeout: float = 20.0) -> bool:
    """Poll a log file until it contains text, the process exits, or timeout (s)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and process.poll() is None:
        if text in path.read_text(errors='replace'):
            return True
        time.sleep(0.02)
    return text in path.read_text(errors='replace')


@pytest.mark.parametrize('stop_signal', [signal.SIGINT, signal.SIGTERM], ids=['INT', 'TERM'])
@pytest.mark.parametrize('name', sorted(NODES))
def test_node_stops_cleanly(tmp_path, name, stop_signal):
    """The node starts, reports ready, and exits 0 without a traceback on the signal."""
    package, exe, extra = NODES[name]
    arguments = [a.format(bag=tmp_path / 'bag') for a in extra]
    stderr_path = tmp_path / 'stderr.txt'
    with domain_lease(None) as domain, open(stderr_path, 'wb') as stderr:
        process = subprocess.Popen(
            [
                str(INSTALL / package / 'lib' / package / exe),
                '--ros-args',
                '--params-file',
                str(rig_file('air_y')),
                *arguments,
            ],
            stdout=subprocess.DEVNULL,
            stderr=stderr,
            env=node_environment(domain),
        )
        try:
            ready = wait_for_text(
                stderr_path, 'ready' if name != 'recorder' else 'recording', process
            )
            process.send_signal(stop_signal)
            code = process.wait(timeout=15)
        finally:
            if process.poll() is None:
                process.kill()
                process.wait()
    log = stderr_path.read_text(errors='replace')
    assert ready, log
    assert code == 0, log
    assert 'Traceback' not in log and 'Exception' not in log, log
