"""``ros2 run tpsys_host identify --rig RIG OUT_DIR [--in-process]``: measure a rig's
friction and cogging as the thesis did (tpsys_host.identification) and write

* OUT_DIR/identified.yaml -- a servo parameter file with the identified belief; a run
  loads it after the rig's: ``orchestrate --rig RIG --params-file identified.yaml``;
* OUT_DIR/identification.json -- each value with its 95 % interval, the plant's truth
  where the rig file has it, and the hand-typed belief (the thesis's Eq. 4.11-4.14);
* OUT_DIR/friction.png, cogging.png -- like Figs. 4.10/4.13 and 4.11/4.14;
* the typical cases (thesis Sec. 2.5.2) with the hand-typed and the identified belief,
  side by side (also in the JSON).

The runs go through the ROS graph (orchestrator, sim clock, recorded) by default, or
with --in-process through the same cores here; the two give the same numbers.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from tpsys_host import experiments as ex
from tpsys_host import identification as idf
from tpsys_host.report import plain
from tpsys_host.rigs import Rig, load_rig, rig_file, scenario_file
from ywagon_common.parameters import load_yaml

#: The scenario the identified belief is judged on.
TYPICAL = 'typical'
#: Metrics shown side by side per move (MoveMetrics fields, scale to the unit shown).
COMPARED = (
    ('undershoot', 1e6, 'um'),
    ('overshoot', 1e6, 'um'),
    ('settling_time', 1e3, 'ms'),
    ('position_error.rms', 1e6, 'um'),
    ('position_error.peak', 1e6, 'um'),
)


def _progress(message: str) -> None:
    print(message, flush=True)


def run_all(rig_name: str, rig: Rig, graph: bool, workdir: Path) -> dict[str, ex.Outcome]:
    """The identification runs, with progress."""
    outcomes = {}
    orchestrate = None
    if graph:
        orchestrate = ex.orchestrator()
    runs = idf.experiments_for(rig_name, rig)
    for number, experiment in enumerate(runs, 1):
        started = time.monotonic()
        if graph:
            outcomes[experiment.name] = ex.run_graph(experiment, rig_name, workdir, orchestrate)
        else:
            outcomes[experiment.name] = ex.run_in_process(experiment, rig)
        _progress(
            f'[{number}/{len(runs)}] {experiment.name} runs on {rig_name} '
            f'({"graph" if graph else "in-process"}): {time.monotonic() - started:.1f} s'
        )
    return outcomes


def servo_parameters(friction: idf.Friction, cogging: idf.Cogging, stiction: idf.Stiction) -> dict:
    """The identified belief as servo parameters."""
    values = {
        'friction_coulomb_positive': friction.coulomb_positive.value,
        'friction_coulomb_negative': friction.coulomb_negative.value,
        'friction_viscous_positive': friction.viscous_positive.value,
        'friction_viscous_negative': friction.viscous_negative.value,
        'cogging_amplitudes': [e.value for e in cogging.amplitudes],
        'cogging_harmonics': list(idf.COGGING_HARMONICS),
        'cogging_phases': [e.value for e in cogging.phases],
    }
    if stiction.static_friction is not None:
        values['static_friction'] = stiction.static_friction.value
    return {
        name: ([round(v, 6) for v in value] if isinstance(value, list) else round(value, 6))
        for name, value in values.items()
    }


def _chain_mean(rig: Rig, sign: float, window: tuple[float, float]) -> float:
    """The cable chain's mean force (N) over the friction window, for a direction."""
    plant = rig.plant
    forces, centres = (
        (plant.cable_chain_forces_positive, plant.cable_chain_positions_positive)
        if sign > 0
        else (plant.cable_chain_forces_negative, plant.cable_chain_positions_negative)
    )
    x = np.linspace(*window, 2001)
    total = sum(
        (
            f * np.exp(-0.5 * ((x - c) / plant.cable_chain_width) ** 2)
            for f, c in zip(forces, centres)
        ),
        np.zeros_like(x),
    )
    return float(np.mean(total))


def truth(rig: Rig) -> dict:
    """The plant's values the identification estimates, as the servo sees them: forces
    in the servo's force-constant units (the plant's over Kf_true/Kf_belief), Coulomb
    with the cable chain's mean over the friction window, a cogging harmonic the plant
    lacks as 0."""
    plant = rig.plant
    scale = plant.force_constant / rig.servo.force_constant
    window = idf.friction_window(rig)
    amplitudes = dict(zip(plant.cogging_harmonics, plant.cogging_amplitudes))
    phases = dict(zip(plant.cogging_harmonics, plant.cogging_phases))
    found = {
        'friction_coulomb_positive': (
            plant.friction_coulomb_positive + _chain_mean(rig, 1.0, window)
        )
        / scale,
        'friction_coulomb_negative': (
            plant.friction_coulomb_negative + _chain_mean(rig, -1.0, window)
        )
        / scale,
        'friction_viscous_positive': plant.friction_viscous_positive / scale,
        'friction_viscous_negative': plant.friction_viscous_negative / scale,
        'cogging_amplitudes': [amplitudes.get(n, 0.0) / scale for n in idf.COGGING_HARMONICS],
        'cogging_phases': [phases.get(n, math.nan) for n in idf.COGGING_HARMONICS],
    }
    if plant.friction_model == 'stick_slip':
        found['static_friction'] = plant.friction_breakaway / scale
    return found


