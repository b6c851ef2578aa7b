"""Run a scenario on the three-node graph, in place of ``ros2 launch``.

    ros2 run tpsys_host orchestrate --rig air_y --scenario default [--clock sim|wall]
                                    [--record BAG_DIR] [--results FILE] [--realtime]
                                    [--no-pin]

Starts the host, the recorder (with --record), the servo and finally the plant, each
as a separate process from its installed executable, with the rig's parameter file,
a ROS_DOMAIN_ID of its own and localhost-only discovery.  It waits until the graph is
connected, lets the host run the scenario, prints the metrics table and writes a
results JSON, then stops every node with SIGINT (SIGKILL after a timeout).  Every
child also gets SIGTERM from the kernel if the orchestrator itself dies.  The exit
code is non-zero if a node died or the scenario failed; the dead node's last stderr
lines are shown.
"""

from __future__ import annotations

import argparse
import contextlib
import fcntl
import json
import math
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from tpsys_host.bags import DEFAULT_TOPICS
from tpsys_host.metrics import format_table
from tpsys_host.rigs import (
    DEFAULT_RIG,
    DEFAULT_SCENARIO,
    Rig,
    check_scenario_on_rig,
    load_rig,
    rig_document,
    rig_file,
    rig_files,
    rig_for_scenario,
    scenario_file,
    scenario_parameters_document,
)
from tpsys_host.scenario import Scenario, ScenarioError, load_scenario, servo_fault_line
from ywagon_common.linux import PR_SET_PDEATHSIG, prctl
from ywagon_common.parameters import FileSyntaxError, ParameterError

NAMESPACE = '/ywagon'
#: Domain IDs the orchestrator picks from when none is given (Fast DDS allows 0..232).
DOMAIN_RANGE = range(100, 200)
STOP_TIMEOUT = 10.0
CONNECT_TIMEOUT = 60.0


#: Scheduling niceness of the nodes that are not in the control loop (host, recorder):
#: their work is batched and has lead time, so they take the CPU the loop leaves over
#: (2 cores, 4 busy processes), instead of delaying the plant-servo exchange.
BACKGROUND_NICENESS = 10

#: --realtime: SCHED_FIFO priorities of the loop's nodes (the plant, the clock, first).
#: Every thread they start inherits it, the middleware's receive threads included.
REALTIME_PRIORITY = {'plant': 50, 'servo': 49}


def loop_cpus() -> dict[str, int | None]:
    """CPU of the plant and of the servo (None: one CPU only, no pinning).

    Unless --no-pin each of the two loop nodes runs on a CPU of its own, the first two the
    orchestrator may use.  Sharing or migrating between the two cores cost the sim-clock
    lockstep 15 % of its speed and tripled the wall clock's period jitter and late
    references.
    """
    cpus = sorted(os.sched_getaffinity(0))
    if len(cpus) < 2:
        return {'plant': None, 'servo': None}
    return {'plant': cpus[0], 'servo': cpus[1]}


def background_options(args: argparse.Namespace) -> dict:
    """Graph.start's keyword arguments for the host and the recorder: a low priority and,
    unless --no-pin, the plant's CPU, which leaves the servo's CPU to the servo alone.

    On a kernel without preemption of system calls (PREEMPT_NONE, as on this machine
    kind) a background process inside one -- the recorder writing its file, the host
    taking a batch -- holds its CPU until it returns, whatever the servo's priority; the
    servo's answer is then late and the plant runs the period on the held reference.  A
    delayed plant tick instead delays the rig with it.  Measured with the default
    scenario on the wall clock, interleaved pairs: late periods median 30 against 70
    with the two left to the OS, 46 against 186 with a recording (2026-12-22,
    docs/performance.md).
    """
    options: dict = {'niceness': BACKGROUND_NICENESS}
    if not args.no_pin:
        options['cpu'] = loop_cpus()['plant']
    return options


class SchedulingRefused(RuntimeError):
    """A node's real-time priority or CPU could not be set (e.g. SCHED_FIFO not permitted)."""


