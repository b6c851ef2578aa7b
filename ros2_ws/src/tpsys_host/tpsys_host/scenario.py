"""Scenarios (lists of moves and holds) and the host's sequencing logic (no rclpy).

A scenario file (YAML):

    name: default
    start_time: 0.1            # s after step 0: when the first move starts
    moves:
      - {by: 0.1, hold: 0.3}   # relative to the previous target (the start position)
      - {target: 0.2, hold: 0.3, max_velocity: 1.0}
      - {by: 0.5, profile: constant_velocity, cruise_velocity: 0.5, hold: 0.2}
      - {by: 1.0, profile: cat_ear, cruise_velocity: 1.8, window_start: 0.6,
         window_end: 0.7, hold: 0.2}

``hold`` is the time from the end of the move's reference trajectory to the start of
the next move: the window in which overshoot, undershoot and settling are measured.
A move may state bounds its metrics must keep, or the run fails:

      - {by: 0.01, hold: 0.2, expect: {overshoot_um: 10, settling_ms: 50}}

(keys: undershoot_um, overshoot_um, settling_ms, position_rms_um, position_peak_um).

A scenario may also inject faults into the rig (FaultCommands to the plant), at times
from step 0, and then expects the servo to react:

    faults:
      - {at: 0.3, fault: air_pressure_loss}          # inject: true (default) or false
    observe: 0.6              # s of records after the servo's fault, then the end

Faults come at least EARLIEST_FAULT after step 0.  A servo fault after the first
injection (and before the scenario's end) is then no error: the scenario ends
``observe`` after it, the move whose window it falls in (its motion or its hold) has no
metrics, later moves are not sent, and the result gives its step (``servo_fault_step``).
With a late start (wall clock) the faults shift with the first move.

:class:`ScenarioRunner` is the TPSys side as a plain class: it is fed the servo's
per-cycle records (and optionally the plant's truth), says which commands to send
with which start step, and computes each move's metrics when its window closes.  All
its decisions depend on step indices only, never on wall time, so a sim-clock run is
reproducible.
"""

from __future__ import annotations

import hashlib
import math
import struct
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from tpsys_host.metrics import MoveMetrics, MoveSignals, move_metrics
from ywagon_common.parameters import FileSyntaxError, load_yaml
from ywagon_plant.faults import FaultKind
from ywagon_servo.servo_core import MotionState, MoveRequest, Profile, Reason

#: Scenario profile names -> the servo's profiles (STOP is no scenario move).
PROFILES = {profile.name.lower(): profile for profile in Profile if profile is not Profile.STOP}
#: The motion states the runner tests, as module constants (records carry ints).
_MOVING, _FAULT = int(MotionState.MOVING), int(MotionState.FAULT)
#: Shortest time between sending a command and its start, s: covers transport latency
#: and the host's batching of records (at several times real time in sim mode).
MINIMUM_LEAD = 0.05
#: A move whose reference has not ended after this long (sim time) fails the scenario, s.
MAXIMUM_MOVE_TIME = 60.0
#: Earliest time of a scenario fault, s: the host sends the faults a lead ahead of the
#: first batch of records it sees.
EARLIEST_FAULT = 2 * MINIMUM_LEAD
#: Scenario fault names -> ywagon_msgs/FaultCommand FAULT_* values (= FaultKind's).
FAULTS = {kind.name.lower(): int(kind) for kind in FaultKind}
#: A run fails when the servo's current stays saturated longer than this, s.
MAXIMUM_SATURATION = 0.02
#: A wall-clock run fails when more of its periods than this ran without their own
#: sample (missed at the servo) or reference (late at the plant).
MAXIMUM_LATE_FRACTION = 0.20
#: The bounds a move may state (``expect``): key -> (metric, scale of the key's unit).
EXPECTATIONS = {
    'undershoot_um': ('undershoot', 1e6),
    'overshoot_um': ('overshoot', 1e6),
    'settling_ms': ('settling_time', 1e3),
    'position_rms_um': ('position_error.rms', 1e6),
    'position_peak_um': ('position_error.peak', 1e6),
}


