"""The thesis's experiments on the ideal and the as-built rigs, beside its tables.

    ros2 run tpsys_host report OUT_DIR [--in-process] [--draws 20] [--workers 2]

Writes OUT_DIR/report.md, OUT_DIR/report.json and PNG plots.  The experiments
(tpsys_host.experiments) on the as-built rigs run through the ROS graph by default --
the orchestrator, sim clock, each run recorded and its figures taken from the bag -- or
with --in-process through the same cores in this process; the two give the same numbers
(test/graph/test_report.py).  The ideal rigs' column, the ablation (as-built minus one
error source at a time) and the robustness draws (the fitted unknowns perturbed jointly
by +-5 %) run in-process: they are many runs of the same cores, and the whole report
stays within 5 minutes.  So does the section "Beyond the seed" (issue 15,
tpsys_host.beyond.report_section: the seed controller and ours on both as-built rigs).
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import random
import sys
import tempfile
import time
from collections.abc import Iterable
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tpsys_host import beyond
from tpsys_host import calibration as cal
from tpsys_host import experiments as ex
from tpsys_host.comparison import Comparison, compare, table_d1, tables_5
from tpsys_host.rigs import load_rig, rig_file
from tpsys_host.thesis import FIG_5_4_FILTERED, FIG_5_6_RMS, HELD_OUT, TABLE_D1

#: The rig sets of the report: name -> rig per 'air' and 'ball'.
RIG_SETS = {'as_built': cal.AS_BUILT_RIGS, 'ideal': cal.IDEAL_RIGS}
#: Error sources of the ablation: name -> the unknowns it consists of.
SOURCES = {
    'force constant (motor, flying height)': ('motor_force_factor', 'flying_height_force_factor'),
    'CMOT delay (whole periods)': ('cmot_delay_periods',),
    'amplifier delay': ('amplifier_delay',),
    'current loop': ('current_loop_bandwidth',),
    'current noise': ('current_noise',),
    'encoder noise': ('encoder_noise',),
    'wagon compliance (air)': (
        'bearing_mount_stiffness',
        'bearing_mount_damping_ratio',
        'motor_force_offset',
    ),
    'ball friction (Stribeck, presliding, breakaway)': (
        'friction_stribeck_velocity',
        'friction_presliding_distance',
        'friction_breakaway',
    ),
}
#: Joint perturbation of the robustness draws, relative.
PERTURBATION = cal.ROBUST_SPREAD
#: D.1 cells that must stay in band in every draw.
ROBUST_D1_CELLS = 26
#: Noise realisations (the plant's noise_seed; the rigs' own is 1) Table D.1 also runs
#: on at the fitted values: the share of the draws' spread that is the noise's.
NOISE_SEEDS = tuple(range(1, 11))
#: Sec. 8.2 does not say how the servo was redesigned for half the sample period.  The
#: report's figure keeps the continuous design (the seed's poles in Hz); these readings
#: keep instead the z-plane poles the 420 us design had (z = exp(s h): at h/2 the same z
#: is twice the frequency) for the servo settings named: name -> settings doubled.
HALF_PERIOD_READINGS = {
    'the continuous design kept (the figure above)': (),
    "the observer's z-plane poles kept (its poles and Q's corner x 2 in Hz)": (
        'observer_poles_hz',
        'disturbance_observer_cutoff',
    ),
    'every z-plane pole kept (observer and controller poles x 2 in Hz)': (
        'observer_poles_hz',
        'disturbance_observer_cutoff',
        'controller_poles_hz',
    ),
}


def _progress(message: str) -> None:
    print(message, flush=True)


def run_set(
    set_name: str, rigs: dict[str, str], graph: bool, workdir: Path, counter: list[int], total: int
) -> dict[str, ex.Outcome]:
    """Every experiment on one rig set, through the graph or in-process, with progress."""
    outcomes = {}
    loaded = {rig: load_rig(rig_file(name)) for rig, name in rigs.items()}
    orchestrate = None
    if graph:
        orchestrate = ex.orchestrator()
    for experiment in ex.experiments(rigs):
        counter[0] += 1
        started = time.monotonic()
        rig = next(key for key, name in rigs.items() if name == experiment.rig)
        if graph:
            outcomes[experiment.name] = ex.run_graph(
                experiment, experiment.rig, workdir / set_name, orchestrate
            )
        else:
            outcomes[experiment.name] = ex.run_in_process(experiment, loaded[rig])
        _progress(
            f'[{counter[0]}/{total}] {set_name} {experiment.name} on {experiment.rig} '
            f'({"graph" if graph else "in-process"}): '
            f'{time.monotonic() - started:.1f} s'
        )
    return outcomes


def _ablation_row(without: str, values: dict[str, float]) -> dict:
    """One ablation row: the as-built rigs with the values given (in-process)."""
    ideal = cal.ideal_rigs()
    rigs = {rig: cal.as_built_rig(ideal[rig], rig, values) for rig in ideal}
    outcomes = cal.run_experiments(rigs, cal.FITTED)
    comparison_d1, t5 = table_d1(outcomes), tables_5(outcomes)
    air = [c for c in comparison_d1 if dict(c.key)['rig'] == 'air']
    return {
        'without': without,
        'd1_in_band': sum(c.in_band for c in comparison_d1),
        'tables5_in_band': sum(c.in_band for c in t5),
        'air_mean_undershoot_um': _mean(c.emulator for c in air if c.metric == 'undershoot_um'),
        'air_mean_overshoot_um': _mean(c.emulator for c in air if c.metric == 'overshoot_um'),
        'air_mean_settling_ms': _mean(c.emulator for c in air if c.metric == 'settling_ms'),
    }


def ablation(values: dict[str, float], pool: Executor) -> list[dict]:
    """As-built minus one source at a time (in-process, on the pool): Table D.1 and
    Tables 5.x in band and the air rig's mean overshoot and settling."""
    sources = [('none (as built)', ())] + list(SOURCES.items())
    kept = [{n: v for n, v in values.items() if n not in names} for _, names in sources]
    rows = []
    for row in pool.map(_ablation_row, [source for source, _ in sources], kept):
        rows.append(row)
        _progress(
            f'ablation without {row["without"]}: D.1 {row["d1_in_band"]}/36, '
            f'Tables 5.x {row["tables5_in_band"]}/32'
        )
    return rows


