"""``ros2 run tpsys_host bag``: what a user reaches for instead of ``ros2 bag`` (not
installable here).

    bag info BAG              topics, types, counts, duration, step gaps and duplicates,
                              and whether the recording was finalised
    bag metrics BAG [--json]  the thesis's metrics recomputed from the recording alone
    bag plot BAG OUT.png      position and reference, tracking error, current against time
    bag export BAG OUT_DIR    one CSV per topic, a column per field (PlotJuggler, pandas)
    bag check BAG...          a recorded sim-clock run against today's cores (regression)
    bag diff OLD NEW          the metrics of two recordings of a scenario, side by side

BAG is a bag directory (or its .mcap file).  The metrics of a bag the orchestrator
recorded are computed by the same ScenarioRunner as the run's host, from the scenario
stored in the bag and the recorded records, so they equal what the run reported.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from tpsys_host.bags import (
    RECORD_DEFAULTS,
    BagError,
    Recording,
    StepCheck,
    check_steps,
    message_fields,
)
from tpsys_host.metrics import format_table
from tpsys_host.scenario import ScenarioError, ScenarioResult, ScenarioRunner, parse_scenario
from ywagon_common.timebase import NANOSECONDS_PER_SECOND

#: Topics whose messages carry one step index (per-cycle) or an array of them (batch).
STEP_TOPICS = (
    'servo_state',
    'plant_truth',
    'encoder',
    'current_reference',
    'servo_state_batch',
    'plant_truth_batch',
)


def step_check(recording: Recording, topic: str) -> StepCheck | None:
    """Step indices of a topic that carries them (None for any other topic)."""
    relative = topic.rsplit('/', 1)[-1]
    if relative not in STEP_TOPICS or not recording.topics[topic].count:
        return None
    steps = []
    for _, message in recording.messages(topic):
        steps.append(np.atleast_1d(np.asarray(message.step, dtype=np.int64)))
    return check_steps(np.concatenate(steps))


def _describe_steps(check: StepCheck) -> str:
    text = f'{check.count} records, steps {check.first}..{check.last}'
    if check.complete:
        return text + ', complete'
    if check.gaps:
        shown = ', '.join(
            f'{first}' if first == last else f'{first}-{last}' for first, last in check.gaps[:5]
        )
        more = f' (+{len(check.gaps) - 5} more)' if len(check.gaps) > 5 else ''
        text += f', {check.missing} missing in {len(check.gaps)} gaps: {shown}{more}'
    if check.duplicates:
        text += f', {check.duplicates} duplicates'
    return text


def info_text(recording: Recording) -> str:
    """The bag's summary, as ``bag info`` prints it."""
    messages = sum(topic.count for topic in recording.topics.values())
    if recording.finalised:
        state = 'finalised'
    else:
        state = (
            'NOT finalised: the recorder did not close it (killed?); the messages of '
            'every chunk written before are readable'
        )
    meta = recording.run_metadata
    lines = [
        f'bag       {recording.directory}',
        f'file      {recording.path.name} (MCAP, {recording.path.stat().st_size} bytes), '
        f'{state}',
        f'duration  {recording.duration:.6f} s, {messages} messages',
    ]
    if meta:
        rig = Path(meta.get('rig_file', '')).stem or '-'
        scenario = Path(meta.get('scenario_file', '')).stem or '-'
        lines.append(
            f"run       clock {meta.get('clock_mode', '?')}, rig {rig}, scenario {scenario}"
        )
    width = max((len(name) for name in recording.topics), default=5)
    type_width = max((len(t.msgtype) for t in recording.topics.values()), default=4)
    lines.append(f"{'topic':<{width}}  {'type':<{type_width}}  {'count':>6}")
    for name, topic in recording.topics.items():
        line = f'{name:<{width}}  {topic.msgtype:<{type_width}}  {topic.count:>6}'
        check = step_check(recording, name)
        if check is not None:
            line += f'  {_describe_steps(check)}'
        lines.append(line)
    return '\n'.join(lines)