def _child_setup(niceness: int, realtime_priority: int, cpu: int | None) -> object:
    """What a node process runs before exec: die with the orchestrator, set its
    niceness or real-time priority and its CPU."""

    def setup() -> None:  # pragma: no cover - runs in the child
        prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
        if niceness:
            os.nice(niceness)
        if realtime_priority:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(realtime_priority))
        if cpu is not None:
            os.sched_setaffinity(0, {cpu})

    return setup


def executable(package: str, name: str) -> Path:
    """The installed executable lib/<package>/<name>."""
    from ament_index_python.packages import get_package_prefix

    path = Path(get_package_prefix(package)) / 'lib' / package / name
    if not os.access(path, os.X_OK):
        raise FileNotFoundError(f'{path} is not an executable: is the workspace built?')
    return path


class DomainBusy(RuntimeError):
    """No ROS_DOMAIN_ID free for this run; the message says which were tried and why."""


@contextlib.contextmanager
def domain_lease(requested: int | None):
    """Yield a ROS_DOMAIN_ID no other orchestrator on this machine is using.

    A lock file per domain in the temp directory, held with flock for the whole run.
    Raises DomainBusy when the requested one (or every one of DOMAIN_RANGE) is taken.
    """
    candidates = [requested] if requested is not None else list(DOMAIN_RANGE)
    lock_dir = Path(tempfile.gettempdir()) / 'ywagon-domains'
    lock_dir.mkdir(exist_ok=True)
    for domain in candidates:
        handle = open(lock_dir / f'{domain}.lock', 'w')
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            continue
        try:
            yield domain
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)
            handle.close()
        return
    if requested is not None:
        raise DomainBusy(
            f'ROS_DOMAIN_ID {requested} is in use by another ywagon run on this '
            f'machine (lock {lock_dir / f"{requested}.lock"}): give another '
            '--domain-id, or none to get a free one'
        )
    raise DomainBusy(
        f'every ROS_DOMAIN_ID in {DOMAIN_RANGE.start}..{DOMAIN_RANGE.stop - 1} '
        f'is in use by another ywagon run on this machine (locks in {lock_dir})'
    )


#: A log line's severity tag for an error (rcutils' default format) and a terminal colour.
_SEVERE = re.compile(r'\[(ERROR|FATAL)\]')
_COLOUR_CODE = re.compile(r'\x1b\[[0-9;]*m')


@dataclass
class NodeProcess:
    """A started node: its process, log files, and once reaped its exit code and CPU time."""

    name: str
    process: subprocess.Popen
    stdout: Path
    stderr: Path
    exit_code: int | None = None
    cpu_time: float | None = None  # s, user + system, from the kernel's accounting

    def poll(self) -> int | None:
        """Reap the process if it exited (recording its CPU time); its exit code or None."""
        if self.exit_code is None:
            pid, status, usage = os.wait4(self.process.pid, os.WNOHANG)
            if pid != 0:
                self.exit_code = os.waitstatus_to_exitcode(status)
                self.process.returncode = self.exit_code  # keep Popen consistent
                self.cpu_time = usage.ru_utime + usage.ru_stime
        return self.exit_code

    def wait(self, timeout: float) -> int | None:
        """Poll until the process exits or timeout (s) passes."""
        deadline = time.monotonic() + timeout
        while self.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        return self.exit_code

    def errors(self, limit: int = 5) -> list[str]:
        """The node's first ERROR and FATAL log lines (at most limit), colour codes removed."""
        lines = (
            _COLOUR_CODE.sub('', line)
            for line in self.stderr.read_text(errors='replace').splitlines()
        )
        return [line for line in lines if _SEVERE.search(line)][:limit]

    def tail(self, lines: int = 20) -> str:
        """The last lines of the node's stderr (and stdout if stderr is empty)."""
        text = (
            self.stderr.read_text(errors='replace').strip()
            or self.stdout.read_text(errors='replace').strip()
        )
        return '\n'.join(text.splitlines()[-lines:])