def half_period_steps(reading: str) -> list[tuple[float, float, float]]:
    """The half-period experiment's steps (undershoot, overshoot um, settling ms) under one
    of HALF_PERIOD_READINGS (in-process, the as-built air rig)."""
    air_name = cal.AS_BUILT_RIGS['air']
    rig = load_rig(rig_file(air_name))
    (experiment,) = [e for e in ex.experiments(cal.AS_BUILT_RIGS) if e.name == 'half_period']
    servo = dict(experiment.document['servo'])
    for name in HALF_PERIOD_READINGS[reading]:
        value = getattr(rig.servo, name)
        servo[name] = [2.0 * v for v in value] if isinstance(value, tuple) else 2.0 * value
    document = dict(experiment.document, servo=servo)
    return ex.step_metrics(
        ex.run_in_process(ex.Experiment(experiment.name, air_name, document), rig)
    )


def half_period_readings(
    full_rate: ex.Outcome, steps: Iterable[list[tuple[float, float, float]]] | None = None
) -> list[dict]:
    """Sec. 8.2 under each of HALF_PERIOD_READINGS: the mean overshoot over that of
    full_rate (the steps at 420 us), and the steps' mean undershoot, overshoot and
    settling.  steps: half_period_steps of each reading, in order (None: run here)."""
    full_overshoot = _mean(row[1] for row in ex.step_metrics(full_rate))
    if steps is None:
        steps = map(half_period_steps, HALF_PERIOD_READINGS)
    rows = []
    for reading, found in zip(HALF_PERIOD_READINGS, steps):
        rows.append(
            {
                'reading': reading,
                'overshoot_ratio': _mean(row[1] for row in found) / full_overshoot,
                'mean_undershoot_um': _mean(row[0] for row in found),
                'mean_overshoot_um': _mean(row[1] for row in found),
                'mean_settling_ms': _mean(row[2] for row in found),
            }
        )
        _progress(f"half sample period, {reading}: overshoot x {rows[-1]['overshoot_ratio']:.2f}")
    return rows


def _mean(values) -> float:
    values = list(values)
    return float(np.mean(values)) if values else math.nan


def _d1_cells_in_band(values: dict[str, float], noise_seed: int | None = None) -> list[bool]:
    """Which Table D.1 cells are in band (table_d1's order) for the unknowns' values."""
    return [c.in_band for c in table_d1(cal.steps_outcomes(values, cal.ideal_rigs(), noise_seed))]