def typical_cases(
    rig_name: str, identified: Path, graph: bool, workdir: Path
) -> dict[str, list[dict]]:
    """The typical cases with the hand-typed and with the identified belief: per belief,
    each move's metrics."""
    document = load_yaml(scenario_file(TYPICAL))
    experiment = ex.Experiment('typical', rig_name, dict(document, name='typical'))
    found = {}
    for label, extra in (('hand-typed', ()), ('identified', (identified,))):
        started = time.monotonic()
        if graph:
            outcome = ex.run_graph(experiment, rig_name, workdir / label, ex.orchestrator(), extra)
        else:
            outcome = ex.run_in_process(experiment, load_rig(rig_file(rig_name), extra=extra))
        found[label] = outcome.moves
        _progress(f'typical cases, {label} belief: {time.monotonic() - started:.1f} s')
    return found


def _metric(move: dict, name: str) -> float:
    value = move
    for part in name.split('.'):
        value = value[part]
    return float(value)


def typical_table(cases: dict[str, list[dict]]) -> tuple[str, bool]:
    """The side-by-side table, and whether the identified belief does at least as well
    on every move: position error RMS no more than 5 % or 0.5 um above the hand-typed's."""
    lines = ['move  metric                       hand-typed   identified']
    as_good = True
    for number, (hand, mine) in enumerate(zip(cases['hand-typed'], cases['identified']), 1):
        for name, scale, unit in COMPARED:
            a, b = _metric(hand, name) * scale, _metric(mine, name) * scale
            lines.append(f'{number:4d}  {name + " [" + unit + "]":27s} {a:12.2f} {b:12.2f}')
        a, b = _metric(hand, 'position_error.rms'), _metric(mine, 'position_error.rms')
        as_good &= not b > max(1.05 * a, a + 0.5e-6)
    return '\n'.join(lines), as_good


def _plots(
    outcome: ex.Outcome,
    rig: Rig,
    friction: idf.Friction,
    cogging: idf.Cogging,
    stiction: idf.Stiction,
    out_dir: Path,
) -> list[str]:
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    figure, axis = plt.subplots(figsize=(8, 5))
    points = np.array(friction.points)
    axis.plot(points[:, 0], points[:, 1], 'o', label='mean force per run')
    stribeck = np.array(stiction.stribeck_points)
    speeds = np.linspace(-2.05, 2.05, 821)
    speeds = speeds[speeds != 0.0]
    axis.plot(
        speeds,
        friction.force(speeds),
        '-',
        label=(
            f'fit: v>0 {friction.coulomb_positive.value:.2f}'
            f' + {friction.viscous_positive.value:.2f} v'
            f', v<0 -{friction.coulomb_negative.value:.2f}'
            f' + {friction.viscous_negative.value:.2f} v'
        ),
    )
    if stribeck.size:
        axis.plot(
            stribeck[:, 0],
            friction.force(stribeck[:, 0]) + stribeck[:, 1],
            'x',
            label='Stribeck sweep',
        )
    axis.set(
        xlabel='speed [m/s]',
        ylabel='force [N]',
        title='friction against speed (cf. thesis Figs. 4.10, 4.13)',
    )
    axis.grid(True)
    axis.legend(fontsize=8)
    figure.savefig(out_dir / 'friction.png', dpi=100)
    plt.close(figure)

    figure, axis = plt.subplots(figsize=(8, 5))
    force = idf.force_of(outcome, rig)
    position = outcome.servo['measured_position']
    velocity = outcome.servo['reference_velocity']
    for v, index in idf.constant_speed_parts(outcome, (0.1, 0.3, 0.5), idf.friction_window(rig)):
        axis.plot(
            position[index],
            force[index] - friction.force(velocity[index]),
            ',',
            alpha=0.4,
            label=f'{v:+.1f} m/s, residual',
        )
    x = np.linspace(*idf.friction_window(rig), 600)
    model = ', '.join(
        f'{a.value:.2f} N / {p.value:.2f} rad' for a, p in zip(cogging.amplitudes, cogging.phases)
    )
    axis.plot(x, cogging.force(x), 'k-', label=f'model ({model})')
    axis.set(
        xlabel='position [m]',
        ylabel='force [N]',
        title='cogging: residual force against position (cf. Figs. 4.11, 4.14)',
    )
    axis.grid(True)
    axis.legend(fontsize=7, markerscale=20)
    figure.savefig(out_dir / 'cogging.png', dpi=100)
    plt.close(figure)
    return ['friction.png', 'cogging.png']