@dataclass
class Graph:
    """The node processes of one run, started and stopped in order."""

    log_dir: Path
    environment: dict[str, str]
    nodes: list[NodeProcess] = field(default_factory=list)

    def start(
        self,
        name: str,
        package: str,
        exe: str,
        arguments: list[str],
        *,
        niceness: int = 0,
        realtime_priority: int = 0,
        cpu: int | None = None,
    ) -> NodeProcess:
        """Start one node process with its output in log_dir/<name>.{out,err}.

        realtime_priority: SCHED_FIFO at this priority (0: the normal scheduler);
        cpu: pin the process to this CPU (None: any).
        """
        stdout, stderr = self.log_dir / f'{name}.out', self.log_dir / f'{name}.err'
        command = [str(executable(package, exe)), *arguments]
        with open(stdout, 'wb') as out, open(stderr, 'wb') as err:
            try:
                process = subprocess.Popen(
                    command,
                    stdout=out,
                    stderr=err,
                    stdin=subprocess.DEVNULL,
                    env=self.environment,
                    start_new_session=True,
                    preexec_fn=_child_setup(niceness, realtime_priority, cpu),
                )
            except subprocess.SubprocessError as err:
                if not realtime_priority and cpu is None:
                    raise
                raise SchedulingRefused(
                    f'{name}: could not set its scheduling (SCHED_FIFO priority '
                    f'{realtime_priority or "-"}, CPU {cpu if cpu is not None else "-"}): '
                    '--realtime needs root, CAP_SYS_NICE or an rtprio limit (e.g. in '
                    '/etc/security/limits.conf); --no-pin leaves the CPU free'
                ) from err
        node = NodeProcess(name, process, stdout, stderr)
        self.nodes.append(node)
        return node

    def dead(self, except_for: NodeProcess | None = None) -> list[NodeProcess]:
        """Nodes that exited (other than except_for)."""
        return [n for n in self.nodes if n is not except_for and n.poll() is not None]

    def stop(self, groups: list[list[NodeProcess]]) -> None:
        """Stop group after group: SIGINT every running node of a group, then wait for
        each, SIGKILL after STOP_TIMEOUT."""
        for group in groups:
            running = [node for node in group if node.poll() is None]
            for node in running:
                node.process.send_signal(signal.SIGINT)
            for node in running:
                if node.wait(STOP_TIMEOUT) is None:
                    node.process.kill()
                    node.wait(STOP_TIMEOUT)


#: Environment variables that decide where DDS looks for peers (and how it announces
#: itself: the profile of ros_runtime.use_loopback_transport).
DISCOVERY_VARIABLES = (
    'ROS_DOMAIN_ID',
    'ROS_AUTOMATIC_DISCOVERY_RANGE',
    'ROS_STATIC_PEERS',
    'ROS_LOCALHOST_ONLY',
    'FASTRTPS_DEFAULT_PROFILES_FILE',
    'SKIP_DEFAULT_XML_FILE',
)


def _wait_connected(
    environment: dict[str, str], checks: list[tuple[str, str, int]], graph: Graph, timeout: float
) -> None:
    """Poll the ROS graph, with the nodes' discovery settings, until every check holds.

    checks: (topic, 'pub' or 'sub', at least this many).
    """
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from ywagon_common.ros_runtime import use_loopback_transport

    environment = dict(environment)
    use_loopback_transport(environment)  # the nodes' own transport and announcements
    previous = {key: os.environ.get(key) for key in DISCOVERY_VARIABLES}
    for key in DISCOVERY_VARIABLES:
        if key in environment:
            os.environ[key] = environment[key]
        else:
            os.environ.pop(key, None)
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(
        'orchestrator', namespace=NAMESPACE, context=context, start_parameter_services=False
    )
    try:
        deadline = time.monotonic() + timeout
        while True:
            missing = [
                (topic, kind, count)
                for topic, kind, count in checks
                if (
                    node.count_publishers(topic)
                    if kind == 'pub'
                    else node.count_subscribers(topic)
                )
                < count
            ]
            if not missing:
                return
            dead = graph.dead()
            if dead:
                raise RuntimeError(
                    f'{dead[0].name} died (exit code {dead[0].exit_code}) while '
                    'the graph was connecting'
                )
            if time.monotonic() > deadline:
                raise TimeoutError(
                    f'graph not connected after {timeout:.0f} s: missing '
                    + ', '.join(f'{n} {k}s on {t}' for t, k, n in missing)
                )
            time.sleep(0.05)
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        for key, value in previous.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