def robustness(values: dict[str, float], draws: int, seed: int, pool: Executor) -> dict:
    """Table D.1 cells in band with the unknowns perturbed (within their bounds): each
    alone by -5 % and +5 %, and all jointly in seeded uniform draws within +-5 % (other
    draws than the fit's own); and the values themselves on other noise realisations
    (NOISE_SEEDS); run on the pool."""
    alone = [
        {**values, name: cal.clipped(name, value * (1.0 + sign * PERTURBATION))}
        for name, value in values.items()
        for sign in (-1.0, 1.0)
    ]
    generator = random.Random(seed)
    jointly = [cal.perturbed(values, generator, PERTURBATION) for _ in range(draws)]
    runs = alone + jointly + [values] * len(NOISE_SEEDS)
    flags = pool.map(_d1_cells_in_band, runs, [None] * len(alone + jointly) + list(NOISE_SEEDS))
    per_unknown = {}
    for name in values:
        per_unknown[name] = [sum(next(flags)), sum(next(flags))]
        _progress(
            f'sensitivity {name}: D.1 in band at -5 % / +5 %: '
            f'{per_unknown[name][0]} / {per_unknown[name][1]}'
        )
    joint = []
    for draw in range(draws):
        joint.append(sum(next(flags)))
        _progress(f'draw {draw + 1}/{draws}: D.1 {joint[-1]}/36 in band')
    noise_cells = [next(flags) for _ in NOISE_SEEDS]
    noise = [sum(cells) for cells in noise_cells]
    _progress(f'noise realisations {NOISE_SEEDS[0]}-{NOISE_SEEDS[-1]}: D.1 {noise} in band')
    return {
        'perturbation': PERTURBATION,
        'seed': seed,
        'per_unknown_minus_plus': per_unknown,
        'joint_draws_d1_in_band': joint,
        'joint_min': min(joint) if joint else None,
        'target_every_draw_at_least': ROBUST_D1_CELLS,
        'holds': bool(joint) and min(joint) >= ROBUST_D1_CELLS,
        'noise_seeds': list(NOISE_SEEDS),
        'noise_d1_in_band': noise,
        # per Table D.1 cell (table_d1's order): on how many of those it is in band
        'noise_d1_cells_in_band': [sum(column) for column in zip(*noise_cells)],
    }


