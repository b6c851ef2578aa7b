"""What every ywagon node does the same way: parameters, executor, signals, exit codes.

* :func:`declare_config` declares one ROS parameter per configuration field, with a
  descriptor (description with unit, range, read-only) taken from its ParameterSpec, and
  returns the validated configuration; :class:`ConfigParameters` also validates
  run-time changes of the writable ones and hands a new snapshot to the node.
* :func:`run_node` is the main() of every executable: SIGINT and SIGTERM end the spin
  without a traceback, the node is destroyed and rclpy shut down, and a configuration
  error is one clear line on stderr and exit code 2.
"""

from __future__ import annotations

import dataclasses
import gc
import os
import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, Generic, TypeVar

import rclpy
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.exceptions import InvalidParameterValueException, ParameterException
from rclpy.impl.implementation_singleton import rclpy_implementation
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from ywagon_common.linux import PR_SET_TIMERSLACK, prctl
from ywagon_common.parameters import (
    ParameterError,
    ParameterSpec,
    build_config,
    coerce_value,
    parameter_fields,
)

ConfigT = TypeVar('ConfigT')
RCLError = rclpy_implementation.RCLError

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_CONFIGURATION = 2

#: How long one executor call may run before the loop checks for a stop request, in s
#: (re-entering the executor is not free: with 10 ms slices the lockstep's real-time
#: factor was 1.1-1.9 against 1.4-2.1, five runs each on a busy host).
SPIN_SLICE = 0.1
#: How often a steady-clock timer looks at the stop request and ends the spin, in s: well
#: below the plant's reference watchdog (reference_timeout, 50 ms), so that plant and
#: servo, sent SIGINT together, leave within it of each other (polled only between 0.1 s
#: slices, the plant, ticking on after the servo had gone, tripped it at shutdown).
STOP_POLL = 0.01

#: Timer slack of the node processes, ns.  Linux may end a thread's timed wait up to its
#: slack late -- 50 us by default, an eighth of the sample period -- to batch wake-ups.
TIMER_SLACK_NS = 1_000


def _descriptor(name: str, default: Any, spec: ParameterSpec) -> ParameterDescriptor:
    descriptor = ParameterDescriptor(
        name=name, description=spec.describe(), read_only=spec.read_only
    )
    if spec.choices:
        descriptor.additional_constraints = spec.allowed()
    if isinstance(default, bool):
        descriptor.type = ParameterType.PARAMETER_BOOL
    elif isinstance(default, int):
        descriptor.type = ParameterType.PARAMETER_INTEGER
        if spec.minimum is not None and spec.maximum is not None:
            descriptor.integer_range = [
                IntegerRange(from_value=int(spec.minimum), to_value=int(spec.maximum), step=1)
            ]
    elif isinstance(default, float):
        descriptor.type = ParameterType.PARAMETER_DOUBLE
        if spec.minimum is not None or spec.maximum is not None:
            low = -float('inf') if spec.minimum is None else float(spec.minimum)
            high = float('inf') if spec.maximum is None else float(spec.maximum)
            descriptor.floating_point_range = [
                FloatingPointRange(from_value=low, to_value=high, step=0.0)
            ]
    elif isinstance(default, str):
        descriptor.type = ParameterType.PARAMETER_STRING
    elif isinstance(default, tuple) and default and isinstance(default[0], str):
        descriptor.type = ParameterType.PARAMETER_STRING_ARRAY
    elif isinstance(default, tuple):
        descriptor.type = ParameterType.PARAMETER_DOUBLE_ARRAY
        if spec.minimum is not None or spec.maximum is not None:
            descriptor.additional_constraints = f'every element in {spec.allowed()}'
    return descriptor


def _widen_override(node: Node, name: str, default: Any) -> None:
    """Let an integer given for a floating-point parameter (`mass: 30` in a parameter file,
    `-p mass:=30`) stand as the float it is, where the conversion is exact: ROS would
    refuse the type.  (rclpy keeps the file's and command line's values in the node's
    _parameter_overrides until each parameter is declared.)"""
    overrides = getattr(node, '_parameter_overrides', {})
    override = overrides.get(name)
    if override is None:
        return
    value = override.value

    def exact(item: Any) -> bool:
        return isinstance(item, int) and not isinstance(item, bool) and abs(item) < 2**53

    if isinstance(default, float) and exact(value):
        overrides[name] = rclpy.Parameter(name, value=float(value))
    elif (
        isinstance(default, tuple)
        and not all(isinstance(d, str) for d in default)
        and isinstance(value, (list, tuple))
        and value
        and all(exact(v) or isinstance(v, float) for v in value)
        and any(exact(v) for v in value)
    ):
        overrides[name] = rclpy.Parameter(name, value=[float(v) for v in value])