class ScenarioError(ValueError):
    """The scenario file is not valid; the message says where and why."""


@dataclass(frozen=True)
class ScenarioMove:
    """One move: absolute target or relative distance, limits (0: rig maximum), hold (s)."""

    hold: float
    target: float | None = None
    by: float | None = None
    profile: str = 'point_to_point'
    max_velocity: float = 0.0
    max_acceleration: float = 0.0
    max_jerk: float = 0.0
    cruise_velocity: float = 0.0
    window_start: float = 0.0
    window_end: float = 0.0
    expect: tuple[tuple[str, float], ...] = ()

    def target_from(self, start: float) -> float:
        """The absolute target (m) of this move when it starts at start (m)."""
        if self.target is not None:
            return self.target
        if self.by is None:
            raise ScenarioError('a move needs a target or a by')
        return start + self.by


@dataclass(frozen=True)
class ScenarioFault:
    """A fault injected into (or cleared from) the rig at a time after step 0 (s)."""

    at: float
    fault: str
    inject: bool = True


@dataclass(frozen=True)
class Scenario:
    """A named sequence of moves; the first starts start_time (s) after step 0.

    faults: injected into the rig; observe: with faults, how long the records go on
    after the servo's fault (s).  plant, servo: parameter values this scenario sets on
    the rig (the bench set-up it needs, e.g. the frame shaken by hand for Table 6.2),
    as (name, value) pairs.
    """

    name: str
    moves: tuple[ScenarioMove, ...]
    start_time: float = 0.1
    faults: tuple[ScenarioFault, ...] = ()
    observe: float = 0.5
    plant: tuple[tuple[str, Any], ...] = ()
    servo: tuple[tuple[str, Any], ...] = ()


_MOVE_KEYS = {
    'hold',
    'target',
    'by',
    'profile',
    'max_velocity',
    'max_acceleration',
    'max_jerk',
    'cruise_velocity',
    'window_start',
    'window_end',
    'expect',
}