#: The topics each node subscribes to (relative names), by clock mode where it matters.
NODE_SUBSCRIPTIONS = {
    'host': {
        'sim': ('servo_state_batch', 'plant_truth_batch', 'servo_status', '/diagnostics'),
        'wall': ('servo_state_batch', 'plant_truth_batch', 'servo_status', '/diagnostics'),
    },
    'servo': {
        'sim': ('encoder', 'move_command', 'command_horizon', 'air_pressure'),
        'wall': ('encoder', 'move_command', 'air_pressure'),
    },
    'plant': {
        'sim': ('current_reference', 'fault_command'),
        'wall': ('current_reference', 'fault_command'),
    },
}


def subscriber_counts(
    clock: str, recorded: tuple[str, ...], *, with_plant: bool = True
) -> Counter:
    """Subscribers of each topic in a run: host, servo, plant (unless with_plant is
    false) and a recorder of the topics recorded."""
    counts: Counter = Counter()
    for node, topics in NODE_SUBSCRIPTIONS.items():
        if with_plant or node != 'plant':
            counts.update(topics[clock])
    counts.update(recorded)
    return counts


class Interrupted(Exception):
    """SIGINT or SIGTERM reached the orchestrator."""


def loop_node_options(node: str, args: argparse.Namespace) -> dict:
    """Graph.start's keyword arguments for a loop node: its CPU, its real-time priority."""
    options = {} if args.no_pin else {'cpu': loop_cpus()[node]}
    if args.realtime:
        options['realtime_priority'] = REALTIME_PRIORITY[node]
    return options


def _raise_interrupted(signal_number: int, _frame: object) -> None:
    raise Interrupted(signal.Signals(signal_number).name)


def _scenario_parameters(rig, scenario, log_dir: Path) -> list[str]:
    """['--params-file', FILE] with the parameter values the scenario sets ([] if none)."""
    document = scenario_parameters_document(rig, scenario)
    if not document:
        return []
    path = log_dir / 'scenario_parameters.yaml'
    path.write_text(yaml.safe_dump(document), encoding='utf-8')
    return ['--params-file', str(path)]


@dataclass(frozen=True)
class RunPlan:
    """What a run needs before any node starts: the rig and scenario, checked, and where
    the logs, the results and the recorded rig go."""

    rig_path: Path
    scenario_path: Path
    rig: Rig  # the scenario's parameters applied
    scenario: Scenario
    log_dir: Path
    results_path: Path  # the host writes it when the scenario ends
    recorded_rig: Path  # the rig the recording keeps
    node_arguments: list[str]  # every node's: namespace, the rig's files, clock mode


def plan_run(args: argparse.Namespace) -> RunPlan:
    """Load and check the rig and the scenario (fails early, naming the parameter),
    prepare the log directory and the nodes' arguments."""
    rig_path = rig_file(args.rig)
    extra = tuple(rig_file(path) for path in args.params_file)
    scenario_path = scenario_file(args.scenario)
    rig = load_rig(rig_path, NAMESPACE, extra)  # fail early, with the parameter's name
    scenario = load_scenario(scenario_path)
    rig = rig_for_scenario(rig, scenario)
    check_scenario_on_rig(scenario, rig)
    log_dir = Path(args.log_dir or tempfile.mkdtemp(prefix='ywagon-run-'))
    log_dir.mkdir(parents=True, exist_ok=True)
    results_path = log_dir / 'host_results.json'
    results_path.unlink(missing_ok=True)  # (a log directory used before)
    rig_paths = [*rig_files(rig_path), *extra]
    recorded_rig = rig_path
    if len(rig_paths) > 1:  # overlays: the recording keeps the rig the nodes ran
        recorded_rig = log_dir / 'rig.yaml'
        recorded_rig.write_text(yaml.safe_dump(rig_document(rig_path, extra)), encoding='utf-8')
    node_arguments = [
        '--ros-args',
        '-r',
        f'__ns:={NAMESPACE}',
        *(item for path in rig_paths for item in ('--params-file', str(path))),
        *_scenario_parameters(rig, scenario, log_dir),
        '-p',
        f'clock_mode:={args.clock}',
    ]
    return RunPlan(
        rig_path, scenario_path, rig, scenario, log_dir, results_path, recorded_rig, node_arguments
    )


