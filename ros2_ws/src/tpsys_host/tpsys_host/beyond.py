"""Issue 15: the servo options beyond the seed, judged on the as-built rigs (no rclpy).

The figures of the specification, in-process: the six steps of Table D.1 (undershoot,
overshoot, settling to +-1 um), the standstill current ripple (RMS of the commanded
current's deviation from its mean over the hold after the last step, from
experiments.STANDSTILL_SETTLE on), the standstill error under Table 6.2's hand
disturbance, at the nominal plant and at the robustness points (plant mass +-20 %,
force constant +-10 %, away from the servo's belief), and the constant-speed tracking
of Tables 5.1-5.3.  The plant stays the as-built rig's; only the servo's settings
change.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from tpsys_host import experiments as ex
from tpsys_host.rigs import Rig, load_rig, rig_file
from tpsys_host.thesis import CASES as SPEEDS
from tpsys_host.thesis import D1_MOVES
from ywagon_common.parameters import build_config
from ywagon_servo.config import ServoConfig

#: Specification: largest under- and overshoot (um) and settling to +-1 um (ms).
SPEC_UM, SPEC_MS = 8.0, 25.0
#: Table 6.2's standstill RMS error to reach, um.
SPEC_6_2_UM = 0.2
#: The robustness points: the plant's mass and force constant scaled.
CASES = {
    'nominal': {},
    'mass+20': {'mass': 1.2},
    'mass-20': {'mass': 0.8},
    'kf+10': {'force_constant': 1.1},
    'kf-10': {'force_constant': 0.9},
}
AS_BUILT = {'air': 'air_y_as_built', 'ball': 'ball_y_as_built'}
#: The sample period of the beyond settings (Sec. 8.2: half the CMOT's).
BEYOND_PERIOD = 210e-6
#: The CMOT's whole periods and the amplifier as the servo's Kalman filter believes
#: them: two periods (the CMOT's bus and interrupt, Sec. 5.6.4) plus 215 us (the
#: amplifier's delay and current loop) -- a step response's dead time, read off the
#: as-built rig of 2026-12-17.  The rig refitted on 2026-12-25 has 177 us (102 us and a
#: 2.1 kHz loop).  Told 177 us, the filter misses Table 6.2 on a noise seed (0.206 um)
#: with the standstill set tuned at 215; with one retuned at 177 it meets every target
#: on the seeds tuned on, but its ripple exceeds the seed's on three of the five held
#: out (docs/beyond.md).  So the belief stays: a model error the servo lives with.
CMOT_PERIODS, AMPLIFIER_DELAY = 2, 215e-6
#: The seed's amplifier-fault detection time, s (its amplifier_fault_periods at its
#: period), which the beyond settings keep at their period: after a saturating step the
#: current loop's lag decays in time, not in periods.
AMPLIFIER_FAULT_TIME = ServoConfig().amplifier_fault_periods * ServoConfig().sample_period
#: Noise realisations (the plant's noise_seed) the standstill figures and the steps at
#: every point are also judged on (the rig's own is 1): the ripple, Table 6.2's RMS and
#: the settling to +-1 um depend on which counts flicker.
NOISE_SEEDS = (1, 2, 3, 4, 5)
#: Noise realisations no setting was tuned on (the tuner judges NOISE_SEEDS): the steps
#: at every point are checked on these too.
HELD_OUT_NOISE_SEEDS = (6, 7, 8, 9, 10)
#: How long the servo stands in position before it blends to its standstill settings, s
#: (with the blend time at most 0.126 s the blend ends before the standstill figures'
#: window, experiments.STANDSTILL_SETTLE after the reference ends).
STANDSTILL_DELAY = 0.05
#: Start point of `tpsys_host.tuning --standstill` (log10 values of its SPACE_STANDSTILL):
#: the best of a random search of the standstill settings alone, without the schedule.
STANDSTILL_START = {
    'pole_1': 1.2857,
    'pole_2': 1.1972,
    'pole_3': 1.1183,
    'standstill_kalman_force_noise': 0.2135,
    'standstill_kalman_disturbance_noise': 0.3275,
    'standstill_kalman_measurement_noise': -6.2725,
    'standstill_blend_time': -1.097,
}
#: The settings chosen (judged with this module's figures: docs/beyond.md) on top of
#: settings(): the moving set's Kalman noise and poles and the accelerometer's trust while
#: moving (2026-12-22, `tpsys_host.tuning --moving --noise-seeds 1,2,3,4,5 --seed 3` with
#: the sensor's filter and scale error, from the set of 2026-12-18 and 10.0), and the
#: standstill set (2026-12-25, `tpsys_host.tuning --standstill --from-chosen --noise-seeds
#: 1,2,3,4,5 --seed 11 --evaluations 40` on the rigs refitted over noise realisations):
#: every point on every noise seed; its docstring.
CHOSEN = {
    'kalman_force_noise': 0.08462,
    'kalman_disturbance_noise': 6.968,
    'kalman_measurement_noise': 7.623e-08,
    'controller_poles_hz': [-158.489, -65.244, -25.119],
    'standstill_delay': STANDSTILL_DELAY,
    'standstill_poles_hz': [-23.087, -18.576, -8.027],
    'standstill_kalman_force_noise': 5.012,
    'standstill_kalman_disturbance_noise': 3.979,
    'standstill_kalman_measurement_noise': 5.127e-07,
    'standstill_blend_time': 0.09089,
    # the wagon's accelerometer (ACCELEROMETER), hardly trusted while moving and fused
    # once in position, its offset a walk fast enough to take up Table 6.2's shaken frame
    # (2026-12-22, the standstill values by hand: docs/beyond.md)
    'kalman_acceleration_noise': 23.88,
    'standstill_kalman_acceleration_noise': 0.03,
    'kalman_acceleration_bias_noise': 0.03,
}
#: The accelerometer on the wagon of the beyond rigs (the as-built rigs have none): a
#: MEMS part of about 25 ug/sqrt(Hz) over the 2.4 kHz band of a 210 us sample, its offset
#: 10 mg, its output filter's corner 1.5 kHz and its sensitivity 2 % off (the servo's
#: filter is told none of these three).
ACCELEROMETER = {
    'accelerometer': True,
    'accelerometer_noise': 0.01,
    'accelerometer_bias': 0.1,
    'accelerometer_bandwidth': 1500.0,
    'accelerometer_scale_error': 0.02,
}

#: The ball rig's moving set: the air rig's before its retune (2026-12-18, by hand; the
#: servo's default measurement noise, the count's).  The air rig's retuned set holds the
#: ball's steps (with the ball's trust in the accelerometer) but tracks it worse at every
#: speed (RMS 0.36 / 0.38 / 0.26 against 0.32 / 0.35 / 0.25 um at 2 / 0.5 / 0.1 m/s; on
#: the fit of 2026-12-17 worse than the ball's seed at 0.1 m/s); with the air rig's trust
#: as well the ball loop hunts at mass -20 % (no step settles in 25 ms).
BALL_MOVING = {
    'kalman_force_noise': 0.5,
    'kalman_disturbance_noise': 5.0,
    'kalman_measurement_noise': ServoConfig().kalman_measurement_noise,
    'controller_poles_hz': [-80.0, -60.0, -45.0],
}
#: Per-rig tuning values on top of CHOSEN (the option set is the same on both rigs).  The
#: ball rig keeps BALL_MOVING, and its wagon is stiff, so its accelerometer and its counts
#: agree while it moves and the filter may trust the sensor then too (0.1 m/s^2,
#: 2026-12-22 by hand: unstable at 0.03, the five points met at 0.05-0.2); the air wagon's
#: read head turns with its yaw mode, which the rigid-body filter cannot reconcile with
#: the sensor (under 3 m/s^2 the steps miss).  docs/beyond.md.
OURS_PER_RIG: dict[str, dict] = {
    'air': {},
    'ball': {**BALL_MOVING, 'kalman_acceleration_noise': 0.1},
}

_RIGS: dict[str, Rig] = {}


def settings(period: float = BEYOND_PERIOD) -> dict:
    """The beyond servo settings at a sample period (before tuning)."""
    return {
        'velocity_estimator': 'kalman',
        'sample_period': period,
        'kalman_input_delay': CMOT_PERIODS * period + AMPLIFIER_DELAY,
        'amplifier_fault_periods': round(AMPLIFIER_FAULT_TIME / period),
        'position_feedback': 'estimated',
    }


def chosen(period: float = BEYOND_PERIOD) -> dict:
    """The beyond servo settings as chosen (settings() with CHOSEN)."""
    return {**settings(period), **CHOSEN}


def rig(
    name: str, servo: dict | None = None, case: str = 'nominal', noise_seed: int | None = None
) -> Rig:
    """The as-built rig ('air' or 'ball') with servo settings and a robustness point
    (noise_seed: another realisation of the current, encoder and accelerometer noise;
    None: the rig's)."""
    if name not in _RIGS:
        _RIGS[name] = load_rig(rig_file(AS_BUILT[name]))
    loaded = _RIGS[name]
    plant_changes = {
        key: getattr(loaded.plant, key) * factor for key, factor in CASES[case].items()
    }
    if 'force_constant' in plant_changes:
        plant_changes['peak_force'] = loaded.plant.peak_force * CASES[case]['force_constant']
    if noise_seed is not None:
        plant_changes['noise_seed'] = noise_seed
    servo = {key: value for key, value in (servo or {}).items() if key != 'sample_period'}
    if plant_changes:
        loaded = replace(
            loaded,
            plant=build_config(type(loaded.plant), {**asdict(loaded.plant), **plant_changes}),
        )
    if servo:
        loaded = replace(
            loaded, servo=build_config(type(loaded.servo), {**asdict(loaded.servo), **servo})
        )
    return loaded


def _document(document: dict, servo: dict | None) -> dict:
    """The scenario on the beyond rig (the wagon's ACCELEROMETER on), with the sample
    period of the servo settings for plant and servo."""
    plant = {**document.get('plant', {}), **ACCELEROMETER}
    period = (servo or {}).get('sample_period')
    if period is None:
        return dict(document, plant=plant)
    return dict(
        document,
        plant={**plant, 'sample_period': period},
        servo={**document.get('servo', {}), 'sample_period': period},
    )


def steps_experiment(name: str, servo: dict | None = None) -> ex.Experiment:
    """Table D.1's six steps on an as-built rig ('air' or 'ball'), the servo settings in
    the scenario's servo section: the document the ROS graph runs as it stands
    (ex.run_graph on AS_BUILT[name]) and the in-process figures run on rig(name)."""
    document = _document(dict(ex._steps_document(), name='beyond_steps'), servo)
    if servo:
        document = dict(document, servo={**document.get('servo', {}), **servo})
    return ex.Experiment('beyond_steps', name, document)


@dataclass
class Steps:
    """Table D.1's six steps (undershoot um, overshoot um, settling ms), the ripple (A) and
    where each step parks: the mean |reference - reading| (um) over its hold from
    experiments.STANDSTILL_SETTLE on (0: on the target count, 0.5: a count off)."""

    rows: list[tuple[float, float, float]]
    ripple_a: float
    parked_um: list[float]

    def meets(self) -> bool:
        """Every step within the specification."""
        return all(u <= SPEC_UM and o <= SPEC_UM and s <= SPEC_MS for u, o, s in self.rows)


def steps(
    name: str, servo: dict | None = None, case: str = 'nominal', noise_seed: int | None = None
) -> Steps:
    """The six steps on a rig, the current ripple in the hold after the last and where
    each parks."""
    outcome = ex.run_in_process(steps_experiment(name, servo), rig(name, None, case, noise_seed))
    index = ex.standstill_indices(outcome, ex.last_move_id(outcome))
    current = outcome.servo['current_command'][index]
    ripple = float(np.std(current)) if current.size else math.nan
    parked = []
    for move_id in range(ex.FIRST_STEP_MOVE, ex.FIRST_STEP_MOVE + len(D1_MOVES)):
        error = ex.position_error(outcome, ex.standstill_indices(outcome, move_id))
        parked.append(float(np.mean(np.abs(error))) * 1e6 if error.size else math.nan)
    return Steps(ex.step_metrics(outcome), ripple, parked)


def hand_disturbance(
    name: str, servo: dict | None = None, noise_seed: int | None = None
) -> tuple[float, float]:
    """Table 6.2: (RMS, peak) standstill error (um) with the rig shaken by hand."""
    document = _document(
        {
            'name': 'beyond_hand',
            'start_time': 0.05,
            'moves': [{'by': 0.0001, 'hold': ex.STANDSTILL_SETTLE + 0.8}],
            'plant': ex.HAND_DISTURBANCE,
        },
        servo,
    )
    outcome = ex.run_in_process(
        ex.Experiment('beyond_hand', name, document), rig(name, servo, noise_seed=noise_seed)
    )
    index = ex.standstill_indices(outcome, ex.last_move_id(outcome))
    rms, peak = ex.rms_peak(ex.position_error(outcome, index))
    return rms * 1e6, peak * 1e6


def tracking(name: str, servo: dict | None = None) -> dict[str, tuple[float, float]]:
    """Tables 5.1-5.3's constant speeds on a rig: (RMS, peak) um per speed."""
    experiment = next(
        e for e in ex.experiments({'air': 'air', 'ball': 'ball'}) if e.name == 'tables5_benchmark'
    )
    document = _document(dict(experiment.document, servo={}), servo)
    outcome = ex.run_in_process(ex.Experiment('beyond_tracking', name, document), rig(name, servo))
    found = {}
    for case, speed in SPEEDS:
        if speed > 0.0:
            index = ex.cruise_indices(outcome, speed, ex.CRUISE_TRANSIENT)
            found[case] = tuple(v * 1e6 for v in ex.rms_peak(ex.position_error(outcome, index)))
    return found


def move_labels() -> list[str]:
    """Table D.1's move labels, in order."""
    return [label for label, _ in D1_MOVES]


# ------------------------------------------------------------------ the report's figures
@dataclass
class Figures:
    """Every figure of the specification for one controller on one rig."""

    steps: dict[str, Steps]  # per robustness point (CASES)
    hand_um: tuple[float, float]  # Table 6.2: RMS, peak
    tracking_um: dict[str, tuple[float, float]]  # Tables 5.1-5.3: RMS, peak per speed

    @property
    def ripple_a(self) -> float:
        """The standstill current ripple at the nominal point."""
        return self.steps['nominal'].ripple_a


def ours(name: str) -> dict:
    """Our servo settings on a rig ('air' or 'ball'): the same options, the rig's tuning."""
    return {**chosen(), **OURS_PER_RIG.get(name, {})}


def meets(ours_figures: Figures, seed_figures: Figures) -> dict[str, bool]:
    """Which targets of the specification a controller meets (the step spec at every point
    run, the ripple and the tracking no worse than the seed's, Table 6.2 within 0.2 um)."""
    return {
        'steps': all(found.meets() for found in ours_figures.steps.values()),
        'ripple': ours_figures.ripple_a <= seed_figures.ripple_a,
        'hand_rms': ours_figures.hand_um[0] <= SPEC_6_2_UM,
        'tracking': all(
            ours_figures.tracking_um[case][0] <= rms
            for case, (rms, _) in seed_figures.tracking_um.items()
        ),
    }


def no_worse(ours_figures: Figures, seed_figures: Figures) -> dict[str, bool]:
    """At least as good as the seed on every figure at the nominal point: each step's
    under-, overshoot and settling, the ripple, Table 6.2's RMS and the tracking RMS."""
    mine, theirs = ours_figures.steps['nominal'].rows, seed_figures.steps['nominal'].rows
    return {
        'undershoot': all(a[0] <= b[0] for a, b in zip(mine, theirs)),
        'overshoot': all(a[1] <= b[1] for a, b in zip(mine, theirs)),
        'settling': all(a[2] <= b[2] for a, b in zip(mine, theirs)),
        'ripple': ours_figures.ripple_a <= seed_figures.ripple_a,
        'hand_rms': ours_figures.hand_um[0] <= seed_figures.hand_um[0],
        'tracking': all(
            ours_figures.tracking_um[case][0] <= rms
            for case, (rms, _) in seed_figures.tracking_um.items()
        ),
    }


#: The servo settings of the accelerometer's fusion.
ACCELERATION_SETTINGS = (
    'kalman_acceleration_noise',
    'standstill_kalman_acceleration_noise',
    'kalman_acceleration_bias_noise',
)


def encoder_only(servo: dict) -> dict:
    """Servo settings without the accelerometer's: the filter on the counts alone."""
    return {key: value for key, value in servo.items() if key not in ACCELERATION_SETTINGS}


def improvements(name: str) -> list[tuple[str, dict]]:
    """The ablation's steps on a rig, each adding one improvement to the one before (from
    the seed controller, the rig's own settings, to ours())."""
    mine = ours(name)
    counts = encoder_only(mine)
    measured = dict(counts, position_feedback='measured')
    moving = {key: value for key, value in measured.items() if not key.startswith('standstill')}
    delay_model = {key: mine[key] for key in ('velocity_estimator', 'kalman_input_delay')}
    return [
        ('seed controller', {}),
        ('+ 210 us sample period', {'sample_period': mine['sample_period']}),
        (
            "+ Kalman filter with the delay in its model (default noise, the rig's poles)",
            {'sample_period': mine['sample_period'], **delay_model},
        ),
        (
            '+ its noise tuned, poles '
            + ', '.join(f'{pole:g}' for pole in mine['controller_poles_hz'])
            + ' Hz',
            moving,
        ),
        ('+ standstill settings (blended to once in position)', measured),
        ('+ position feedback on the estimate', counts),
        ("+ the wagon's accelerometer (= ours)", mine),
    ]


@dataclass(frozen=True)
class Run:
    """One in-process run of the report's section: a figure ('steps', 'hand' or
    'tracking') of a controller's settings (sorted items, lists as tuples: hashable) on a
    rig at a robustness point and noise realisation (None: the rig's own)."""

    figure: str
    name: str
    servo: tuple[tuple[str, Any], ...]
    case: str = 'nominal'
    noise_seed: int | None = None

    @classmethod
    def of(
        cls,
        figure: str,
        name: str,
        servo: dict,
        case: str = 'nominal',
        noise_seed: int | None = None,
    ) -> Run:
        items = tuple(
            sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in servo.items())
        )
        return cls(figure, name, items, case, noise_seed)

    def settings(self) -> dict:
        """The servo settings as steps() and the others take them."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in self.servo}

    def result(self) -> Steps | tuple[float, float] | dict[str, tuple[float, float]]:
        """Run it: steps(), hand_disturbance() or tracking()."""
        servo = self.settings()
        if self.figure == 'steps':
            return steps(self.name, servo, self.case, self.noise_seed)
        if self.figure == 'hand':
            return hand_disturbance(self.name, servo, self.noise_seed)
        return tracking(self.name, servo)


def _outcome(run: Run) -> Any:
    """run.result(), or the exception it raised (a design that fails is a finding of the
    ablation; elsewhere it is raised where the result is read)."""
    try:
        return run.result()
    except Exception as err:  # noqa: BLE001 -- handed to the reader
        return err


def _result(outcome: Callable[[Run], Any], run: Run) -> Any:
    """outcome(run), raised if it is an exception."""
    found = outcome(run)
    if isinstance(found, Exception):
        raise found
    return found


def figures(
    name: str,
    servo: dict,
    cases: tuple[str, ...] = tuple(CASES),
    outcome: Callable[[Run], Any] = _outcome,
) -> Figures:
    """The six steps at the points, Table 6.2 and the constant-speed tracking on a rig
    (the runs' outcomes from outcome; the first that failed is raised)."""
    return Figures(
        {case: _result(outcome, Run.of('steps', name, servo, case)) for case in cases},
        _result(outcome, Run.of('hand', name, servo)),
        _result(outcome, Run.of('tracking', name, servo)),
    )


def section_runs(name: str) -> list[Run]:
    """Every run _rig_section reads for a rig (the report runs them on its pool first):
    the seed's and ours' steps at every point, on the noise seeds (ours at every point,
    the seed's at the nominal), Table 6.2 on NOISE_SEEDS, the tracking, the ablation's."""
    runs = []
    for servo in ({}, ours(name)):
        cases = tuple(CASES) if servo else ('nominal',)
        runs += [Run.of('steps', name, servo, case) for case in CASES]
        runs += [
            Run.of('steps', name, servo, case, seed)
            for case in cases
            for seed in NOISE_SEEDS + HELD_OUT_NOISE_SEEDS
            if seed != 1
        ]
        runs += [Run.of('hand', name, servo)]
        runs += [Run.of('hand', name, servo, noise_seed=s) for s in NOISE_SEEDS if s != 1]
        runs += [Run.of('tracking', name, servo)]
    for _, servo in improvements(name):
        runs += [Run.of(figure, name, servo) for figure in ('steps', 'hand', 'tracking')]
    return list(dict.fromkeys(runs))


def ablation(name: str, outcome: Callable[[Run], Any] = _outcome) -> list[dict]:
    """Each improvement added one at a time (improvements()): the worst step figures at
    the nominal point, the ripple, Table 6.2's RMS and the worst tracking RMS (the runs'
    outcomes from outcome)."""
    rows = []
    for label, servo in improvements(name):
        try:
            found = figures(name, servo, ('nominal',), outcome)
        except Exception as err:  # noqa: BLE001 -- a design that fails is a finding
            rows.append({'step': label, 'error': str(err)})
            continue
        rows.append(
            {
                'step': label,
                **_worst(found.steps['nominal']),
                'ripple_a': found.ripple_a,
                'hand_rms_um': found.hand_um[0],
                'tracking_rms_um': max(rms for rms, _ in found.tracking_um.values()),
            }
        )
    return rows


def _worst(found: Steps) -> dict:
    """The largest undershoot, overshoot and settling time over the six steps."""

    def largest(column: int) -> float:
        values = [row[column] for row in found.rows]
        return math.nan if any(math.isnan(v) for v in values) else max(values)

    return {'undershoot_um': largest(0), 'overshoot_um': largest(1), 'settling_ms': largest(2)}


def _rig_section(
    name: str, outcome: Callable[[Run], Any]
) -> tuple[list[dict], list[dict], list[dict], dict, list[dict]]:
    """One rig's part of report_section from the runs' outcomes (_outcome of each of
    section_runs): its step entries, standstill and tracking rows (seed, then ours), its
    verdicts and its ablation."""

    entries, standstill, speeds = [], [], []
    found = {
        'seed': figures(name, {}, outcome=outcome),
        'ours': figures(name, ours(name), outcome=outcome),
    }
    #: the steps per (point, noise seed), on the seeds tuned on and those held out: every
    #: point for ours, the nominal for the seed
    by_seed: dict[str, dict[tuple[str, int], Steps]] = {}
    for controller, figs in found.items():
        for case, result in figs.steps.items():
            for label, (under, over, settle), parked in zip(
                move_labels(), result.rows, result.parked_um
            ):
                entries.append(
                    {
                        'rig': name,
                        'controller': controller,
                        'case': case,
                        'move': label,
                        'undershoot_um': under,
                        'overshoot_um': over,
                        'settling_ms': settle,
                        'parked_um': parked,
                    }
                )
        servo = {} if controller == 'seed' else ours(name)
        by_seed[controller] = {
            (case, seed): figs.steps[case]
            if seed == 1
            else _result(outcome, Run.of('steps', name, servo, case, seed))
            for case in (CASES if controller == 'ours' else ('nominal',))
            for seed in NOISE_SEEDS + HELD_OUT_NOISE_SEEDS
        }
        standstill.append(
            {
                'rig': name,
                'controller': controller,
                'ripple_a': figs.ripple_a,
                'hand_rms_um': figs.hand_um[0],
                'hand_peak_um': figs.hand_um[1],
                'ripple_a_per_case': {
                    case: result.ripple_a for case, result in figs.steps.items()
                },
                'noise_seeds': list(NOISE_SEEDS),
                'ripple_a_per_noise_seed': [
                    by_seed[controller][('nominal', seed)].ripple_a for seed in NOISE_SEEDS
                ],
                'hand_rms_um_per_noise_seed': [
                    figs.hand_um[0]
                    if seed == 1
                    else _result(outcome, Run.of('hand', name, servo, noise_seed=seed))[0]
                    for seed in NOISE_SEEDS
                ],
            }
        )
        speeds += [
            {
                'rig': name,
                'controller': controller,
                'case': case,
                'rms_um': rms,
                'peak_um': peak,
            }
            for case, (rms, peak) in figs.tracking_um.items()
        ]
    theirs, mine = standstill
    verdict = {
        'meets': {
            **meets(found['ours'], found['seed']),
            'ripple_every_noise_seed': all(
                a <= b
                for a, b in zip(mine['ripple_a_per_noise_seed'], theirs['ripple_a_per_noise_seed'])
            ),
            'hand_rms_every_noise_seed': max(mine['hand_rms_um_per_noise_seed']) <= SPEC_6_2_UM,
            'steps_every_noise_seed': all(
                run.meets() for (_, seed), run in by_seed['ours'].items() if seed in NOISE_SEEDS
            ),
            'steps_held_out_noise_seeds': all(
                run.meets()
                for (_, seed), run in by_seed['ours'].items()
                if seed in HELD_OUT_NOISE_SEEDS
            ),
            'ripple_held_out_noise_seeds': all(
                by_seed['ours'][('nominal', seed)].ripple_a
                <= by_seed['seed'][('nominal', seed)].ripple_a
                for seed in HELD_OUT_NOISE_SEEDS
            ),
        },
        'no_worse_than_seed': no_worse(found['ours'], found['seed']),
    }
    return entries, standstill, speeds, verdict, ablation(name, outcome)


def report_section(rigs: tuple[str, ...] = tuple(AS_BUILT), pool: Executor | None = None) -> dict:
    """Everything report.json's "beyond" entries and the report's section hold (the runs
    of section_runs one by one on the pool's processes if one is given)."""
    started = time.monotonic()
    runs = [run for name in rigs for run in section_runs(name)]
    done = dict(zip(runs, (pool.map if pool is not None else map)(_outcome, runs)))
    parts = [_rig_section(name, done.__getitem__) for name in rigs]
    entries = [entry for part in parts for entry in part[0]]
    standstill = [row for part in parts for row in part[1]]
    speeds = [row for part in parts for row in part[2]]
    verdicts = {name: part[3] for name, part in zip(rigs, parts)}
    ablations = {name: part[4] for name, part in zip(rigs, parts)}
    return {
        'beyond': entries,
        'beyond_standstill': standstill,
        'beyond_tracking': speeds,
        'beyond_verdicts': verdicts,
        'beyond_ablation': ablations,
        'beyond_settings': {name: ours(name) for name in rigs},
        'beyond_wall_time_s': round(time.monotonic() - started, 1),
    }


def _cell(value: float, digits: int = 1) -> str:
    return '-' if value is None or math.isnan(value) else f'{value:.{digits}f}'


def markdown(section: dict) -> list[str]:
    """The report's "Beyond the seed" section from report_section()."""
    lines = [
        '## Beyond the seed (issue 15): seed controller vs ours, as-built rigs',
        '',
        f"In-process, {section['beyond_wall_time_s']:.0f} s (the six steps of ours give "
        'the same numbers through the ROS graph: test/graph/test_beyond_graph.py).  '
        'Ours: `tpsys_host.beyond.ours(rig)` (docs/beyond.md); seed: each rig file\'s '
        'servo settings.  The plant: the as-built rig with an accelerometer on the wagon '
        f'(noise {ACCELEROMETER["accelerometer_noise"]:g} m/s^2 RMS per sample, offset '
        f'{ACCELEROMETER["accelerometer_bias"]:g} m/s^2, output filter '
        f'{ACCELEROMETER["accelerometer_bandwidth"]:g} Hz, sensitivity '
        f'{100 * ACCELEROMETER["accelerometer_scale_error"]:+g} %), which only ours reads.  '
        'Steps: undershoot / overshoot um, settling to +-1 um ms '
        f'(spec: <= {SPEC_UM:g} um, <= {SPEC_MS:g} ms); points: the plant\'s mass and '
        "force constant away from the servo's belief.",
        '',
    ]
    by_key = {(e['rig'], e['controller'], e['case'], e['move']): e for e in section['beyond']}
    rigs = list(section['beyond_verdicts'])
    labels = move_labels()
    for name in rigs:
        lines += [
            f'### {AS_BUILT[name]}',
            '',
            '| point | controller | ' + ' | '.join(labels) + ' |',
            '| --- | --- |' + ' ---: |' * len(labels),
        ]
        for case in CASES:
            for controller in ('seed', 'ours'):
                cells = [by_key.get((name, controller, case, label)) for label in labels]
                if not all(cells):
                    continue
                lines.append(
                    f'| {case} | {controller} | '
                    + ' | '.join(
                        f"{_cell(c['undershoot_um'])}/{_cell(c['overshoot_um'])}/"
                        f"{_cell(c['settling_ms'])}"
                        for c in cells
                        if c
                    )
                    + ' |'
                )
        lines += ['', '| figure | seed | ours |', '| --- | ---: | ---: |']
        still = {s['controller']: s for s in section['beyond_standstill'] if s['rig'] == name}
        lines += [
            f"| standstill current ripple, RMS [A] | {_cell(still['seed']['ripple_a'], 3)} "
            f"| {_cell(still['ours']['ripple_a'], 3)} |",
            f"| Table 6.2 hand disturbance, RMS / peak [um] | "
            f"{_cell(still['seed']['hand_rms_um'], 3)} / "
            f"{_cell(still['seed']['hand_peak_um'], 2)} | "
            f"{_cell(still['ours']['hand_rms_um'], 3)} / "
            f"{_cell(still['ours']['hand_peak_um'], 2)} |",
        ]
        if all('noise_seeds' in still[c] for c in ('seed', 'ours')):
            seeds = ', '.join(str(seed) for seed in still['ours']['noise_seeds'])
            for key, label, digits in (
                ('ripple_a_per_noise_seed', 'ripple [A]', 3),
                ('hand_rms_um_per_noise_seed', 'Table 6.2 RMS [um]', 3),
            ):
                lines.append(
                    f'| {label}, noise seeds {seeds}: mean (min-max) | '
                    + ' | '.join(
                        f"{_cell(float(np.mean(still[c][key])), digits)} "
                        f"({_cell(min(still[c][key]), digits)}-"
                        f"{_cell(max(still[c][key]), digits)})"
                        for c in ('seed', 'ours')
                    )
                    + ' |'
                )
        speeds = {
            (t['controller'], t['case']): t for t in section['beyond_tracking'] if t['rig'] == name
        }
        for case in dict.fromkeys(case for _, case in speeds):
            seed, mine = speeds[('seed', case)], speeds[('ours', case)]
            lines.append(
                f"| tracking {case}, RMS / peak [um] | {_cell(seed['rms_um'], 2)} / "
                f"{_cell(seed['peak_um'], 2)} | {_cell(mine['rms_um'], 2)} / "
                f"{_cell(mine['peak_um'], 2)} |"
            )
        parked = {
            controller: [
                by_key.get((name, controller, 'nominal', label), {}).get('parked_um', math.nan)
                for label in labels
            ]
            for controller in ('seed', 'ours')
        }
        lines.append(
            f'| parked: mean abs error over each hold from {ex.STANDSTILL_SETTLE:g} s, the six '
            'steps [um] | '
            + ' | '.join(' '.join(_cell(v, 2) for v in parked[c]) for c in ('seed', 'ours'))
            + ' |'
        )
        verdict = section['beyond_verdicts'][name]
        lines += [
            '',
            'Targets met: '
            + ', '.join(
                f"{key} {'yes' if value else '**no**'}" for key, value in verdict['meets'].items()
            )
            + '.  No worse than the seed at the nominal point: '
            + ', '.join(
                f"{key} {'yes' if value else '**no**'}"
                for key, value in verdict['no_worse_than_seed'].items()
            )
            + '.',
            '',
            f'Ablation ({AS_BUILT[name]}, nominal point; each row adds one improvement to '
            'the row above; worst of the six steps):',
            '',
            '| step | undershoot [um] | overshoot [um] | settling [ms] | ripple [A] | '
            '6.2 RMS [um] | tracking RMS, worst [um] |',
            '| --- | ---: | ---: | ---: | ---: | ---: | ---: |',
        ]
        for row in section['beyond_ablation'][name]:
            if 'error' in row:
                lines.append(f"| {row['step']} | refused: {row['error']} | | | | | |")
                continue
            lines.append(
                f"| {row['step']} | {_cell(row['undershoot_um'])} | "
                f"{_cell(row['overshoot_um'])} | {_cell(row['settling_ms'])} | "
                f"{_cell(row['ripple_a'], 3)} | {_cell(row['hand_rms_um'], 3)} | "
                f"{_cell(row['tracking_rms_um'], 2)} |"
            )
        lines.append('')
    return lines
