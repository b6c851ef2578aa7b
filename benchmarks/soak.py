"""Soak benchmark (not a test): hand-started nodes hold standstill on the wall clock while
subscribers join and leave.

    scripts/benchmark.sh --soak [--minutes 10] [--output FILE]

The plant and the servo are started as a user would with ``ros2 run`` (their
executables with the rig file and ``-p clock_mode:=wall``, no orchestrator, no pinning,
the normal scheduler) on a ROS domain of their own.  Every ``--every`` seconds a
process joins for a few seconds and leaves: in turn a per-cycle subscriber that
deserialises every ServoState, as ``ros2 topic echo /ywagon/servo_state`` does, and the
recorder.  This process watches ``servo_status`` and ``/diagnostics`` throughout and at
the end reports every fault, the watchdog trips, the late and missed periods, and the
largest standstill error; the figures go to the results file.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from ywagon_msgs.msg import ServoStatus

from tpsys_host.orchestrator import domain_lease
from ywagon_common.ros_io import STATUS_QOS

ROOT = Path(__file__).resolve().parent.parent
INSTALL = ROOT / 'ros2_ws' / 'install'
RIG = INSTALL / 'tpsys_host' / 'share' / 'tpsys_host' / 'rigs' / 'air_y.yaml'
ECHO = '''
import signal
import rclpy
from rclpy.qos import QoSProfile, DurabilityPolicy, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from ywagon_msgs.msg import ServoState
# A flag, not KeyboardInterrupt: an exception raised inside take_message surfaces as
# pybind11's "Unable to convert call argument" RuntimeError.
stopped = []
signal.signal(signal.SIGINT, lambda *_: stopped.append(True))
rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
node = rclpy.create_node('echo_like', namespace='ywagon')
count = [0]
node.create_subscription(ServoState, 'servo_state', lambda m: count.__setitem__(0, count[0] + 1),
                         QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT,
                                    durability=DurabilityPolicy.VOLATILE))
while not stopped:
    rclpy.spin_once(node, timeout_sec=0.1)
print(count[0], flush=True)
node.destroy_node()
rclpy.try_shutdown()
'''


def executable(package: str, name: str) -> str:
    """An installed node executable."""
    return str(INSTALL / package / 'lib' / package / name)


def stop(process: subprocess.Popen, timeout: float = 15.0) -> None:
    """SIGINT, then SIGKILL after timeout, by PID."""
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def main(argv: list[str] | None = None) -> int:
    """Run the soak, print and write its figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--minutes', type=float, default=10.0)
    parser.add_argument(
        '--every', type=float, default=20.0, help='seconds between two joins of a subscriber'
    )
    parser.add_argument('--stay', type=float, default=5.0, help='seconds a joiner stays')
    parser.add_argument(
        '--nice',
        type=int,
        default=0,
        help='niceness of the two loop nodes (negative: needs the permission)',
    )
    parser.add_argument(
        '--set',
        action='append',
        default=[],
        metavar='NAME:=VALUE',
        help='a parameter for both loop nodes (e.g. reference_timeout:=0.05)',
    )
    parser.add_argument(
        '--output', type=Path, default=ROOT / 'benchmarks' / 'results' / 'soak.json'
    )
    args = parser.parse_args(argv)
    faults, trips, joins = [], [], []
    diagnostics: dict[str, dict] = {}
    with domain_lease(None) as domain, tempfile.TemporaryDirectory(prefix='ywagon-soak-') as work:
        environment = dict(
            os.environ,
            ROS_DOMAIN_ID=str(domain),
            ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
            PYTHONUNBUFFERED='1',
        )
        environment.pop('ROS_STATIC_PEERS', None)
        node_arguments = [
            '--ros-args',
            '-r',
            '__ns:=/ywagon',
            '--params-file',
            str(RIG),
            '-p',
            'clock_mode:=wall',
            *(word for value in args.set for word in ('-p', value)),
        ]
        logs = Path(work)
        nodes = [
            subprocess.Popen(
                [executable(package, name), *node_arguments],
                env=environment,
                stdout=subprocess.DEVNULL,
                stderr=open(logs / f'{name}.err', 'w'),
                preexec_fn=(lambda: os.nice(args.nice)) if args.nice else None,
            )
            for package, name in (('ywagon_servo', 'servo'), ('ywagon_plant', 'plant'))
        ]
        os.environ['ROS_DOMAIN_ID'] = str(domain)
        context = rclpy.Context()
        rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
        watcher = rclpy.create_node('soak', namespace='ywagon', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(watcher)
        statuses: list[ServoStatus] = []

        largest_error = [0.0]

        def on_status(message: ServoStatus) -> None:
            statuses.append(message)
            largest_error[0] = max(
                largest_error[0], abs(message.position - message.target_position)
            )
            if message.fault and (not faults or faults[-1]['step'] != message.step):
                faults.append(
                    {
                        'step': message.step,
                        'fault': message.fault,
                        'message': message.fault_message,
                    }
                )

        def on_diagnostics(message: DiagnosticArray) -> None:
            for status in message.status:
                values = {v.key: v.value for v in status.values}
                diagnostics[status.name] = values
                if values.get('amplifier_watchdog') == 'tripped':
                    trips.append(values.get('step'))

        watcher.create_subscription(ServoStatus, 'servo_status', on_status, STATUS_QOS)
        watcher.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 10)
        started = time.monotonic()
        end = started + args.minutes * 60.0
        next_join, joiner, joined_at, kind = started + args.every, None, 0.0, 0
        try:
            while time.monotonic() < end and all(n.poll() is None for n in nodes):
                executor.spin_once(timeout_sec=0.1)
                now = time.monotonic()
                if joiner is None and now >= next_join:
                    if kind % 2 == 0:
                        joiner = subprocess.Popen(
                            [sys.executable, '-c', ECHO],
                            env=environment,
                            stdout=subprocess.PIPE,
                            text=True,
                        )
                    else:
                        joiner = subprocess.Popen(
                            [
                                executable('tpsys_host', 'recorder'),
                                '--ros-args',
                                '-r',
                                '__ns:=/ywagon',
                                '-p',
                                f'output:={logs / f"bag{kind}"}',
                                '-p',
                                'clock_mode:=wall',
                            ],
                            env=environment,
                            stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL,
                        )
                    joined_at, kind = now, kind + 1
                elif joiner is not None and now >= joined_at + args.stay:
                    stop(joiner)
                    joins.append(
                        {
                            'at_s': round(joined_at - started, 1),
                            'kind': 'echo' if kind % 2 == 1 else 'recorder',
                        }
                    )
                    joiner, next_join = None, now + args.every
        finally:
            if joiner is not None:
                stop(joiner)
            for node in nodes:
                stop(node)
            watcher.destroy_node()
            rclpy.try_shutdown(context=context)
    plant = diagnostics.get('ywagon plant: loop', {})
    servo = diagnostics.get('ywagon servo: control loop', {})
    cycles = int(plant.get('cycles', 0)) or 1
    report = {
        'minutes': args.minutes,
        'joins': len(joins),
        'faults': faults,
        'watchdog_trip_reports': len(trips),
        'plant_cycles': cycles,
        'late_reference_percent': round(100.0 * int(plant.get('late_inputs', 0)) / cycles, 3),
        'plant_missed_cycles': int(plant.get('missed_cycles', 0)),
        'servo_missed_samples': int(servo.get('missed_cycles', 0)),
        'longest_reference_gap_periods': int(plant.get('longest_reference_gap', 0)),
        'largest_standstill_error_um': round(largest_error[0] * 1e6, 2),
        'last_status_fault': statuses[-1].fault if statuses else None,
    }
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(report, indent=2) + '\n')
    print(json.dumps(report, indent=2))
    return 0 if not faults else 1


if __name__ == '__main__':
    sys.exit(main())