# ------------------------------------------------------------------------------ plots
def _plots(outcomes: dict[str, ex.Outcome], directory: Path) -> list[str]:
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    written = []

    def window(outcome: ex.Outcome, move_id: int, before: float, after: float):
        servo = outcome.servo
        mine = np.flatnonzero(servo['move_id'] == move_id)
        if mine.size == 0:  # the run faulted before the move
            return None, None
        rest = mine[
            (servo['reference_velocity'][mine] == 0.0)
            & (servo['reference_position'][mine] == servo['target_position'][mine])
        ]
        end = rest[0] if rest.size else mine[-1]
        index = np.arange(
            max(0, end - int(before / outcome.period)),
            min(len(servo['step']), end + int(after / outcome.period)),
        )
        return (index - end) * outcome.period * 1e3, index

    # Fig. 6.1: the 1.1 m + step of both rigs on one axis
    figure, axis = plt.subplots(figsize=(9, 5))
    for rig, colour in (('air', 'tab:blue'), ('ball', 'tab:orange')):
        outcome = outcomes[f'steps_{rig}']
        t, index = window(outcome, 2, 0.02, 0.14)
        error = (
            outcome.servo['measured_position'][index] - outcome.servo['target_position'][index]
        ) * 1e6
        seed = TABLE_D1[rig][0]
        axis.plot(
            t,
            error,
            color=colour,
            label=f'{rig} bearings (thesis: {seed[0]} um under, '
            f'{seed[1]} um over, {seed[2]} ms)',
        )
    axis.axhspan(-1, 1, color='grey', alpha=0.2, label='+-1 um')
    axis.set(
        xlabel='time from the end of the reference [ms]',
        ylabel='position - target [um]',
        ylim=(-50, 50),
        title='1.1 m move in positive direction (cf. thesis Fig. 6.1)',
    )
    axis.grid(True)
    axis.legend(fontsize=8)
    figure.savefig(directory / 'fig_6_1_steps.png', dpi=100)
    written.append('fig_6_1_steps.png')
    plt.close(figure)

    # Figs. 5.2-5.4: the 1.1 m + step with observed, raw and filtered velocity
    figure, axes = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    seed_text = {
        'observed': 'thesis: undershoot',
        'raw': 'thesis: no undershoot',
        'filtered': f'thesis: {FIG_5_4_FILTERED[0]:.0f} um over, '
        f'~{FIG_5_4_FILTERED[1]:.0f} ms',
    }
    for label in ex.VELOCITY_ESTIMATORS:
        outcome = outcomes[f'velocity_{label}']
        t, index = window(outcome, 2, 0.03, 0.14)
        if index is None:
            axes[0].plot([], [], label=f'{label} velocity: the servo faulted before the step')
            continue
        servo = outcome.servo
        axes[0].plot(
            t,
            (servo['measured_position'][index] - servo['target_position'][index]) * 1e6,
            label=f'{label} velocity ({seed_text[label]})',
        )
        axes[1].plot(t, servo['current_command'][index], label=label)
    axes[0].set(
        ylabel='position - target [um]',
        ylim=(-50, 50),
        title='air rig, benchmark controller: observed, raw and filtered velocity '
        '(cf. Figs. 5.2-5.4)',
    )
    axes[1].set(xlabel='time from the end of the reference [ms]', ylabel='current [A]')
    for axis in axes:
        axis.grid(True)
        axis.legend(fontsize=8)
    figure.savefig(directory / 'figs_5_2_5_4_velocity.png', dpi=100)
    written.append('figs_5_2_5_4_velocity.png')
    plt.close(figure)

    # Fig. 5.6: estimated velocity with too-high static friction, with and without the
    # dual observer
    figure, axis = plt.subplots(figsize=(9, 5))
    for estimator in FIG_5_6_RMS:
        outcome = outcomes[f'friction_bias_{estimator}']
        servo = outcome.servo
        index = np.flatnonzero(servo['move_id'] == 2)
        t = (index - index[0]) * outcome.period
        axis.plot(
            t,
            servo['estimated_velocity'][index],
            label=f'{estimator} (thesis RMS position error {FIG_5_6_RMS[estimator]} um)',
        )
        if estimator == 'luenberger':
            axis.plot(t, outcome.truth['velocity'][index], 'k:', label='true velocity')
            axis.plot(t, servo['reference_velocity'][index], 'k--', label='reference')
    axis.set(
        xlabel='time from the start of the move [s]',
        ylabel='velocity [m/s]',
        ylim=(0.28, 0.32),
        title='ball rig, static friction set too high in the servo (cf. Fig. 5.6)',
    )
    axis.grid(True)
    axis.legend(fontsize=8)
    figure.savefig(directory / 'fig_5_6_friction_bias.png', dpi=100)
    written.append('fig_5_6_friction_bias.png')
    plt.close(figure)
    return written


# ------------------------------------------------------------------------------ writing
def _figure(value: float, digits: int = 1) -> str:
    return 'n/a' if value is None or math.isnan(value) else f'{value:.{digits}f}'


def _cells_md(
    comparisons: dict[str, Comparison],
    table: str,
    keys: tuple[str, str],
    digits: int,
    realisations: list[int] | None = None,
) -> list[str]:
    """A fitted table's cells, as built beside the thesis and the ideal rigs (and, given
    per cell, on how many of the NOISE_SEEDS realisations it is in band)."""
    extra = f' in band on {len(NOISE_SEEDS)} realisations |' if realisations else ''
    lines = [
        f'| {keys[0]} | {keys[1]} | metric | thesis | as built | residual | in band | ideal |'
        + extra,
        '| --- | --- | --- | ---: | ---: | ---: | :---: | ---: |' + (' ---: |' if extra else ''),
    ]
    ideal = {(c.key, c.metric): c for c in getattr(comparisons['ideal'], table)}
    for index, cell in enumerate(getattr(comparisons['as_built'], table)):
        key = dict(cell.key)
        lines.append(
            f"| {key[keys[0]]} | {key[keys[1]]} | {cell.metric} | {cell.seed:g} | "
            f"{_figure(cell.emulator, digits)} | "
            f"{_figure(cell.emulator - cell.seed, digits)} | "
            f"{'yes' if cell.in_band else 'no'} | "
            f"{_figure(ideal[(cell.key, cell.metric)].emulator, digits)} |"
            + (f' {realisations[index]} |' if realisations else '')
        )
    return lines