def declare_config(node: Node, config_cls: type[ConfigT]) -> ConfigT:
    """Declare every field of config_cls as a ROS parameter and return the validated values.

    Raises ParameterError (or rclpy's InvalidParameterValueException for a scalar out of
    its descriptor range) naming the parameter, the value and the allowed range.
    """
    values = {}
    for name, default, spec in parameter_fields(config_cls):
        _widen_override(node, name, default)
        ros_default = list(default) if isinstance(default, tuple) else default
        descriptor = _descriptor(name, default, spec)
        if isinstance(default, tuple) and not default:
            parameter = node.declare_parameter(name, rclpy.Parameter.Type.DOUBLE_ARRAY, descriptor)
        else:
            parameter = node.declare_parameter(name, ros_default, descriptor)
        value = parameter.value
        if isinstance(default, tuple) and value is None:
            value = ()
        values[name] = coerce_value(name, value, default, spec)
    return build_config(config_cls, values)


class ConfigParameters(Generic[ConfigT]):
    """Keeps the node's configuration snapshot and validates run-time parameter changes.

    The snapshot is a frozen dataclass: the fast loop reads it, never get_parameter().
    A change is checked (type, range, cross-field rules in the config's __post_init__)
    before it is accepted; on_change then receives the new snapshot.
    """

    def __init__(
        self,
        node: Node,
        config_cls: type[ConfigT],
        on_change: Callable[[ConfigT], None] | None = None,
    ) -> None:
        self._config_cls = config_cls
        self._specs = {
            name: (default, spec) for name, default, spec in parameter_fields(config_cls)
        }
        self.config: ConfigT = declare_config(node, config_cls)
        self._pending: ConfigT | None = None
        self._on_change = on_change
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._apply)

    def _validate(self, parameters: list[rclpy.Parameter]) -> SetParametersResult:
        changes = {}
        for item in parameters:
            if item.name not in self._specs:
                continue  # use_sim_time and other parameters not ours
            default, spec = self._specs[item.name]
            value = item.value
            if isinstance(default, tuple) and value is None:
                value = ()
            try:
                changes[item.name] = coerce_value(item.name, value, default, spec)
            except ParameterError as err:
                return SetParametersResult(successful=False, reason=str(err))
        if not changes:
            self._pending = None
            return SetParametersResult(successful=True)
        try:
            self._pending = dataclasses.replace(self.config, **changes)
        except (ParameterError, ValueError) as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _apply(self, parameters: list[rclpy.Parameter]) -> None:
        if self._pending is None:
            return
        self.config, self._pending = self._pending, None
        if self._on_change is not None:
            self._on_change(self.config)


def make_executor() -> Any:
    """Return the executor chosen by YWAGON_EXECUTOR: 'events' (default) or 'single'.

    rclpy's EventsExecutor (C++) halves the per-message overhead of the Python
    SingleThreadedExecutor; see the README's performance section.
    """
    kind = os.environ.get('YWAGON_EXECUTOR', 'events')
    if kind == 'single':
        return SingleThreadedExecutor()
    if kind == 'events':
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    raise ValueError(f"YWAGON_EXECUTOR must be 'events' or 'single', got {kind!r}")


class _StopRequest:
    """Set by SIGINT/SIGTERM; the spin loop polls it between executor slices."""

    def __init__(self) -> None:
        self.signal_number: int | None = None

    def __call__(self, signal_number: int, _frame: Any) -> None:
        self.signal_number = signal_number


def scheduling() -> str:
    """This process's scheduling, for the ready line: 'SCHED_FIFO 50 on CPUs [0]',
    'SCHED_OTHER nice 0' (the CPUs only when pinned to fewer than all)."""
    policy = os.sched_getscheduler(0)
    if policy in (os.SCHED_FIFO, os.SCHED_RR):
        name = 'SCHED_FIFO' if policy == os.SCHED_FIFO else 'SCHED_RR'
        text = f'{name} {os.sched_getparam(0).sched_priority}'
    else:
        text = f'SCHED_OTHER nice {os.getpriority(os.PRIO_PROCESS, 0)}'
    cpus = os.sched_getaffinity(0)
    if len(cpus) < (os.cpu_count() or 1):
        text += f' on CPUs {sorted(cpus)}'
    return text


#: The Fast DDS profile of use_loopback_transport (installed with this package).
LOOPBACK_PROFILE = Path(__file__).resolve().parent / 'fastdds_loopback.xml'
#: The same with more initial discovery announcements, for sim-clock runs (see the file).
FAST_DISCOVERY_PROFILE = LOOPBACK_PROFILE.with_name('fastdds_loopback_fast_discovery.xml')


