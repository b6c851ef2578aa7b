"""A recorded run held against today's cores: the regression check of a bag (no rclpy).

Three comparisons, each with a tolerance that says what it allows and why:

* **Servo replay.**  The servo core is fed what the recorded servo was fed -- the encoder
  counts and status of every step, the move commands at their start steps, the
  air-pressure readings -- and each output field is compared with the recording.  The
  loop is cut: the counts are the recorded integers, so a last-bit difference of a
  platform (a libm or compiler rounding) cannot flip a count and grow; it stays at the
  rounding of the arithmetic, about 1e-15 of a value after 10^4 steps of the observer's
  and integrator's sums.  The tolerance, SIGNAL_TOLERANCE (1e-9) of the field's largest
  recorded magnitude, is 10^6 above that and far below any change of behaviour: a 5 %
  gain change moves the current by 1e-3 of its range at the first moving step.
* **Plant replay.**  The plant core is fed the recorded current commands and enable line
  (each driving the period its output delay says) and faults; its truth is compared
  field by field with the same tolerance, and its encoder latch with the counts the
  servo used -- exactly, except where the replayed position lies within the position
  tolerance of a count boundary (there the rounding decides the count).
* **Closed loop.**  The scenario run again in-process from the stored rig and scenario:
  the step indices exactly, and every metric within its measurement resolution
  (metric_resolution: one encoder count for positions, one period for times).  In the
  loop a platform's last-bit difference can flip a count (measured here: a 1-ulp change
  of the gains flipped none over Table D.1's steps), and a flipped count moves a metric
  by at most that resolution.

Every comparison returns the first divergence (step, field, recorded and replayed
value, difference, tolerance), or None.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import yaml

from tpsys_host.bags import RECORD_DEFAULTS, BagError, Recording, RecordTable
from tpsys_host.rigs import Rig, rig_for_scenario, rig_from_document
from tpsys_host.scenario import SERVO_FLOAT_FIELDS, Scenario, parse_scenario
from tpsys_host.simulation import SimulationRun, simulate
from ywagon_common.timebase import TimeBase, seconds_to_ns, time_to_ns
from ywagon_plant.period_schedule import ReferenceLine
from ywagon_plant.plant_model import FaultKind, WagonPlant
from ywagon_servo.sampled_input import SampledInput
from ywagon_servo.servo_core import ServoController, move_request

#: Allowed difference of a replayed signal, as a fraction of the field's largest
#: recorded magnitude (see the module docstring).
SIGNAL_TOLERANCE = 1e-9
#: Smallest magnitude a field's tolerance is scaled to (a field that stays at zero).
_FLOOR = 1e-12

#: Servo record fields the replay compares (the control step's every output).
SERVO_FIELDS = ('move_id', 'state', *SERVO_FLOAT_FIELDS, 'saturated', 'amplifier_enable')
#: Plant truth fields the replay compares.
TRUTH_FIELDS = (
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
    'stuck',
)


@dataclass(frozen=True)
class Divergence:
    """Where a comparison first left its tolerance."""

    what: str  # 'servo replay', 'plant replay', 'closed loop'
    step: int | None  # None for a metric
    field: str
    recorded: object
    replayed: object
    tolerance: float

    def __str__(self) -> str:
        where = f'step {self.step}' if self.step is not None else 'its metrics'
        text = (
            f'{self.what}: {self.field} differs at {where}: recorded {self.recorded!r}, '
            f'now {self.replayed!r}'
        )
        if isinstance(self.recorded, (int, float)) and isinstance(self.replayed, (int, float)):
            text += (
                f' (difference {abs(float(self.recorded) - float(self.replayed)):.3g}, '
                f'tolerance {self.tolerance:.3g})'
            )
        return text


@dataclass(frozen=True)
class RecordedRun:
    """What a bag holds of a sim-clock run: its rig, scenario and records."""

    recording: Recording
    rig: Rig
    scenario: Scenario
    servo: RecordTable
    truth: RecordTable

    @classmethod
    def load(cls, bag: str | Path) -> 'RecordedRun':
        """Read a bag the orchestrator recorded in sim mode; BagError if it cannot be."""
        recording = Recording(bag)
        meta = recording.run_metadata
        if 'rig' not in meta or 'scenario' not in meta:
            raise BagError(
                f'{bag} holds no rig file and scenario: it was not recorded by the orchestrator'
            )
        if meta.get('clock_mode') != 'sim':
            raise BagError(
                f'{bag} is a {meta.get("clock_mode")}-clock recording: only a '
                'sim-clock run is reproducible'
            )
        scenario = parse_scenario(
            yaml.safe_load(meta['scenario']), Path(meta.get('scenario_file', 'scenario')).stem
        )
        rig = rig_for_scenario(
            rig_from_document(yaml.safe_load(meta['rig']), f'{bag} (stored rig)'), scenario
        )
        return cls(
            recording, rig, scenario, recording.records('servo'), recording.records('truth')
        )

    def timebase(self, table: RecordTable) -> TimeBase:
        """The sample instants of a record stream (from its first record's stamp)."""
        period_ns = TimeBase.from_seconds(self.rig.servo.sample_period).period_ns
        stamp, step = int(table.columns['stamp'][0]), int(table.columns['step'][0])
        return TimeBase(period_ns, stamp - step * period_ns)


def _scales(table: RecordTable, names: tuple[str, ...]) -> dict[str, float]:
    """Largest recorded magnitude of each field (at least _FLOOR)."""
    return {
        name: max(_FLOOR, float(np.max(np.abs(table.columns[name].astype(float)))))
        for name in names
    }


def _compare(
    what: str, step: int, names: tuple[str, ...], recorded, replayed, scales: dict[str, float]
) -> Divergence | None:
    for name in names:
        expected, actual = getattr(recorded, name), getattr(replayed, name)
        tolerance = SIGNAL_TOLERANCE * scales[name]
        if isinstance(expected, (bool, int, np.integer)) or isinstance(actual, bool):
            if int(expected) != int(actual):
                return Divergence(what, step, name, expected, actual, 0.0)
        elif not abs(float(expected) - float(actual)) <= tolerance:
            return Divergence(what, step, name, expected, actual, tolerance)
    return None


def _sorted_rows(table: RecordTable, stream: str) -> Iterator:
    """The records of a stream ('servo' or 'truth') in step order, the fields a bag of an
    older message version lacks at their RECORD_DEFAULTS."""
    order = np.argsort(table.steps, kind='stable')
    columns = {name: column[order] for name, column in table.columns.items()}
    return RecordTable(columns).rows(RECORD_DEFAULTS[stream])


def replay_servo(run: RecordedRun, servo: ServoController | None = None) -> Divergence | None:
    """The servo core on the recorded inputs, against the recorded outputs."""
    servo = servo or ServoController(run.rig.servo)
    timebase = run.timebase(run.servo)
    commands = []
    topic = run.recording.topic_named('move_command')
    if topic is not None:
        for _, command in run.recording.messages(topic):
            start_ns = time_to_ns(command.start_time)
            start = timebase.first_step_at_or_after(start_ns) if start_ns > 0 else 0
            commands.append((start, command))
    readings = []
    topic = run.recording.topic_named('air_pressure')
    if topic is not None:
        readings = [
            (time_to_ns(m.header.stamp), m.fluid_pressure)
            for _, m in run.recording.messages(topic)
        ]
        readings.sort(key=lambda reading: reading[0])
    pressure = SampledInput(seconds_to_ns(run.rig.servo_loop.air_pressure_timeout))
    scales = _scales(run.servo, SERVO_FIELDS)
    first = True
    for record in _sorted_rows(run.servo, 'servo'):
        instant = timebase.time_ns(record.step)
        while readings and readings[0][0] < instant:
            pressure.add(*readings.pop(0))
        # a command is submitted before its start step, after the first sample
        while commands and not first and commands[0][0] <= record.step:
            start, command = commands.pop(0)
            servo.submit(move_request(command, start), record.step - 1)
        monitor = record.current_monitor
        cycle = servo.update(
            record.step,
            record.encoder_ticks,
            record.encoder_ok,
            pressure.value_at(instant),
            record.amplifier_ready,
            None if math.isnan(monitor) else monitor,
            record.applied_step,
            record.acceleration,
        )
        first = False
        divergence = _compare('servo replay', record.step, SERVO_FIELDS, record, cycle, scales)
        if divergence is not None:
            return divergence
    return None


def replay_plant(run: RecordedRun, plant: WagonPlant | None = None) -> Divergence | None:
    """The plant core on the recorded currents and faults, against the recorded truth
    and the counts the servo used."""
    plant = plant or WagonPlant(run.rig.plant)
    timebase = run.timebase(run.truth)
    topic = run.recording.topic_named('fault_command')
    if topic is not None:
        for _, command in run.recording.messages(topic):
            start_ns = time_to_ns(command.start_time)
            plant.schedule_fault(
                timebase.first_step_at_or_after(start_ns), FaultKind(command.fault), command.inject
            )
    send = ReferenceLine(run.rig.plant.output_delay_periods).send
    truths = {row.step: row for row in _sorted_rows(run.truth, 'truth')}
    scales = _scales(run.truth, TRUTH_FIELDS)
    position_tolerance = SIGNAL_TOLERANCE * scales['position']
    resolution = run.rig.plant.encoder_resolution
    for record in _sorted_rows(run.servo, 'servo'):
        truth = plant.truth()
        if truth.step != record.step:
            return Divergence('plant replay', record.step, 'step', record.step, truth.step, 0.0)
        recorded = truths.get(record.step)
        if recorded is not None:
            divergence = _compare(
                'plant replay', record.step, TRUTH_FIELDS, recorded, truth, scales
            )
            if divergence is not None:
                return divergence
        latched = plant.latch()
        ticks = latched.ticks
        if (latched.amplifier_ready, latched.signal_ok) != (
            record.amplifier_ready,
            record.encoder_ok,
        ):
            return Divergence(
                'plant replay',
                record.step,
                'amplifier_ready, signal_ok',
                (record.amplifier_ready, record.encoder_ok),
                (latched.amplifier_ready, latched.signal_ok),
                0.0,
            )
        if (
            not math.isnan(record.current_monitor)
            and not abs(latched.current - record.current_monitor)
            <= SIGNAL_TOLERANCE * scales['current']
        ):
            return Divergence(
                'plant replay',
                record.step,
                'current_monitor',
                record.current_monitor,
                latched.current,
                SIGNAL_TOLERANCE * scales['current'],
            )
        if ticks != record.encoder_ticks:
            scale = (truth.position + truth.encoder_offset) / resolution
            if abs(scale - round(scale)) * resolution > position_tolerance:
                return Divergence(
                    'plant replay', record.step, 'encoder_ticks', record.encoder_ticks, ticks, 0.0
                )
        plant.update(*send(record.current_command, record.amplifier_enable))
    return None


def metric_resolution(rig: Rig) -> dict[str, float]:
    """The resolution each move metric is measured with (SI units): one encoder count for
    positions, one sample period for times, a count per period (and per period squared)
    for velocities (accelerations), what a count does through the position gain for the
    peak current (0.1 A: 0.13 A on the air rig); the plan's own figures exactly."""
    count, period = rig.plant.encoder_resolution, rig.servo.sample_period
    return {
        'start_position': count,
        'target_position': 1e-12,
        'reference_duration': 1e-12,
        'undershoot': count,
        'overshoot': count,
        'settling_time': period,
        'position_error': count,
        'velocity_error': count / period,
        'acceleration_error': count / period**2,
        'cruise_velocity_error': count / period,
        'standstill_position_error': count,
        'peak_current': 0.1,
        'saturated_cycles': 0.0,
        'settled': 0.0,
        'move_id': 0.0,
    }


def _metric_values(metrics) -> dict[str, float]:
    values = {}
    for field in fields(metrics):
        value = getattr(metrics, field.name)
        if hasattr(value, 'rms'):
            values[f'{field.name}.rms'], values[f'{field.name}.peak'] = value.rms, value.peak
        else:
            values[field.name] = float(value)
    return values


def compare_closed_loop(run: RecordedRun, rerun: SimulationRun | None = None) -> Divergence | None:
    """The scenario again in-process: step indices exactly, metrics within resolution."""
    rerun = rerun or simulate(run.rig, run.scenario)  # (applying its settings again: no change)
    result = rerun.result
    recorded_steps = run.servo.steps
    last = result.last_step
    if last is None or int(recorded_steps.max()) < last:
        return Divergence('closed loop', None, 'last_step', int(recorded_steps.max()), last, 0.0)
    steps = np.unique(recorded_steps[recorded_steps <= last])
    if steps.size != last - result.first_step + 1 or steps[0] != result.first_step:
        return Divergence(
            'closed loop',
            None,
            'steps',
            f'{steps.size} steps from {steps[0]}',
            f'{last - result.first_step + 1} from {result.first_step}',
            0.0,
        )
    from tpsys_host.bag_tool import recorded_result

    recorded = recorded_result(run.recording)
    if len(recorded.moves) != len(result.moves):
        return Divergence(
            'closed loop', None, 'moves', len(recorded.moves), len(result.moves), 0.0
        )
    resolution = metric_resolution(run.rig)
    for before, after in zip(recorded.moves, result.moves):
        old, new = _metric_values(before), _metric_values(after)
        for name, value in old.items():
            tolerance = resolution[name.split('.')[0]]
            both_nan = math.isnan(value) and math.isnan(new[name])
            if not both_nan and not abs(value - new[name]) <= tolerance + 1e-15:
                return Divergence(
                    'closed loop',
                    None,
                    f'move {before.move_id} {name}',
                    value,
                    new[name],
                    tolerance,
                )
    return None


def check_bag(bag: str | Path) -> list[Divergence]:
    """All three comparisons of a bag; the divergences found (empty: it holds)."""
    run = RecordedRun.load(bag)
    return [
        d
        for d in (replay_servo(run), replay_plant(run), compare_closed_loop(run))
        if d is not None
    ]