def node_environment(domain: int, multi_host: bool, clock: str) -> dict[str, str]:
    """The nodes' environment: this one on the leased domain, discovery on localhost
    unless multi_host, on the sim clock with more initial discovery announcements
    (ywagon_common's fastdds_loopback_fast_discovery.xml says why)."""
    environment = dict(os.environ)
    environment.pop('ROS_LOCALHOST_ONLY', None)
    environment['ROS_DOMAIN_ID'] = str(domain)
    environment['YWAGON_FAST_DISCOVERY'] = '1' if clock == 'sim' else '0'
    if multi_host:
        environment['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SUBNET'
    else:
        # Static peers are contacted whatever the discovery range: drop the user's.
        environment.pop('ROS_STATIC_PEERS', None)
        environment['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    environment['PYTHONUNBUFFERED'] = '1'
    return environment


def start_nodes(
    graph: Graph, plan: RunPlan, args: argparse.Namespace, nodes: dict[str, NodeProcess]
) -> None:
    """Start host, recorder (with --record), servo and, once they are connected, the
    plant, which starts the clock; each goes into nodes as soon as it runs."""
    rig, common = plan.rig, plan.node_arguments
    recorded = tuple(args.record_topics.split(',')) if args.record else ()
    subscribers = subscriber_counts(args.clock, recorded)
    nodes['host'] = graph.start(
        'host',
        'tpsys_host',
        'host',
        common
        + [
            '-p',
            f'scenario:={plan.scenario_path}',
            '-p',
            f'results_file:={plan.results_path}',
            '-p',
            f'sample_period:={rig.servo.sample_period}',
            '-p',
            'linger:=true',
        ],
        **background_options(args),
    )
    if args.record:
        nodes['recorder'] = graph.start(
            'recorder',
            'tpsys_host',
            'recorder',
            common
            + [
                '-p',
                f'output:={Path(args.record).resolve()}',
                '-p',
                f"topics:=[{','.join(recorded)}]",
                '-p',
                f'rig_file:={plan.recorded_rig}',
                '-p',
                f'scenario_file:={plan.scenario_path}',
            ],
            **background_options(args),
        )
    # In sim mode the host is part of the lockstep (see CommandHorizon).
    nodes['servo'] = graph.start(
        'servo',
        'ywagon_servo',
        'servo',
        common
        + [
            '-p',
            f"wait_for_subscribers:={subscribers['current_reference']}",
            '-p',
            'wait_for_log_subscribers:='
            f"{subscribers['servo_state'] + subscribers['servo_state_batch']}",
            '-p',
            f"wait_for_host:={str(args.clock == 'sim').lower()}",
        ],
        **loop_node_options('servo', args),
    )
    # Everyone but the plant is up: their subscriptions must be matched before the
    # plant starts the clock (a late subscriber would miss the first samples).
    before_plant = subscriber_counts(args.clock, recorded, with_plant=False)
    _wait_connected(
        graph.environment,
        [
            ('move_command', 'pub', 1),
            ('servo_state', 'pub', 1),
            *((topic, 'sub', count) for topic, count in before_plant.items()),
        ],
        graph,
        CONNECT_TIMEOUT,
    )
    nodes['plant'] = graph.start(
        'plant',
        'ywagon_plant',
        'plant',
        common
        + [
            '-p',
            f"wait_for_subscribers:={subscribers['encoder']}",
            '-p',
            'wait_for_log_subscribers:='
            f"{subscribers['plant_truth'] + subscribers['plant_truth_batch']}",
        ],
        **loop_node_options('plant', args),
    )


def await_results(graph: Graph, results_path: Path, started: float, timeout: float) -> str | None:
    """Wait until the host has written the results; the failure if a node died first or
    timeout (s) passed since started (time.monotonic), else None."""
    deadline = started + timeout
    while not results_path.exists():
        dead = graph.dead()
        if dead:
            return f'{dead[0].name} died (exit code {dead[0].exit_code})'
        if time.monotonic() > deadline:
            return f'scenario not finished after {timeout:.0f} s'
        time.sleep(0.05)
    return None


def stop_nodes(graph: Graph, nodes: dict[str, NodeProcess]) -> None:
    """The loop first, both at once (neither faults on the other's going); the recorder
    last, to take everything the others delivered before they left."""
    groups = (('plant', 'servo'), ('host',), ('recorder',))
    graph.stop([[nodes[name] for name in group if name in nodes] for group in groups])


def summarise(
    plan: RunPlan,
    args: argparse.Namespace,
    graph: Graph,
    domain: int,
    wall_time: float,
    failure: str | None,
) -> dict:
    """The run's summary: rig, scenario, clock, nodes' exit codes and CPU times, the
    host's results and the failure if any."""
    summary = {
        'rig': plan.rig_path.stem,
        'rig_file': str(plan.rig_path),
        'scenario': plan.scenario.name,
        'clock_mode': args.clock,
        'ros_domain_id': domain,
        'wall_time': wall_time,
        'log_dir': str(plan.log_dir),
        'bag': str(Path(args.record).resolve()) if args.record else None,
        'exit_codes': {n.name: n.exit_code for n in graph.nodes},
        'cpu_time': {n.name: n.cpu_time for n in graph.nodes},
    }
    if plan.results_path.exists():
        summary['results'] = json.loads(plan.results_path.read_text())
    if failure:
        summary['failure'] = failure
    return summary


def wall_clock_line(results: dict, period: float) -> str:
    """One line on how a wall-clock run held the period: the periods run on a held
    reference (late) and missed by the servo, and the plant's answer time (its last
    /diagnostics report) against the period ('' without records)."""
    if results.get('first_step') is None or results.get('last_step') is None:
        return ''
    periods = results['last_step'] - results['first_step'] + 1
    late, missed = results.get('late_periods', 0), results.get('missed_periods', 0)
    line = (
        f'wall clock: {late} of {periods} periods late ({100.0 * late / periods:.2f} %), '
        f'{missed} missed by the servo'
    )
    plant = results.get('diagnostics', {}).get('ywagon plant: loop', {})
    if 'answer_time_p50_us' in plant and 'answer_time_p99_us' in plant:
        line += (
            f'; answer time p50 {float(plant["answer_time_p50_us"]):g} us, '
            f'p99 {float(plant["answer_time_p99_us"]):g} us of the {period * 1e6:g} us period'
        )
    return line


def report(summary: dict, plan: RunPlan, graph: Graph) -> bool:
    """Print the metrics table, the failure and what the nodes said went wrong; return
    whether the run is ok."""
    crashed = [n for n in graph.nodes if n.exit_code not in (0, None)]
    results = summary.get('results', {})
    if 'results' in summary:
        print(format_table_from_dict(results))
        fault_line = servo_fault_line(
            results.get('servo_fault_step'), plan.rig.servo.sample_period
        )
        if fault_line:
            print(fault_line)
        if summary.get('clock_mode') == 'wall':
            clock_line = wall_clock_line(results, plan.rig.servo.sample_period)
            if clock_line:
                print(clock_line)
    if 'failure' in summary:
        print(f'FAILED: {summary["failure"]}', file=sys.stderr)
    for node in crashed:
        print(
            f'--- {node.name} exited with {node.exit_code}; last lines of its output:\n'
            f'{node.tail()}',
            file=sys.stderr,
        )
    ok = 'failure' not in summary and not crashed and results.get('ok', False)
    if results and not results['ok']:
        for error in results['errors']:
            print(f'scenario error: {error}', file=sys.stderr)
    if not ok:  # what the nodes said went wrong (a crashed node's tail is printed above)
        reported = results.get('errors', [])
        for node in graph.nodes:
            if node not in crashed:
                for line in node.errors():
                    if not any(error in line for error in reported):  # not said twice
                        print(f'{node.name}: {line}', file=sys.stderr)
    return ok


def run(args: argparse.Namespace) -> int:
    """Run one scenario on the graph: plan, start, await, stop, summarise, report; return
    the exit code."""
    plan = plan_run(args)
    with domain_lease(args.domain_id) as domain:
        graph = Graph(plan.log_dir, node_environment(domain, args.multi_host, args.clock))
        print(
            f'rig {plan.rig_path.stem}, scenario {plan.scenario.name}, clock {args.clock}, '
            f'ROS_DOMAIN_ID {domain}, logs in {plan.log_dir}',
            flush=True,
        )
        started = time.monotonic()
        previous = {
            s: signal.signal(s, _raise_interrupted) for s in (signal.SIGINT, signal.SIGTERM)
        }
        nodes: dict[str, NodeProcess] = {}
        try:
            start_nodes(graph, plan, args, nodes)
            failure = await_results(graph, plan.results_path, started, args.timeout)
        except Interrupted as reason:
            failure = f'interrupted by {reason}'
        except (RuntimeError, TimeoutError, FileNotFoundError) as err:
            failure = str(err)
        finally:
            stop_nodes(graph, nodes)
            for sig, handler in previous.items():
                signal.signal(sig, handler)
        wall_time = time.monotonic() - started
    summary = summarise(plan, args, graph, domain, wall_time, failure)
    ok = report(summary, plan, graph)
    if args.results:
        Path(args.results).write_text(json.dumps(summary, indent=2))
    print(f'{"ok" if ok else "FAILED"} in {wall_time:.1f} s', flush=True)
    return 0 if ok else 1


def format_table_from_dict(results: dict) -> str:
    """The metrics table of a results dict (as written by the host)."""
    from tpsys_host.metrics import ErrorStatistic, MoveMetrics

    moves = []

    def number(value):
        return math.nan if value is None else value

    for entry in results.get('moves', []):
        values = {key: number(value) for key, value in entry.items()}
        for key, value in entry.items():
            if isinstance(value, dict):
                values[key] = ErrorStatistic(**{k: number(v) for k, v in value.items()})
        moves.append(MoveMetrics(**values))
    return format_table(moves)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``ros2 run tpsys_host orchestrate``."""
    parser = argparse.ArgumentParser(
        description='Run a scenario on the plant, servo and host nodes.'
    )
    parser.add_argument(
        '--rig', default=DEFAULT_RIG, help='rig name (air_y, ball_y, x_axis) or parameters file'
    )
    parser.add_argument(
        '--params-file',
        action='append',
        default=[],
        metavar='FILE',
        help="a further parameters file the nodes read after the rig's "
        '(repeatable): e.g. the servo belief scripts/identify.sh wrote',
    )
    parser.add_argument('--scenario', default=DEFAULT_SCENARIO, help='scenario name or YAML file')
    parser.add_argument(
        '--clock',
        choices=('sim', 'wall'),
        default='sim',
        help="'sim': deterministic lockstep (default); 'wall': real time",
    )
    parser.add_argument('--record', metavar='BAG_DIR', help='record a rosbag2 (MCAP) here')
    parser.add_argument(
        '--record-topics',
        default=','.join(DEFAULT_TOPICS),
        help='comma-separated topics to record (default: the batch logs, '
        'which hold every record in both clock modes, and the low-rate '
        "topics: %(default)s); add e.g. servo_state,encoder for PlotJuggler",
    )
    parser.add_argument('--results', metavar='FILE', help='write the results JSON here')
    parser.add_argument('--log-dir', help='node logs (default: a new temporary directory)')
    parser.add_argument(
        '--domain-id',
        type=int,
        help='ROS_DOMAIN_ID (default: a free one '
        f'in {DOMAIN_RANGE.start}..{DOMAIN_RANGE.stop - 1})',
    )
    parser.add_argument(
        '--timeout', type=float, default=600.0, help='give up after this many seconds (wall clock)'
    )
    parser.add_argument(
        '--realtime',
        action='store_true',
        help='run the plant and the servo with SCHED_FIFO priority (meant '
        'for the wall clock; needs the permission to)',
    )
    parser.add_argument(
        '--no-pin',
        action='store_true',
        help='do not pin the plant and the servo to a CPU each (nor host and recorder to '
        "the plant's)",
    )
    parser.add_argument(
        '--multi-host',
        action='store_true',
        help='let DDS discover peers on the subnet (default: localhost only)',
    )
    try:
        return run(parser.parse_args(argv))
    except (ParameterError, ScenarioError, FileSyntaxError, FileNotFoundError, DomainBusy) as err:
        print(f'error: {err}', file=sys.stderr)
        return 2