# ------------------------------------------------------------------------------ metrics
def recorded_result(recording: Recording) -> ScenarioResult:
    """The run's metrics from the bag: the stored scenario replayed on the recorded records.

    Raises BagError for a bag without a stored scenario or without servo records.
    """
    meta = recording.run_metadata
    if 'scenario' not in meta or 'rig' not in meta:
        raise BagError(
            f'{recording.directory} holds no scenario and rig file (it was not '
            'recorded by the orchestrator): its moves cannot be told apart'
        )
    try:
        scenario = parse_scenario(
            yaml.safe_load(meta['scenario']), Path(meta.get('scenario_file', 'scenario')).stem
        )
    except ScenarioError as err:
        raise BagError(f'the scenario stored in {recording.directory} is invalid: {err}') from err
    rig = yaml.safe_load(meta['rig'])
    period = float(rig.get('/**', {}).get('ros__parameters', {}).get('sample_period', 420e-6))
    sim = meta.get('clock_mode', 'sim') == 'sim'
    servo = recording.records('servo')
    truth = recording.records('truth')
    runner = ScenarioRunner(scenario, period, use_truth=truth is not None, wall_clock=not sim)
    truth_rows = truth.rows(RECORD_DEFAULTS['truth']) if truth is not None else iter(())
    pending_truth = next(truth_rows, None)
    for record in servo.rows(RECORD_DEFAULTS['servo']):
        # the host sees the truth of a step no later than the servo's record of it
        while pending_truth is not None and pending_truth.step <= record.step:
            runner.on_truth_record(pending_truth)
            pending_truth = next(truth_rows, None)
        runner.on_servo_record(record)
    while pending_truth is not None:
        runner.on_truth_record(pending_truth)
        pending_truth = next(truth_rows, None)
    status = recording.topic_named('servo_status')
    if status is not None:
        for _, message in recording.messages(status):
            if message.command_result == 2:  # ServoStatus.COMMAND_REJECTED
                runner.on_command_rejected(
                    message.command_move_id, message.command_message, message.command_reason
                )
    return runner.result()