def identify(rig_name: str, out_dir: Path, graph: bool) -> dict:
    """Run the identification of a rig and write its outputs; returns the JSON document."""
    started = time.monotonic()
    out_dir.mkdir(parents=True, exist_ok=True)
    rig = load_rig(rig_file(rig_name))
    with tempfile.TemporaryDirectory(prefix='ywagon-identify-') as work:
        outcomes = run_all(rig_name, rig, graph, Path(work))
        friction, cogging = idf.identify_friction_and_cogging(outcomes['friction'], rig)
        stiction = idf.identify_stiction(
            outcomes['stribeck'], outcomes['static'], rig, friction, cogging
        )
        parameters = servo_parameters(friction, cogging, stiction)
        identified = out_dir / 'identified.yaml'
        identified.write_text(
            f'# The servo belief identified on rig {rig_name} by `ros2 run tpsys_host '
            'identify` (docs/identification.md).\n# Load it after the rig: orchestrate '
            f'--rig {rig_name} --params-file {identified.name}\n'
            + yaml.safe_dump({'/**/servo': {'ros__parameters': parameters}}, sort_keys=False),
            encoding='utf-8',
        )
        cases = typical_cases(rig_name, identified, graph, Path(work))
    table, as_good = typical_table(cases)
    plots = _plots(outcomes['friction'], rig, friction, cogging, stiction, out_dir)
    hand = rig.servo
    estimates = {
        'friction_coulomb_positive': friction.coulomb_positive,
        'friction_coulomb_negative': friction.coulomb_negative,
        'friction_viscous_positive': friction.viscous_positive,
        'friction_viscous_negative': friction.viscous_negative,
        'cogging_amplitudes': cogging.amplitudes,
        'cogging_phases': cogging.phases,
    }
    if stiction.static_friction is not None:
        estimates['static_friction'] = stiction.static_friction
    plant_truth = truth(rig)
    values = {}
    for name, estimate in estimates.items():
        entry = (
            [e.as_dict() for e in estimate] if isinstance(estimate, list) else estimate.as_dict()
        )
        values[name] = {
            'identified': entry,
            'truth': plant_truth.get(name),
            'hand_typed': (
                list(getattr(hand, name))
                if isinstance(getattr(hand, name), tuple)
                else getattr(hand, name)
            ),
        }
    document = {
        'rig': rig_name,
        'mode': 'ROS graph (sim clock)' if graph else 'in-process',
        'cogging_harmonics': list(idf.COGGING_HARMONICS),
        'values': values,
        'friction_points': friction.points,
        'stribeck_points': stiction.stribeck_points,
        'breakaways': stiction.breakaways,
        'typical_cases': cases,
        'identified_at_least_as_good': as_good,
        'plots': plots,
        'wall_time_s': round(time.monotonic() - started, 1),
    }
    (out_dir / 'identification.json').write_text(
        json.dumps(plain(document), indent=2) + '\n', encoding='utf-8'
    )
    _progress(
        _summary(values) + '\n\n' + table + '\n\nidentified belief at least as good '
        f'as the hand-typed on every move: {"yes" if as_good else "no"}\n'
        f'written {identified}, {out_dir / "identification.json"}, plots '
        f'({document["wall_time_s"]:.0f} s)'
    )
    return document


def _summary(values: dict) -> str:
    lines = ['value                         identified (95 % CI)         truth     hand-typed']
    for name, entry in values.items():
        found = (
            entry['identified'] if isinstance(entry['identified'], list) else [entry['identified']]
        )
        for index, item in enumerate(found):
            true = entry['truth'][index] if isinstance(entry['truth'], list) else entry['truth']
            hand = (
                entry['hand_typed'][index]
                if isinstance(entry['hand_typed'], list) and index < len(entry['hand_typed'])
                else entry['hand_typed']
            )
            low, high = item['ci95']
            label = f'{name}[{index}]' if len(found) > 1 else name
            lines.append(
                f'{label:29s} {item["value"]:9.4f} ({low:.4f}..{high:.4f})  '
                f'{_text(true):>9s}  {_text(hand):>9s}'
            )
    return '\n'.join(lines)


def _text(value) -> str:
    if value is None or isinstance(value, list):
        return '-'
    return 'n/a' if math.isnan(value) else f'{value:.4f}'


def main(argv: list[str] | None = None) -> int:
    """``ros2 run tpsys_host identify``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rig', required=True, help='rig name or parameters file')
    parser.add_argument('out_dir', type=Path)
    parser.add_argument(
        '--in-process',
        action='store_true',
        help='run the same cores in this process instead of the ROS graph',
    )
    args = parser.parse_args(argv)
    try:
        identify(args.rig, args.out_dir, not args.in_process)
    except (RuntimeError, FileNotFoundError, ValueError) as err:
        print(f'error: {err}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
