"""During a run, DDS traffic stays on loopback: nothing leaves on any other interface."""

from __future__ import annotations

import os
import shutil
import subprocess
import time

import pytest

from ros_support import INSTALL

pytestmark = pytest.mark.graph

ORCHESTRATE = INSTALL / 'tpsys_host' / 'lib' / 'tpsys_host' / 'orchestrate'
#: DDS traffic: multicast membership and UDP, but not the machine's own DNS, NTP, DHCP.
CAPTURE_FILTER = 'igmp or (udp and not port 53 and not port 123 and not portrange 67-68)'


def external_interfaces() -> dict[str, str]:
    """Interfaces that are up, other than loopback, with one IPv4 peer address on each."""
    found = {}
    listing = subprocess.run(
        ['ip', '-4', '-o', 'addr', 'show'], capture_output=True, text=True
    ).stdout
    for line in listing.splitlines():
        fields = line.split()
        name, address = fields[1], fields[3].split('/')[0]
        if name != 'lo':
            parts = address.split('.')
            parts[-1] = '1' if parts[-1] != '1' else '2'  # a neighbour on that subnet
            found[name] = '.'.join(parts)
    return found


@pytest.mark.skipif(
    shutil.which('tcpdump') is None or os.geteuid() != 0,
    reason='needs tcpdump and root to capture',
)
def test_no_packet_leaves_on_external_interfaces(tmp_path):
    """A recorded run sends no UDP/IGMP packet off loopback, even with static peers set.

    The user's ROS_STATIC_PEERS names a neighbour on an external interface: DDS would
    contact it whatever the discovery range, so the orchestrator must drop it.
    """
    interfaces = external_interfaces()
    if not interfaces:
        pytest.skip('no external interface with an IPv4 address')
    environment = dict(os.environ, ROS_STATIC_PEERS=';'.join(interfaces.values()))
    captures = []
    for name in interfaces:
        out = tmp_path / f'{name}.pcap'
        captures.append(
            (
                name,
                out,
                subprocess.Popen(
                    ['tcpdump', '-i', name, '-n', '-U', '-w', str(out), CAPTURE_FILTER],
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.PIPE,
                ),
            )
        )
    try:
        deadline = time.monotonic() + 10
        while not all(out.exists() for _, out, _ in captures) and time.monotonic() < deadline:
            time.sleep(0.05)  # tcpdump creates the file once it listens
        completed = subprocess.run(
            [
                str(ORCHESTRATE),
                '--scenario',
                'smoke',
                '--record',
                str(tmp_path / 'bag'),
                '--log-dir',
                str(tmp_path / 'logs'),
            ],
            capture_output=True,
            text=True,
            timeout=300,
            env=environment,
        )
        assert completed.returncode == 0, completed.stdout + completed.stderr
    finally:
        for _, _, process in captures:
            process.terminate()
            process.wait(timeout=10)
    for name, out, _ in captures:
        counted = subprocess.run(['tcpdump', '-r', str(out), '-n'], capture_output=True, text=True)
        packets = [line for line in counted.stdout.splitlines() if line.strip()]
        assert not packets, f'{len(packets)} packets on {name}: {packets[:3]}'