def use_loopback_transport(environment: dict[str, str] | os._Environ = os.environ) -> bool:
    """Localhost-only discovery over UDP on 127.0.0.1, without shared memory.

    Applies when ROS_AUTOMATIC_DISCOVERY_RANGE is LOCALHOST (the project's default) and
    YWAGON_SHARED_MEMORY is not 1 (a switch to compare with rmw's own transports): then
    rmw_fastrtps adds Fast DDS's shared-memory transport, whose port health check sleeps
    333 ms with the participant's send lock held when a joining process (ros2 topic echo,
    a recorder) is first sent to, and the control loop stalls.  The same localhost-only
    graph is built from LOOPBACK_PROFILE instead (see the file).  Any other range -- a
    user's multi-host opt-in -- is left alone.  YWAGON_FAST_DISCOVERY=1 (the orchestrator's
    sim-clock runs) takes FAST_DISCOVERY_PROFILE, the same graph with more initial
    discovery announcements.  Returns True when it changed the environment; raises
    RuntimeError if the profile is missing (running on without it would not be
    localhost-only).  Call it before rclpy.init.
    """
    if (
        environment.get('ROS_AUTOMATIC_DISCOVERY_RANGE') != 'LOCALHOST'
        or environment.get('YWAGON_SHARED_MEMORY') == '1'
    ):
        return False
    fast = environment.get('YWAGON_FAST_DISCOVERY') == '1'
    profile = FAST_DISCOVERY_PROFILE if fast else LOOPBACK_PROFILE
    if not profile.is_file():
        raise RuntimeError(f'{profile} is missing: cannot keep DDS on localhost')
    environment['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SYSTEM_DEFAULT'
    environment['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(profile)
    environment['SKIP_DEFAULT_XML_FILE'] = '1'  # no ./DEFAULT_FASTRTPS_PROFILES.xml
    return True


#: Niceness the control loop's nodes (plant, servo) ask for: ahead of a ``ros2 topic echo``
#: or a recorder on a 2-core machine (measured: an echo of a per-cycle topic takes a core).
#: YWAGON_LOOP_NICENESS overrides it; without the permission (CAP_SYS_NICE) the nodes run
#: at their inherited niceness and say so.
LOOP_NICENESS = -10


def raise_priority(niceness: int) -> bool:
    """Lower this process's niceness to niceness (YWAGON_LOOP_NICENESS if set) if it is
    higher, before any thread is started: the middleware's threads inherit it.  False
    when that is not permitted."""
    wanted = int(os.environ.get('YWAGON_LOOP_NICENESS', niceness))
    if wanted >= os.getpriority(os.PRIO_PROCESS, 0):
        return True
    try:
        os.setpriority(os.PRIO_PROCESS, 0, wanted)
    except PermissionError:
        return False
    return True


def run_node(
    make_node: Callable[[], Node], args: list[str] | None = None, niceness: int | None = None
) -> int:
    """Create a node, spin it until a signal or its ``finished`` future, and clean up.

    The node may define ``finished: rclpy.task.Future``; its result (an int) becomes the
    exit code.  niceness: ask for it first (raise_priority; the loop's nodes).  Returns
    the exit code: 0 after a signal, 2 for a configuration error.
    """
    prctl(PR_SET_TIMERSLACK, TIMER_SLACK_NS)  # before rclpy starts the middleware's threads
    if niceness is not None and not raise_priority(niceness):
        print(
            f'[WARN] niceness {niceness} is not permitted here (it needs CAP_SYS_NICE): the '
            'loop runs at the niceness it was started with',
            file=sys.stderr,
            flush=True,
        )
    use_loopback_transport()
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RCLError as err:  # e.g. a parameter file ROS cannot parse
        print(f'[FATAL] configuration error: {str(err).strip()}', file=sys.stderr, flush=True)
        return EXIT_CONFIGURATION
    stop = _StopRequest()
    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    node = None
    exit_code = EXIT_OK
    try:
        try:
            node = make_node()
        except (
            ParameterError,
            InvalidParameterValueException,
            ParameterException,
            ValueError,
        ) as err:
            print(f'[FATAL] configuration error: {err}', file=sys.stderr, flush=True)
            return EXIT_CONFIGURATION
        # Everything built so far lives as long as the node: out of the collector's way,
        # so that a collection in the loop scans only the loop's own objects.
        gc.freeze()
        finished: Future = getattr(node, 'finished', None) or Future()

        def end_on_stop_request() -> None:
            if stop.signal_number is not None and not finished.done():
                finished.set_result(EXIT_OK)

        node.create_timer(
            STOP_POLL, end_on_stop_request, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )
        executor = make_executor()
        executor.add_node(node)
        while stop.signal_number is None and not finished.done() and rclpy.ok():
            executor.spin_until_future_complete(finished, timeout_sec=SPIN_SLICE)
        if finished.done():
            exit_code = int(finished.result() or EXIT_OK)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return exit_code