def _held_out_md(comparison: Comparison) -> list[str]:
    lines = [
        '| table | rig | metric | thesis | as built | within 2x |',
        '| --- | --- | --- | ---: | ---: | :---: |',
    ]
    for cell in comparison.table_6_1 + comparison.table_6_2:
        digits = 4 if cell.table == '6.1' else 2
        lines.append(
            f"| {cell.table} | {dict(cell.key)['rig']} | {cell.metric} | "
            f"{cell.seed:g} | {_figure(cell.emulator, digits)} | "
            f"{'yes' if cell.in_band else 'no'} |"
        )
    return lines


def markdown(
    comparisons: dict[str, Comparison],
    values: dict[str, float],
    ablation_rows: list[dict],
    robust: dict,
    plots: list[str],
    mode: str,
    wall_time: float,
    readings: list[dict],
    beyond_section: dict | None = None,
) -> str:
    """The report as Markdown."""
    built = comparisons['as_built']
    lines = [
        '# The emulator beside the thesis',
        '',
        f'Experiments run {mode}; {wall_time:.0f} s.  Rigs: the as-built overlays '
        '(`air_y_as_built`, `ball_y_as_built`, fitted by `scripts/fit.sh` to Table D.1 '
        'and Tables 5.1-5.4) and, for comparison, the ideal rigs (`air_y`, `ball_y`: '
        'the physics as the thesis specifies it).  In band: within +-30 % of the '
        "thesis's figure or 3 um / 10 ms (Table D.1), 0.5 um (Tables 5.x), whichever "
        'is looser.  Held out, not fitted: ' + ', '.join(HELD_OUT) + '.',
        '',
        f'* Table D.1: **{built.d1_in_band} of 36** cells in band (ideal rigs: '
        f"{comparisons['ideal'].d1_in_band}); target at least 30.",
        f'* Tables 5.1-5.4: **{built.tables5_in_band} of 32** in band (ideal: '
        f"{comparisons['ideal'].tables5_in_band}); target at least 24.",
        f"* Half the sample period: the air rig's mean overshoot x "
        f'**{_figure(built.half_period_ratio, 2)}** (thesis about 1/3; target at most '
        '1/2).',
        f"* Robustness: D.1 cells in band over {len(robust['joint_draws_d1_in_band'])} "
        f"draws of +-5 %: min **{robust['joint_min']}** (target at least "
        f'{ROBUST_D1_CELLS} in every draw); the fitted values on '
        f"{len(robust['noise_d1_in_band'])} noise realisations: "
        f"{min(robust['noise_d1_in_band'])}-{max(robust['noise_d1_in_band'])}.",
        '',
        '## Orderings (as built)',
        '',
        '| finding | holds |',
        '| --- | :---: |',
    ]
    lines += [f"| {o['name']} | {'yes' if o['holds'] else 'no'} |" for o in built.orderings]
    lines += [
        '',
        '## Table D.1: steps (undershoot, overshoot um; settling to +-1 um, ms)',
        '',
        f'The last column: on how many of the noise realisations {NOISE_SEEDS[0]}-'
        f'{NOISE_SEEDS[-1]} (the fitted values, nothing perturbed) the cell is in band.',
        '',
    ]
    lines += _cells_md(comparisons, 'd1', ('rig', 'move'), 1, robust['noise_d1_cells_in_band'])
    lines += [
        '',
        '## Tables 5.1-5.4: air rig, position error (um) at constant speed and at standstill',
        '',
        f'Constant speed: from {ex.CRUISE_TRANSIENT} s after the constant-velocity part '
        f'starts; standstill: from {ex.STANDSTILL_SETTLE} s after the reference ends '
        '(tpsys_host/experiments.py says why).',
        '',
    ]
    lines += _cells_md(comparisons, 'tables5', ('controller', 'case'), 2)
    lines += ['', '## Held out: Tables 6.1 and 6.2', '']
    lines += _held_out_md(built)
    bias = built.friction_bias
    lines += [
        '',
        '## Held out: Fig. 5.6, too-high static friction (ball rig, 0.3 m/s)',
        '',
        '| estimator | velocity bias [mm/s] | RMS position error [um] | thesis [um] |',
        '| --- | ---: | ---: | ---: |',
    ]
    lines += [
        f'| {name} | {_figure(bias.bias[name] * 1e3, 3)} | {_figure(bias.rms_um[name], 2)} '
        f'| {FIG_5_6_RMS[name]} |'
        for name in FIG_5_6_RMS
    ]
    lines += [
        '',
        '## Held out: raw, observed and filtered velocity (Figs. 5.2-5.4; air rig, '
        'benchmark controller, the 1.1 m steps)',
        '',
        '| velocity | undershoot [um] | overshoot [um] | settling [ms] | current '
        'roughness [A] |',
        '| --- | ---: | ---: | ---: | ---: |',
    ]
    lines += [
        f"| {label} | {_figure(v['undershoot_um'])} | {_figure(v['overshoot_um'])} | "
        f"{_figure(v['settling_ms'])} | {_figure(v['current_roughness_a'], 3)} |"
        for label, v in built.velocities.items()
    ]
    lines += [
        '',
        f'Thesis: raw velocity removes the undershoot with a noisy current; filtered '
        f'velocity {FIG_5_4_FILTERED[0]:.0f} um overshoot and about '
        f'{FIG_5_4_FILTERED[1]:.0f} ms to settle.',
        '',
        '## Held out: half the sample period (Sec. 8.2), three readings (in-process)',
        '',
        'Sec. 8.2: "the overshoot was decreased to approximately one third of its '
        'original value.  The wagon still oscillated but with less amplitude since the '
        'controller could regulate the deviations faster."  It does not say how the servo '
        "was redesigned for 210 us; the report's figure keeps the seed's poles in Hz.",
        '',
        '| reading | overshoot ratio | undershoot [um] | overshoot [um] | settling [ms] |',
        '| --- | ---: | ---: | ---: | ---: |',
    ]
    lines += [
        f"| {r['reading']} | {_figure(r['overshoot_ratio'], 2)} | "
        f"{_figure(r['mean_undershoot_um'])} | {_figure(r['mean_overshoot_um'])} | "
        f"{_figure(r['mean_settling_ms'])} |"
        for r in readings
    ]
    lines += [
        '',
        '## Ablation: as built minus one error source (in-process)',
        '',
        '| without | D.1 in band | 5.x in band | air undershoot [um] | air overshoot [um] '
        '| air settling [ms] |',
        '| --- | ---: | ---: | ---: | ---: | ---: |',
    ]
    lines += [
        f"| {r['without']} | {r['d1_in_band']} | {r['tables5_in_band']} | "
        f"{_figure(r['air_mean_undershoot_um'])} | {_figure(r['air_mean_overshoot_um'])} | "
        f"{_figure(r['air_mean_settling_ms'])} |"
        for r in ablation_rows
    ]
    lines += [
        '',
        '## Robustness: Table D.1 cells in band with the unknowns perturbed',
        '',
        '| unknown | value | -5 % | +5 % |',
        '| --- | ---: | ---: | ---: |',
    ]
    lines += [
        f'| {name} | {values[name]:.4g} | {pair[0]} | {pair[1]} |'
        for name, pair in robust['per_unknown_minus_plus'].items()
    ]
    lines += [
        '',
        f"Joint draws (seed {robust['seed']}): "
        f"{', '.join(str(n) for n in robust['joint_draws_d1_in_band'])}.",
        '',
        f"The fitted values on other noise realisations (noise seeds "
        f"{robust['noise_seeds'][0]}-{robust['noise_seeds'][-1]}; the rigs' own is 1), "
        f"nothing perturbed: {', '.join(str(n) for n in robust['noise_d1_in_band'])}.",
        '',
    ]
    if beyond_section is not None:
        lines += beyond.markdown(beyond_section)
    lines += ['## Plots', '']
    lines += [f'![{name}]({name})' for name in plots]
    return '\n'.join(lines) + '\n'


