"""Helpers for tests that use real ROS 2: private contexts, leased domains, waiting.

Every test that talks DDS gets a domain of its own (the orchestrator's lease, so
concurrent runs on one machine never see each other) and a private rclpy Context that
is shut down afterwards.  Waiting is done by spinning until a condition holds, never by
sleeping for a fixed time.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from tpsys_host.orchestrator import domain_lease

ROOT = Path(__file__).resolve().parent.parent
INSTALL = ROOT / 'ros2_ws' / 'install'


@contextlib.contextmanager
def private_context() -> Iterator[tuple[Context, int]]:
    """An initialised rclpy Context on a leased domain; shut down on exit."""
    with domain_lease(None) as domain:
        context = Context()
        rclpy.init(
            context=context, domain_id=domain, signal_handler_options=SignalHandlerOptions.NO
        )
        try:
            yield context, domain
        finally:
            rclpy.try_shutdown(context=context)


def spin_until(
    executor: SingleThreadedExecutor, condition: Callable[[], bool], timeout: float = 10.0
) -> bool:
    """Spin until condition() is true or timeout (s) passes; return condition()."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=0.01)
    return True


def node_environment(domain: int) -> dict[str, str]:
    """Environment for a node process: this one plus the domain and localhost discovery."""
    environment = dict(os.environ)
    environment['ROS_DOMAIN_ID'] = str(domain)
    environment['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    environment.pop('ROS_STATIC_PEERS', None)
    environment['PYTHONUNBUFFERED'] = '1'
    return environment


def workspace_processes() -> list[tuple[int, str]]:
    """(pid, command line) of running processes started from this workspace's install."""
    found = []
    marker = str(INSTALL)
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            command = (entry / 'cmdline').read_bytes().replace(b'\0', b' ').decode()
        except OSError:
            continue
        if marker in command:
            found.append((int(entry.name), command.strip()))
    return found


def batch_rows(batches: list) -> dict[int, dict]:
    """The records of batch messages by step: {step: {field: value}}, 'stamp' in ns."""
    rows = {}
    for batch in batches:
        names = list(batch.get_fields_and_field_types())[1:]
        for index in range(len(batch.step)):
            row = {name: getattr(batch, name)[index] for name in names}
            rows[int(row['step'])] = row
    return rows


def assert_batches_match(batches: list, messages: list, steps: range) -> None:
    """Each per-cycle message of steps has a batch record with the same stamp and fields."""
    rows = batch_rows(batches)
    by_step = {message.step: message for message in messages}
    for step in steps:
        message, row = by_step[step], rows[step]
        stamp = message.header.stamp
        assert row['stamp'] == stamp.sec * 1_000_000_000 + stamp.nanosec, step
        for name in list(message.get_fields_and_field_types())[1:]:
            assert row[name] == getattr(message, name), (step, name)