# ------------------------------------------------------------------------------ plot
def plot(recording: Recording, output: Path) -> None:
    """Position and reference, tracking error and current against time, as a PNG."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    servo = recording.records('servo').columns
    time = (servo['stamp'] - servo['stamp'][0]) / NANOSECONDS_PER_SECOND
    figure, (top, middle, bottom) = plt.subplots(3, 1, sharex=True, figsize=(10, 8))
    top.plot(time, servo['reference_position'], label='reference')
    top.plot(time, servo['measured_position'], label='measured (encoder)')
    top.set_ylabel('position [m]')
    top.legend(loc='best')
    middle.plot(time, (servo['reference_position'] - servo['measured_position']) * 1e6)
    middle.set_ylabel('tracking error [um]')
    bottom.plot(time, servo['current_command'], label='commanded')
    try:
        truth = recording.records('truth').columns
        bottom.plot(
            (truth['stamp'] - servo['stamp'][0]) / NANOSECONDS_PER_SECOND,
            truth['current'],
            label='actual (plant)',
            alpha=0.7,
        )
    except BagError:
        pass
    bottom.set_ylabel('current [A]')
    bottom.set_xlabel('time [s]')
    bottom.legend(loc='best')
    for axis in (top, middle, bottom):
        axis.grid(True, alpha=0.3)
    figure.suptitle(f'{recording.directory.name}')
    figure.tight_layout()
    figure.savefig(output, dpi=110)
    plt.close(figure)


# ------------------------------------------------------------------------------ export
def _flatten(prefix: str, value: Any, out: dict[str, Any]) -> None:
    if hasattr(value, '__dataclass_fields__'):
        for name in message_fields(value):
            _flatten(f'{prefix}{name}.', getattr(value, name), out)
    elif isinstance(value, np.ndarray):
        out[prefix[:-1]] = value
    elif isinstance(value, (list, tuple)):
        out[prefix[:-1]] = json.dumps([_plain(item) for item in value])
    else:
        out[prefix[:-1]] = value


def _plain(value: Any) -> Any:
    if hasattr(value, '__dataclass_fields__'):
        return {name: _plain(getattr(value, name)) for name in message_fields(value)}
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(item) for item in value]
    return value


def _rows(log_time: int, message: Any) -> Iterator[dict[str, Any]]:
    """One row per message; a batch message (equal-length arrays) gives one per record."""
    flat: dict[str, Any] = {}
    _flatten('', message, flat)
    arrays = {k: v for k, v in flat.items() if isinstance(v, np.ndarray)}
    lengths = {len(v) for v in arrays.values()}
    base = {
        'time': log_time / NANOSECONDS_PER_SECOND,
        **{k: v for k, v in flat.items() if k not in arrays},
    }
    if len(lengths) == 1 and 'stamp' in arrays:  # a ywagon batch: a row per record
        base = {k: v for k, v in base.items() if not k.startswith('header.')}
        for index in range(lengths.pop()):
            yield {
                **base,
                **{k: v[index].item() for k, v in arrays.items()},
                'time': arrays['stamp'][index].item() / NANOSECONDS_PER_SECOND,
            }
    else:
        yield {**base, **{k: json.dumps(v.tolist()) for k, v in arrays.items()}}


def export(recording: Recording, directory: Path) -> list[Path]:
    """One CSV per topic in directory (created): a time column (s), a column per field."""
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for topic, summary in recording.topics.items():
        if not summary.count:
            continue
        path = directory / (topic.strip('/').replace('/', '__') + '.csv')
        with open(path, 'w', newline='', encoding='utf-8') as stream:
            writer = None
            for log_time, message in recording.messages(topic):
                for row in _rows(log_time, message):
                    if writer is None:
                        writer = csv.DictWriter(stream, fieldnames=list(row))
                        writer.writeheader()
                    writer.writerow(row)
        written.append(path)
    return written


# ------------------------------------------------------------------------------ diff
def diff_text(old: ScenarioResult, new: ScenarioResult) -> str:
    """The main metrics of two runs of a scenario, move by move, and what changed."""
    lines = [f"{'move':>4} {'metric':<22} {'before':>12} {'after':>12}"]
    shown = (
        ('undershoot', 1e6, 'um'),
        ('overshoot', 1e6, 'um'),
        ('settling_time', 1e3, 'ms'),
        ('position_error.rms', 1e6, 'um'),
        ('position_error.peak', 1e6, 'um'),
        ('peak_current', 1.0, 'A'),
    )
    changed = 0
    for before, after in zip(old.moves, new.moves):
        for name, scale, unit in shown:
            values = []
            for metrics in (before, after):
                value = metrics
                for part in name.split('.'):
                    value = getattr(value, part)
                values.append(value * scale)
            same = values[0] == values[1] or (math.isnan(values[0]) and math.isnan(values[1]))
            changed += not same
            lines.append(
                f'{before.move_id:>4} {name + " [" + unit + "]":<22} {values[0]:>12.3f} '
                f'{values[1]:>12.3f}{"" if same else "   changed"}'
            )
    if len(old.moves) != len(new.moves):
        lines.append(f'moves evaluated: {len(old.moves)} before, {len(new.moves)} after')
        changed += 1
    lines.append('no metric changed' if not changed else f'{changed} values changed')
    return '\n'.join(lines)


# ------------------------------------------------------------------------------ CLI
def _json_value(value: Any) -> Any:
    return None if isinstance(value, float) and math.isnan(value) else value


def _check(bags: list[Path]) -> int:
    """bag check: 0 when every bag holds, 1 when one diverges."""
    from tpsys_host.regression import check_bag

    failed = 0
    for bag in bags:
        divergences = check_bag(bag)
        failed += bool(divergences)
        print(
            f'{bag}: '
            + (
                'holds (servo replay, plant replay, closed loop)'
                if not divergences
                else 'DIVERGES'
            )
        )
        for divergence in divergences:
            print(f'  {divergence}')
    return 1 if failed else 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``ros2 run tpsys_host bag``."""
    parser = argparse.ArgumentParser(prog='bag', description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest='command', required=True)
    for name, text in (
        ('info', 'topics, counts, duration, step gaps'),
        ('metrics', "the thesis's metrics from the recording"),
        ('plot', 'position, tracking error and current against time'),
        ('export', 'one CSV per topic'),
        ('check', "a recorded sim-clock run against today's cores"),
        ('diff', 'the metrics of two recordings side by side'),
    ):
        command = commands.add_parser(name, help=text)
        if name == 'check':
            command.add_argument('bags', type=Path, nargs='+', help='bag directories')
            continue
        if name == 'diff':
            command.add_argument('old', type=Path, help='the earlier bag')
            command.add_argument('new', type=Path, help='the later bag')
            continue
        command.add_argument('bag', type=Path, help='bag directory or .mcap file')
        if name == 'plot':
            command.add_argument('output', type=Path, help='PNG file to write')
        if name == 'export':
            command.add_argument('output', type=Path, help='directory for the CSV files')
        if name == 'metrics':
            command.add_argument('--json', type=Path, help='also write the results here')
    args = parser.parse_args(argv)
    try:
        if args.command == 'check':
            return _check(args.bags)
        if args.command == 'diff':
            print(
                diff_text(
                    recorded_result(Recording(args.old)), recorded_result(Recording(args.new))
                )
            )
            return 0
        recording = Recording(args.bag)
        if args.command == 'info':
            print(info_text(recording))
        elif args.command == 'metrics':
            result = recorded_result(recording)
            print(format_table(result.moves))
            for error in result.errors:
                print(f'error: {error}', file=sys.stderr)
            if args.json:
                args.json.write_text(json.dumps(result.as_dict(), indent=2, default=_json_value))
        elif args.command == 'plot':
            plot(recording, args.output)
            print(f'wrote {args.output}')
        else:
            for path in export(recording, args.output):
                print(f'wrote {path}')
    except (BagError, ScenarioError, OSError) as err:
        print(f'error: {err}', file=sys.stderr)
        return 2
    return 0