@dataclass
class Report:
    """What the report computed (for its tests)."""

    comparisons: dict[str, Comparison]
    document: dict


def _in_process_sections(
    values: dict[str, float], draws: int, seed: int, pool: Executor
) -> tuple[list[dict], dict, dict]:
    """The ablation, the robustness draws and the beyond section, on the pool."""
    ablation_rows = ablation(values, pool)
    robust = robustness(values, draws, seed, pool)
    _progress('beyond the seed (issue 15), in-process')
    return ablation_rows, robust, beyond.report_section(pool=pool)


def make_report(out_dir: Path, graph: bool, draws: int, seed: int, workers: int = 2) -> Report:
    """Run everything, write report.md, report.json and the plots into out_dir (the
    in-process ablation, robustness and beyond sections on workers processes, while the
    experiments run: through the graph they leave a core mostly idle)."""
    started = time.monotonic()
    out_dir.mkdir(parents=True, exist_ok=True)
    values = cal.values_of_overlays(rig_file(cal.AS_BUILT_RIGS['air']).parent)
    if values is None:
        raise FileNotFoundError('the as-built overlays hold no fitted values (run scripts/fit.sh)')
    total = sum(len(ex.experiments(rigs)) for rigs in RIG_SETS.values())
    counter = [0]
    comparisons, built_outcomes = {}, None
    with (
        # fork: the workers are this process's children, joined when the pool shuts
        # down (a forkserver and its resource tracker would outlive the report)
        ProcessPoolExecutor(workers, multiprocessing.get_context('fork')) as pool,
        ThreadPoolExecutor(max_workers=1) as side,
    ):
        # a fork pool starts all its workers at the first submission: here, while this
        # process has no other thread and no child
        pool.submit(int).result()
        half_steps = pool.map(half_period_steps, HALF_PERIOD_READINGS)
        sections = side.submit(_in_process_sections, values, draws, seed, pool)
        with tempfile.TemporaryDirectory(prefix='ywagon-report-') as work:
            for set_name, rigs in RIG_SETS.items():
                outcomes = run_set(
                    set_name, rigs, graph and set_name == 'as_built', Path(work), counter, total
                )
                comparisons[set_name] = compare(outcomes)
                if set_name == 'as_built':
                    built_outcomes = outcomes
        ablation_rows, robust, beyond_section = sections.result()
        readings = half_period_readings(built_outcomes['steps_air'], half_steps)
    plots = _plots(built_outcomes, out_dir)
    mode = (
        'through the ROS graph (sim clock; ideal rigs, ablation and robustness in-process)'
        if graph
        else 'in-process'
    )
    wall_time = time.monotonic() - started
    built = comparisons['as_built']
    document = {
        **built.as_dict(),
        'held_out': list(HELD_OUT),
        'mode': mode,
        'ideal': comparisons['ideal'].as_dict(),
        'unknowns': values,
        'ablation': ablation_rows,
        'half_sample_period_readings': readings,
        'robustness': robust,
        'plots': plots,
        'wall_time_s': round(wall_time, 1),
        **beyond_section,
    }
    (out_dir / 'report.json').write_text(
        json.dumps(plain(document), indent=2) + '\n', encoding='utf-8'
    )
    (out_dir / 'report.md').write_text(
        markdown(
            comparisons,
            values,
            ablation_rows,
            robust,
            plots,
            mode,
            wall_time,
            readings,
            beyond_section,
        ),
        encoding='utf-8',
    )
    return Report(comparisons, document)


def plain(value):
    """JSON-safe: NaN as null, numpy scalars as floats."""
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return None if math.isnan(float(value)) else float(value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    return value


def main(argv: list[str] | None = None) -> int:
    """``ros2 run tpsys_host report OUT_DIR``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('out_dir', type=Path)
    parser.add_argument(
        '--in-process',
        action='store_true',
        help='run the experiments in this process instead of the ROS graph',
    )
    parser.add_argument('--draws', type=int, default=20, help='robustness draws')
    parser.add_argument('--seed', type=int, default=1, help='seed of the robustness draws')
    parser.add_argument(
        '--workers', type=int, default=2, help='processes for the ablation and robustness runs'
    )
    args = parser.parse_args(argv)
    try:
        report = make_report(
            args.out_dir, not args.in_process, args.draws, args.seed, args.workers
        )
    except (RuntimeError, FileNotFoundError) as err:
        print(f'error: {err}', file=sys.stderr)
        return 1
    built = report.comparisons['as_built']
    print(
        f'Table D.1 {built.d1_in_band}/36, Tables 5.1-5.4 {built.tables5_in_band}/32 in '
        f'band; written {args.out_dir / "report.md"}'
    )
    return 0


if __name__ == '__main__':
    sys.exit(main())