def _number(where: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ScenarioError(f'{where}: {key} must be a finite number, got {value!r}')
    return float(value)


def parse_scenario(document: dict[str, Any], source: str = 'scenario') -> Scenario:
    """Validate a scenario document (as loaded from YAML)."""
    if (
        not isinstance(document, dict)
        or not isinstance(document.get('moves'), list)
        or not document['moves']
    ):
        raise ScenarioError(f'{source}: needs a non-empty list "moves"')
    start_time = _number(source, 'start_time', document.get('start_time', 0.1))
    if start_time < MINIMUM_LEAD:
        raise ScenarioError(f'{source}: start_time must be at least {MINIMUM_LEAD} s')
    moves = []
    for index, entry in enumerate(document['moves']):
        where = f'{source}: move {index + 1}'
        if not isinstance(entry, dict):
            raise ScenarioError(f'{where}: must be a mapping')
        unknown = set(entry) - _MOVE_KEYS
        if unknown:
            raise ScenarioError(f'{where}: unknown keys {sorted(unknown)}')
        if ('target' in entry) == ('by' in entry):
            raise ScenarioError(f'{where}: give exactly one of "target" and "by"')
        profile = entry.get('profile', 'point_to_point')
        if not isinstance(profile, str) or profile not in PROFILES:
            raise ScenarioError(f'{where}: profile must be one of {sorted(PROFILES)}')
        values = {
            key: _number(where, key, entry[key])
            for key in entry
            if key not in ('profile', 'expect')
        }
        if 'hold' not in values:
            raise ScenarioError(f'{where}: needs "hold" (s)')
        if values['hold'] < MINIMUM_LEAD:
            raise ScenarioError(f'{where}: hold must be at least {MINIMUM_LEAD} s')
        moves.append(ScenarioMove(profile=profile, expect=_parse_expect(entry, where), **values))
    faults = _parse_faults(document.get('faults', []), source)
    observe = _number(source, 'observe', document.get('observe', 0.5))
    if observe < MINIMUM_LEAD:
        raise ScenarioError(f'{source}: observe must be at least {MINIMUM_LEAD} s')
    unknown = set(document) - {
        'name',
        'start_time',
        'moves',
        'faults',
        'observe',
        'plant',
        'servo',
    }
    if unknown:
        raise ScenarioError(f'{source}: unknown keys {sorted(unknown)}')
    settings = {}
    for node in ('plant', 'servo'):
        values = document.get(node, {}) or {}
        if not isinstance(values, dict) or not all(isinstance(k, str) for k in values):
            raise ScenarioError(f'{source}: {node} must map parameter names to values')
        settings[node] = tuple(values.items())
    return Scenario(
        name=str(document.get('name', source)),
        moves=tuple(moves),
        start_time=start_time,
        faults=faults,
        observe=observe,
        **settings,
    )


def _parse_expect(entry: dict, where: str) -> tuple[tuple[str, float], ...]:
    """A move's expected bounds, validated."""
    expect = entry.get('expect', {})
    if not isinstance(expect, dict) or set(expect) - set(EXPECTATIONS):
        raise ScenarioError(f'{where}: expect must map some of {sorted(EXPECTATIONS)} to bounds')
    bounds = tuple((key, _number(where, f'expect.{key}', value)) for key, value in expect.items())
    if any(bound < 0.0 for _, bound in bounds):
        raise ScenarioError(f'{where}: expected bounds must not be negative')
    return bounds


def _parse_faults(entries: Any, source: str) -> tuple[ScenarioFault, ...]:
    """The scenario's faults, validated."""
    if not isinstance(entries, list):
        raise ScenarioError(f'{source}: faults must be a list')
    faults = []
    for index, entry in enumerate(entries):
        where = f'{source}: fault {index + 1}'
        if not isinstance(entry, dict) or set(entry) - {'at', 'fault', 'inject'}:
            raise ScenarioError(f'{where}: must be a mapping of at, fault and inject')
        fault = entry.get('fault')
        if not isinstance(fault, str) or fault not in FAULTS:
            raise ScenarioError(f'{where}: fault must be one of {sorted(FAULTS)}')
        at = _number(where, 'at', entry.get('at'))
        if at < EARLIEST_FAULT:
            raise ScenarioError(f'{where}: at must be at least {EARLIEST_FAULT} s')
        inject = entry.get('inject', True)
        if not isinstance(inject, bool):
            raise ScenarioError(f'{where}: inject must be true or false')
        faults.append(ScenarioFault(at, fault, inject))
    return tuple(faults)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file (ScenarioError naming the file and line of a
    YAML syntax error)."""
    path = Path(path)
    try:
        document = load_yaml(path)
    except FileSyntaxError as err:
        raise ScenarioError(str(err)) from err
    return parse_scenario(document, path.stem)


@dataclass(frozen=True)
class PlannedCommand:
    """A command to send now: move id, absolute target (m), start step, the move."""

    move_id: int
    target_position: float
    start_step: int
    move: ScenarioMove

    def request(self) -> MoveRequest:
        """The servo's request for this command."""
        move = self.move
        return MoveRequest(
            move_id=self.move_id,
            profile=PROFILES[move.profile],
            target_position=self.target_position,
            start_step=self.start_step,
            max_velocity=move.max_velocity,
            max_acceleration=move.max_acceleration,
            max_jerk=move.max_jerk,
            cruise_velocity=move.cruise_velocity,
            window_start=move.window_start,
            window_end=move.window_end,
        )


@dataclass(frozen=True)
class PlannedFault:
    """A fault command to send: ywagon_msgs/FaultCommand FAULT_* value, inject or clear,
    and the step it takes effect at."""

    fault: int
    inject: bool
    step: int


class ServoRecord(Protocol):
    """What the runner reads of a servo cycle (ywagon_msgs/ServoState or ServoCycle)."""

    step: int
    move_id: int
    state: int
    reference_position: float
    reference_velocity: float
    reference_acceleration: float
    measured_position: float
    estimated_velocity: float
    current_command: float
    saturated: bool


class TruthRecord(Protocol):
    """What the runner reads of the plant's truth (ywagon_msgs/PlantTruth or PlantSample)."""

    step: int
    velocity: float
    acceleration: float
    reference_late: bool


def _layout(
    name: str, doc: str, fields: tuple[tuple[str, str], ...]
) -> tuple[Callable[[Any], bytes], np.dtype]:
    """A record's packed little-endian layout from (attribute, struct code) pairs.

    Returns the function ``name`` that packs a record's attributes and the numpy dtype
    that reads rows of them back.  The function's attribute reads are compiled in, as
    dataclasses compiles __init__: twice as fast as operator.attrgetter, and it runs
    for every record.
    """
    namespace = {'pack': struct.Struct('<' + ''.join(code for _, code in fields)).pack}
    reads = ', '.join(f'record.{attribute}' for attribute, _ in fields)
    exec(f'def {name}(record):\n    return pack({reads})\n', namespace)
    function = namespace[name]
    function.__doc__, function.__module__ = doc, __name__
    return function, np.dtype([(attribute, '<' + code) for attribute, code in fields])


#: The float fields of ywagon_msgs/ServoState the runner packs, in message order.
SERVO_FLOAT_FIELDS = (
    'reference_position',
    'reference_velocity',
    'reference_acceleration',
    'reference_jerk',
    'measured_position',
    'estimated_position',
    'estimated_velocity',
    'estimated_disturbance',
    'position_error',
    'velocity_error',
    'integral_error',
    'current_feedforward_acceleration',
    'current_feedforward_friction',
    'current_feedforward_cogging',
    'current_disturbance_compensation',
    'current_feedback',
    'current_command',
)
servo_record_bytes, _SERVO_ROW = _layout(
    'servo_record_bytes',
    'The deterministic part of a servo record, packed (compute_time excluded).',
    (
        ('step', 'q'),
        ('move_id', 'I'),
        ('state', 'B'),
        *((name, 'd') for name in SERVO_FLOAT_FIELDS),
        ('saturated', '?'),
        ('amplifier_enable', '?'),
        ('encoder_ticks', 'q'),
        ('encoder_ok', '?'),
        ('amplifier_ready', '?'),
        ('current_monitor', 'd'),
        ('applied_step', 'q'),
    ),
)
_TRUTH_FIELDS = (
    'position',
    'velocity',
    'acceleration',
    'current',
    'motor_force',
    'friction_force',
    'cogging_force',
    'disturbance_force',
    'payload_displacement',
    'scale_displacement',
    'encoder_offset',
)
truth_record_bytes, _TRUTH_ROW = _layout(
    'truth_record_bytes',
    'A plant truth record, packed.',
    (
        ('step', 'q'),
        *((name, 'd') for name in _TRUTH_FIELDS),
        ('stuck', '?'),
        ('reference_late', '?'),
    ),
)


class _Channel:
    """One record stream: each new step's record packed once, a digest, a gap count.

    The packed records are both the rows that windows read back and what the digest
    covers (those up to the scenario's final step: a prefix, as steps only grow).
    """

    def __init__(self, pack: Callable[[Any], bytes], row: np.dtype) -> None:
        self._pack = pack
        self._row = row
        self._rows = bytearray()
        self.first_step: int | None = None
        self.last_step: int | None = None
        self.gaps = 0
        self.skipped = 0  # steps missing in all gaps

    def accept(self, record: Any) -> bool:
        """Record a new step; False for an old one.  Counts a gap when steps were skipped."""
        step = record.step
        last = self.last_step
        if last is None:
            self.first_step = step
        elif step != last + 1:
            if step <= last:
                return False
            self.gaps += 1
            self.skipped += step - last - 1
        self.last_step = step
        self._rows += self._pack(record)
        return True

    def digest(self, final_step: int | None) -> str:
        """SHA-256 (hex) of the packed records up to final_step (None: all of them)."""
        rows = self._rows
        if final_step is not None:
            steps = np.frombuffer(rows, self._row)['step']
            rows = rows[: int(np.searchsorted(steps, final_step, 'right')) * self._row.itemsize]
        return hashlib.sha256(rows).hexdigest()

    def window(self, names: tuple[str, ...], first: int, last: int) -> dict[str, np.ndarray]:
        """Columns (by name) for steps first..last (inclusive); NaN where not recorded."""
        columns = {name: np.full(last - first + 1, math.nan) for name in names}
        if self.first_step is None:
            return columns
        # Row i holds a step in [first_step + i, first_step + i + skipped]: read only the
        # rows that can be in the window (a bytearray slice is a copy, not a view).
        size = self._row.itemsize
        lo = max(0, first - self.first_step - self.skipped)
        hi = max(lo, last - self.first_step + 1)
        rows = np.frombuffer(self._rows[lo * size : hi * size], self._row)
        steps = rows['step']
        if steps.size == last - first + 1 and steps[0] == first and steps[-1] == last:
            return {name: rows[name].astype(np.float64) for name in names}  # no gap
        inside = (steps >= first) & (steps <= last)
        where = steps[inside] - first
        for name, values in columns.items():
            values[where] = rows[name][inside]
        return columns


#: The servo columns a move's evaluation reads.
_WINDOW_SERVO_COLUMNS = (
    'reference_position',
    'reference_velocity',
    'reference_acceleration',
    'measured_position',
    'estimated_velocity',
    'current_command',
    'saturated',
)


def servo_fault_line(servo_fault_step: int | None, period: float) -> str:
    """One line on the servo's fault in a scenario that injected faults ('' without one)."""
    if servo_fault_step is None:
        return ''
    return (
        f'servo fault at step {servo_fault_step} ({servo_fault_step * period:.4f} s), '
        'after the injected fault: the moves it interrupted have no metrics'
    )


@dataclass
class _MoveProgress:
    planned: PlannedCommand
    start_position: float
    #: the step the servo's records show the move begun at: the planned step in sim
    #: time; on the wall clock earlier by the periods the rig lost after the command was
    #: planned (the command's start is a time, and a stalled rig's steps lag it)
    start_step: int | None = None
    reference_end_step: int | None = None
    window_end_step: int | None = None
    metrics: MoveMetrics | None = None


@dataclass(frozen=True)
class ScenarioResult:
    """Outcome of a scenario: per-move metrics, errors, and signal digests."""

    scenario: str
    moves: list[MoveMetrics]
    errors: list[str]
    servo_digest: str
    truth_digest: str
    first_step: int | None
    last_step: int | None
    data_gaps: int
    servo_fault_step: int | None = None
    missed_periods: int = 0
    late_periods: int = 0
    longest_saturation: float = 0.0

    @property
    def ok(self) -> bool:
        """True when every move was executed and evaluated."""
        return not self.errors

    def as_dict(self) -> dict:
        """Plain dict for the JSON results file."""
        return {
            'scenario': self.scenario,
            'ok': self.ok,
            'errors': self.errors,
            'moves': [m.as_dict() for m in self.moves],
            'servo_digest': self.servo_digest,
            'truth_digest': self.truth_digest,
            'first_step': self.first_step,
            'last_step': self.last_step,
            'data_gaps': self.data_gaps,
            'servo_fault_step': self.servo_fault_step,
            'missed_periods': self.missed_periods,
            'late_periods': self.late_periods,
            'longest_saturation': self.longest_saturation,
        }


class ScenarioRunner:
    """Sequences a scenario against a servo and evaluates it, from step-indexed records.

    period: sample period in s.  use_truth: wait for the plant's truth before evaluating
    a move (velocity and acceleration errors from it); otherwise use the servo's
    estimated velocity and report NaN acceleration errors.  wall_clock: a wall-clock run.
    When the first record comes too late for the scenario's start_time, the first move
    starts at that record's step plus the lead instead of failing (the first records
    reach a host on a loaded machine whenever they do; in sim mode the lockstep waits for
    the host, so a late first record is an error).  And steps missing from the servo's
    records are periods the servo missed (no sample reached it), not lost data: they
    count, with the periods the plant ran on a held reference, against
    MAXIMUM_LATE_FRACTION.

    The verdict (result().errors) also fails a run whose current stayed saturated
    longer than MAXIMUM_SATURATION, and a move that broke a bound it states (expect).
    """

    def __init__(
        self,
        scenario: Scenario,
        period: float,
        *,
        use_truth: bool = True,
        wall_clock: bool = False,
        settle_window: float = 1e-6,
    ) -> None:
        self.scenario = scenario
        self._period = period
        self._use_truth = use_truth
        self._wall_clock = wall_clock
        self._saturated_run = 0  # servo records in a row with a saturated current
        self._longest_saturation = 0
        self._late_periods = 0  # truth records whose period ran on a held reference
        self._settle_window = settle_window
        self._lead_steps = self._steps(MINIMUM_LEAD)
        self._plan_faults(0)
        #: The step of the servo's first fault record, when the scenario injected one.
        self.servo_fault_step: int | None = None
        #: Commands the servo refused for a fault, after an injection: an error unless
        #: its fault shows in the records (a command in flight when the fault came).
        self._refused_in_fault: list[str] = []
        self._servo = _Channel(servo_record_bytes, _SERVO_ROW)
        self._truth = _Channel(truth_record_bytes, _TRUTH_ROW)
        self._moves: list[_MoveProgress] = []
        self._evaluated = 0  # the moves evaluated so far, in order
        self._due: int | None = None  # the next step to evaluate at (see _next_due)
        self._errors: list[str] = []
        #: True when every move is evaluated or the scenario failed (a plain attribute,
        #: not a property: the in-process loop reads it every period).
        self.finished = False
        self._final_step: int | None = None

    def _fail(self, message: str) -> None:
        """The scenario fails with this error."""
        self._errors.append(message)
        self.finished = True

    @property
    def lead_steps(self) -> int:
        """Commands planned from a record of step s start at s + lead_steps or later."""
        return self._lead_steps

    @property
    def final_step(self) -> int | None:
        """Last step of the scenario, once known."""
        return self._final_step

    def _plan_faults(self, delay: int) -> None:
        """The scenario's fault commands (self.faults, to send before their steps), delay
        steps after their times, and the first injection's step."""
        self.faults = [
            PlannedFault(FAULTS[f.fault], f.inject, self._steps(f.at) + delay)
            for f in self.scenario.faults
        ]
        injections = [f.step for f in self.faults if f.inject]
        self._first_injection = min(injections) if injections else None

    def _steps(self, seconds: float) -> int:
        return max(1, round(seconds / self._period))

    def _plan(self, index: int, start_step: int, start_position: float) -> PlannedCommand:
        move = self.scenario.moves[index]
        target = move.target_from(start_position)
        planned = PlannedCommand(index + 1, target, start_step, move)
        self._moves.append(_MoveProgress(planned, start_position))
        return planned

    def on_servo_record(self, record: ServoRecord) -> list[PlannedCommand]:
        """Take one servo cycle; return the commands to send now."""
        step = record.step
        if self.finished or not self._servo.accept(record):
            return []
        if record.saturated:
            self._saturated_run += 1
            if self._saturated_run > self._longest_saturation:
                self._longest_saturation = self._saturated_run
        else:
            self._saturated_run = 0
        commands = []
        if not self._moves:
            planned_start = self._steps(self.scenario.start_time)
            first = max(planned_start, step + self._lead_steps)
            if first > planned_start and not self._wall_clock:
                self._fail(
                    f'the host saw the servo first at step {step}, too late '
                    f'for a start at {self.scenario.start_time} s'
                )
                return []
            if first > planned_start:  # a late start: the faults move with the first move
                self._plan_faults(first - planned_start)
            commands.append(self._plan(0, first, record.reference_position))
        observing = self.servo_fault_step is not None  # only the end is awaited then
        if (
            record.state == _FAULT
            and not observing
            and (self._final_step is None or step <= self._final_step)
        ):
            if self._first_injection is None or step < self._first_injection:
                self._fail(f'servo fault at step {step} during move {len(self._moves)}')
            else:
                self._observe_fault(step)
            return commands
        current = self._moves[-1]
        planned = current.planned
        if current.start_step is None and record.move_id == planned.move_id:
            if record.state == _MOVING:
                current.start_step = step
                self._end_previous_window(step)
        begun = current.start_step is not None or step >= planned.start_step
        if current.reference_end_step is None and begun and not observing:
            if record.move_id == planned.move_id and record.state != _MOVING:
                current.reference_end_step = step
                # (load_scenario already refuses a hold below the lead)
                next_start = step + max(self._steps(planned.move.hold), self._lead_steps)
                current.window_end_step = next_start - 1
                if self._due is None:
                    self._due = current.window_end_step
                index = len(self._moves)
                if index < len(self.scenario.moves):
                    commands.append(self._plan(index, next_start, planned.target_position))
                else:
                    self._final_step = next_start - 1
            elif (step - planned.start_step) * self._period > MAXIMUM_MOVE_TIME:
                self._fail(f'move {planned.move_id} did not end within {MAXIMUM_MOVE_TIME} s')
        if self._due is not None and step >= self._due:
            self._evaluate_ready()
        return commands

    def _end_previous_window(self, step: int) -> None:
        """The servo began the newest move at step: the window of the move before it ends
        there if it was planned to end later (on the wall clock, when the rig lost periods
        after the newest move was planned), so that it holds none of the next move."""
        if len(self._moves) < 2:
            return
        previous = self._moves[-2]
        end = previous.window_end_step
        if previous.metrics is None and end is not None and step <= end:
            previous.window_end_step = step - 1
            if self._due == end:
                self._due = step - 1

    def on_truth_record(self, record: TruthRecord) -> None:
        """Take one sample of the plant's truth."""
        if not self.finished and self._truth.accept(record):
            if record.reference_late:
                self._late_periods += 1
            if self._due is not None and record.step >= self._due:
                self._evaluate_ready()

    def on_command_rejected(self, move_id: int, message: str, reason: int = 0) -> None:
        """The servo rejected a command (reason: ServoStatus REASON_*): the scenario fails
        with its message.  Not yet when the servo refused it for a fault after an
        injection: the command was in flight when an injected fault came, and the
        records show the fault (an error only if they never do)."""
        refusal = f'move {move_id} rejected: {message}'
        if reason == Reason.FAULT_ACTIVE and self._first_injection is not None:
            self._refused_in_fault.append(refusal)
            return
        self._fail(refusal)

    def abort(self, reason: str) -> None:
        """The host could not carry the scenario out: it fails with this reason."""
        self._fail(reason)

    def _observe_fault(self, step: int) -> None:
        """The servo reacted to an injected fault at step: record for scenario.observe
        more, no further moves; the move it interrupted is not evaluated."""
        self.servo_fault_step = step
        self._final_step = step + self._steps(self.scenario.observe)
        self._due = self._next_due()

    def _covered(self, step: int) -> bool:
        """True when the servo records (and the truth, if used) have reached step."""
        servo_last = self._servo.last_step
        return (
            servo_last is not None
            and servo_last >= step
            and (
                not self._use_truth
                or (self._truth.last_step is not None and self._truth.last_step >= step)
            )
        )

    def _evaluate_ready(self) -> None:
        """Evaluate, in order, the moves whose windows the records now cover; after the
        servo's fault, end the scenario once they cover its observation."""
        while self._due is not None and self._covered(self._due):
            if self.servo_fault_step is not None and self._due == self._final_step:
                self.finished = True
                return
            progress = self._moves[self._evaluated]
            progress.metrics = self._evaluate(progress)
            self._evaluated += 1
            if self._evaluated == len(self.scenario.moves):
                self.finished = True
            self._due = self._next_due()

    def _next_due(self) -> int | None:
        """The next step at which to evaluate: the next move's window end (None while
        unknown), or after the servo's fault the end of its observation (a move whose
        window reaches the fault is not evaluated)."""
        following = self._moves[self._evaluated : self._evaluated + 1]
        due = following[0].window_end_step if following else None
        if self.servo_fault_step is not None and (due is None or due >= self.servo_fault_step):
            return self._final_step
        return due

    def _evaluate(self, progress: _MoveProgress) -> MoveMetrics:
        first, last = progress.planned.start_step, progress.window_end_step
        if progress.start_step is not None:
            first = progress.start_step
        reference_end = progress.reference_end_step
        if last is None or reference_end is None:
            raise RuntimeError(
                f'move {progress.planned.move_id} evaluated before its window is known'
            )
        servo = self._servo.window(_WINDOW_SERVO_COLUMNS, first, last)
        if self._use_truth:
            truth = self._truth.window(('velocity', 'acceleration'), first, last)
            velocity, acceleration = truth['velocity'], truth['acceleration']
        else:
            velocity = servo['estimated_velocity']
            acceleration = np.full(last - first + 1, math.nan)
        signals = MoveSignals(
            period=self._period,
            reference_position=servo['reference_position'],
            reference_velocity=servo['reference_velocity'],
            reference_acceleration=servo['reference_acceleration'],
            measured_position=servo['measured_position'],
            velocity=velocity,
            acceleration=acceleration,
            current=servo['current_command'],
            saturated=servo['saturated'] > 0.5,
            reference_end=reference_end - first,
        )
        return move_metrics(
            progress.planned.move_id,
            progress.start_position,
            progress.planned.target_position,
            signals,
            self._settle_window,
        )

    def result(self) -> ScenarioResult:
        """The outcome so far (complete once finished), with the verdict in its errors."""
        missed = self._servo.skipped if self._wall_clock else 0
        gaps = (0 if self._wall_clock else self._servo.gaps) + self._truth.gaps
        errors = list(self._errors)
        if self.servo_fault_step is None:
            errors += self._refused_in_fault
        if gaps:
            errors.append(f'{gaps} gaps in the recorded signals: metrics are incomplete')
        moves = [m.metrics for m in self._moves if m.metrics is not None]
        errors += self._verdict(moves, missed)
        return ScenarioResult(
            scenario=self.scenario.name,
            moves=moves,
            errors=errors,
            servo_digest=self._servo.digest(self._final_step),
            truth_digest=self._truth.digest(self._final_step) if self._use_truth else '',
            first_step=self._servo.first_step,
            last_step=self._final_step,
            data_gaps=gaps,
            servo_fault_step=self.servo_fault_step,
            missed_periods=missed,
            late_periods=self._late_periods,
            longest_saturation=self._longest_saturation * self._period,
        )

    def _verdict(self, moves: list[MoveMetrics], missed: int) -> list[str]:
        """Why the run fails beyond its errors: saturation, lateness, broken bounds."""
        errors = []
        saturation = self._longest_saturation * self._period
        if saturation > MAXIMUM_SATURATION:
            errors.append(
                f'the current stayed saturated for {saturation * 1e3:.1f} ms (more '
                f'than {MAXIMUM_SATURATION * 1e3:g} ms): the rig cannot follow'
            )
        first, last = self._servo.first_step, self._servo.last_step
        periods = 0 if first is None or last is None else last - first + 1
        late = (missed + self._late_periods) / periods if periods else 0.0
        if late > MAXIMUM_LATE_FRACTION:
            errors.append(
                f'{missed} periods missed by the servo and {self._late_periods} run '
                f'on a held reference, of {periods} ({late:.1%}, more than '
                f'{MAXIMUM_LATE_FRACTION:.0%}): this machine did not hold the '
                'sample period'
            )
        for metrics, progress in zip(moves, [m for m in self._moves if m.metrics is not None]):
            for key, bound in progress.planned.move.expect:
                name, scale = EXPECTATIONS[key]
                value: Any = metrics
                for part in name.split('.'):
                    value = getattr(value, part)
                metric, unit = key.rsplit('_', 1)
                if math.isnan(value):
                    errors.append(
                        f'move {metrics.move_id}: no {metric} within its window '
                        f'(it never settled), where at most {bound:g} {unit} was '
                        'expected'
                    )
                elif not value * scale <= bound:
                    errors.append(
                        f'move {metrics.move_id}: {metric} {value * scale:.3g} '
                        f'{unit} above the expected {bound:g}'
                    )
        return errors
