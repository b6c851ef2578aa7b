"""The thesis's experiments as scenarios, run on a rig, and the figures they give (no rclpy).

Each experiment is a scenario document (moves, and the servo or plant settings it
needs) for a Y rig.  It runs through the cores in this process (:func:`run_in_process`,
a loaded Rig, so the calibration can vary it) or through the ROS graph with the
orchestrator, recorded to a bag (:func:`run_graph`); either way the figures come from
the same per-period records by the same functions, so the two give the same numbers
in sim-clock mode (the graph's records are the in-process loop's, bit for bit).

Windows the thesis does not define exactly, chosen once here:

* constant speed (Tables 5.1-5.3, Fig. 5.6): the part of the reference at constant
  velocity from CRUISE_TRANSIENT after it starts.  Sec. 6.2 separates "the initial
  oscillation" from the constant-velocity error the same way, and Tables 5.1-5.3's
  peak-to-RMS ratios (1.8-2.5) are those of a steady ripple, not of a start transient,
  which Table D.1 shows is tens of um on the air rig;
* Table 6.1: the whole constant-velocity part (the thesis's 0.0014 m/s includes the
  initial oscillation; its 0.0012 without it is the steady figure, also reported), and
  the velocity error as the servo logs it, reference minus estimated velocity;
* standstill (Table 5.4, 6.2): the hold from STANDSTILL_SETTLE after the reference
  ends to the next move.
"""

from __future__ import annotations

import json
import math
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from tpsys_host.rigs import Rig, load_rig, rig_file, rig_for_scenario, scenario_file
from tpsys_host.scenario import parse_scenario
from tpsys_host.thesis import CASES, CONTROLLERS, D1_MOVES, FIG_5_6_SPEED
from ywagon_common.parameters import load_yaml

#: Start of a constant-speed part left out of Tables 5.1-5.3 and Fig. 5.6, s.
CRUISE_TRANSIENT = 0.1
#: Time after the reference ends before a standstill window starts, s.
STANDSTILL_SETTLE = 0.2
#: The id of the first of Table D.1's six steps in a steps document (move 1 goes to
#: the start position).
FIRST_STEP_MOVE = 2
#: Table 6.1's speed, m/s.
CRUISE_6_1 = 1.8
#: The servo settings of the Tables 5.1-5.4 controllers: the seed's benchmark (state
#: observer, friction feedforward) and each of the three additions alone.
CONTROLLER_SETTINGS = {
    'benchmark': {'velocity_estimator': 'luenberger', 'feedforward_cogging': False},
    'cogging_ff': {'velocity_estimator': 'luenberger', 'feedforward_cogging': True},
    'dual_observer': {'velocity_estimator': 'dual_observer', 'feedforward_cogging': False},
    'integral_observer': {'velocity_estimator': 'integral_observer', 'feedforward_cogging': False},
}
#: Figs. 5.2-5.4: the benchmark controller with each velocity (Sec. 5.5-5.6.1).
VELOCITY_ESTIMATORS = {
    'observed': 'luenberger',
    'raw': 'raw_difference',
    'filtered': 'filtered_difference',
}
#: Fig. 5.6: the servo's friction with "static friction set too high": the breakaway
#: force (Sec. 4.3.1, 40 N) as its Coulomb friction, in both directions.
TOO_HIGH_FRICTION = {'friction_coulomb_positive': 40.0, 'friction_coulomb_negative': 40.0}
#: Table 6.2: the rig moved about 100 um back and forth by hand (a 3 Hz sine, from rest).
HAND_DISTURBANCE = {
    'frame_motion_amplitudes': [100.0e-6],
    'frame_motion_frequencies': [3.0],
    'frame_motion_phases': [math.pi / 2.0],
}
#: Fields of the records the figures need.
SERVO_FIELDS = (
    'step',
    'move_id',
    'reference_position',
    'reference_velocity',
    'reference_acceleration',
    'measured_position',
    'estimated_velocity',
    'current_command',
    'target_position',
)
TRUTH_FIELDS = ('step', 'position', 'velocity')


@dataclass(frozen=True)
class Experiment:
    """A scenario document for the air ('air') or the ball ('ball') Y rig."""

    name: str
    rig: str
    document: dict


@dataclass
class Outcome:
    """What a run gives: each move's metrics (MoveMetrics.as_dict, NaN for null) and the
    servo's and plant's records as columns (the truth aligned to the servo's steps)."""

    moves: list[dict]
    servo: dict[str, np.ndarray]
    truth: dict[str, np.ndarray]
    period: float


def _steps_document() -> dict:
    """The seed_steps scenario (Table D.1's six steps after a positioning move)."""
    document = load_yaml(scenario_file('seed_steps'))
    distances = [move.get('by') for move in document['moves'][1:]]
    if distances != [distance for _, distance in D1_MOVES]:
        raise ValueError(f'seed_steps no longer holds the steps of Table D.1: {distances}')
    return document


def _hold(position: float, hold: float) -> dict:
    return {'target': position, 'hold': hold}


def _cruise(distance: float, speed: float, hold: float) -> dict:
    return {'by': distance, 'profile': 'constant_velocity', 'cruise_velocity': speed, 'hold': hold}


def experiments(rig_names: dict[str, str]) -> list[Experiment]:
    """Every experiment of the report on the rigs named for 'air' and 'ball'."""
    steps = _steps_document()
    cruise_6_1 = dict(steps, moves=steps['moves'] + [_cruise(1.1, CRUISE_6_1, 0.2)])
    found = [
        Experiment('steps_air', rig_names['air'], dict(cruise_6_1, name='steps_air')),
        Experiment('steps_ball', rig_names['ball'], dict(cruise_6_1, name='steps_ball')),
    ]
    tables5_moves = [_hold(0.1, 0.2)]
    for _, speed in CASES:
        if speed == 0.0:
            tables5_moves.append(_hold(0.1, STANDSTILL_SETTLE + 0.6))
        else:
            distance = {2.0: 1.1, 0.5: 0.4, 0.1: 0.1}[speed]
            tables5_moves += [_cruise(distance, speed, 0.2), _cruise(-distance, speed, 0.2)]
    for controller in CONTROLLERS:
        found.append(
            Experiment(
                f'tables5_{controller}',
                rig_names['air'],
                {
                    'name': f'tables5_{controller}',
                    'start_time': 0.05,
                    'moves': tables5_moves,
                    'servo': CONTROLLER_SETTINGS[controller],
                },
            )
        )
    long_steps = [_hold(0.1, 0.2), {'by': 1.1, 'hold': 0.3}, {'by': -1.1, 'hold': 0.3}]
    for label, estimator in VELOCITY_ESTIMATORS.items():
        found.append(
            Experiment(
                f'velocity_{label}',
                rig_names['air'],
                {
                    'name': f'velocity_{label}',
                    'start_time': 0.05,
                    'moves': long_steps,
                    'servo': {**CONTROLLER_SETTINGS['benchmark'], 'velocity_estimator': estimator},
                },
            )
        )
    for rig in ('air', 'ball'):
        found.append(
            Experiment(
                f'hand_disturbance_{rig}',
                rig_names[rig],
                {
                    'name': f'hand_disturbance_{rig}',
                    'start_time': 0.05,
                    'moves': [{'by': 0.0001, 'hold': STANDSTILL_SETTLE + 0.8}],
                    'plant': HAND_DISTURBANCE,
                },
            )
        )
    for estimator in ('luenberger', 'dual_observer'):
        found.append(
            Experiment(
                f'friction_bias_{estimator}',
                rig_names['ball'],
                {
                    'name': f'friction_bias_{estimator}',
                    'start_time': 0.05,
                    'moves': [_hold(0.1, 0.2), _cruise(0.6, FIG_5_6_SPEED, 0.2)],
                    'servo': {**TOO_HIGH_FRICTION, 'velocity_estimator': estimator},
                },
            )
        )
    found.append(
        Experiment(
            'half_period',
            rig_names['air'],
            dict(
                steps,
                name='half_period',
                plant={'sample_period': 210e-6},
                servo={'sample_period': 210e-6},
            ),
        )
    )
    return found


# ------------------------------------------------------------------------------ running
def _columns(records: list, fields: tuple[str, ...]) -> dict[str, np.ndarray]:
    return {name: np.array([getattr(record, name) for record in records]) for name in fields}


def _aligned_truth(servo_steps: np.ndarray, truth: dict[str, np.ndarray]) -> dict:
    """The truth records at the servo's steps (the plant's record of each step)."""
    index = np.searchsorted(truth['step'], servo_steps)
    index = np.clip(index, 0, len(truth['step']) - 1)
    if not np.array_equal(truth['step'][index], servo_steps):
        raise ValueError('the plant records do not cover the servo records\' steps')
    return {name: column[index] for name, column in truth.items()}


def _moves(metrics: list[dict]) -> list[dict]:
    """Move metrics with null (JSON) as NaN."""

    def plain(value):
        if isinstance(value, dict):
            return {key: plain(item) for key, item in value.items()}
        return math.nan if value is None else value

    return [plain(move) for move in metrics]


def scenario_of(experiment: Experiment):
    """The experiment's Scenario."""
    return parse_scenario(experiment.document, experiment.name)


def run_in_process(experiment: Experiment, rig: Rig) -> Outcome:
    """Run an experiment through the cores in this process on a loaded rig."""
    from tpsys_host.simulation import simulate

    scenario = scenario_of(experiment)
    run = simulate(rig, scenario, keep_records=True)
    servo = _columns(run.servo_records, SERVO_FIELDS)
    truth = _aligned_truth(servo['step'], _columns(run.truth_records, TRUTH_FIELDS))
    period = rig_for_scenario(rig, scenario).servo.sample_period
    return Outcome(_moves([m.as_dict() for m in run.result.moves]), servo, truth, period)


def run_graph(
    experiment: Experiment,
    rig_name: str,
    workdir: Path,
    orchestrate: Path,
    params_files: tuple[Path, ...] = (),
) -> Outcome:
    """Run an experiment through the ROS graph (the orchestrator, sim clock), recorded,
    the nodes reading params_files after the rig's; its figures from the bag.  Raises
    RuntimeError if the run fails."""
    from tpsys_host.bags import Recording

    workdir.mkdir(parents=True, exist_ok=True)
    scenario = workdir / f'{experiment.name}.yaml'
    scenario.write_text(yaml.safe_dump(experiment.document, sort_keys=False), encoding='utf-8')
    bag, results = workdir / f'{experiment.name}_bag', workdir / f'{experiment.name}.json'
    completed = subprocess.run(
        [
            str(orchestrate),
            '--rig',
            rig_name,
            '--scenario',
            str(scenario),
            '--clock',
            'sim',
            '--record',
            str(bag),
            '--results',
            str(results),
            '--log-dir',
            str(workdir / f'{experiment.name}_logs'),
            *(item for path in params_files for item in ('--params-file', str(path))),
        ],
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
    )
    summary = json.loads(results.read_text()) if results.exists() else {}
    if 'results' not in summary:
        raise RuntimeError(
            f'{experiment.name} on {rig_name} failed:\n{completed.stdout}\n{completed.stderr}'
        )
    recording = Recording(bag)
    servo_table, truth_table = recording.records('servo'), recording.records('truth')
    moves = _moves(summary['results']['moves'])
    # the scenario's records: the host lingers after its last step so the loop stops first
    kept = servo_table.columns['step'] <= summary['results']['last_step']
    servo = {
        name: servo_table.columns[name][kept] for name in SERVO_FIELDS if name != 'target_position'
    }
    servo['target_position'] = _targets(servo, moves)
    truth = _aligned_truth(
        servo['step'], {name: truth_table.columns[name] for name in TRUTH_FIELDS}
    )
    rig = rig_for_scenario(
        load_rig(rig_file(rig_name), extra=params_files), scenario_of(experiment)
    )
    return Outcome(moves, servo, truth, rig.servo.sample_period)


def _targets(servo: dict[str, np.ndarray], moves: list[dict]) -> np.ndarray:
    """The servo's target per record, as its core logs it and ServoState does not carry:
    the active move's target, the reference (the hold) before the first move."""
    targets = servo['reference_position'].copy()
    for move in moves:
        targets[servo['move_id'] == move['move_id']] = move['target_position']
    return targets


def orchestrator() -> Path:
    """The installed orchestrator executable (for run_graph)."""
    from tpsys_host.orchestrator import executable

    return executable('tpsys_host', 'orchestrate')


# ------------------------------------------------------------------------------ figures
def _segments(mask: np.ndarray) -> list[np.ndarray]:
    """Indices of each run of True in a boolean array."""
    index = np.flatnonzero(mask)
    if index.size == 0:
        return []
    return np.split(index, np.flatnonzero(np.diff(index) > 1) + 1)


def cruise_indices(outcome: Outcome, speed: float, skip: float) -> np.ndarray:
    """Records at constant reference speed `speed` (m/s), each constant-speed part
    without its first `skip` seconds."""
    servo = outcome.servo
    mask = (servo['reference_acceleration'] == 0.0) & (
        np.abs(np.abs(servo['reference_velocity']) - speed) <= 1e-9 * speed
    )
    drop = int(round(skip / outcome.period))
    parts = [segment[drop:] for segment in _segments(mask)]
    return np.concatenate(parts) if parts else np.array([], dtype=int)


def standstill_indices(outcome: Outcome, move_id: int) -> np.ndarray:
    """Records of a move's hold from STANDSTILL_SETTLE after its reference ends."""
    servo = outcome.servo
    mine = np.flatnonzero(servo['move_id'] == move_id)
    at_rest = mine[
        (servo['reference_velocity'][mine] == 0.0)
        & (servo['reference_position'][mine] == servo['target_position'][mine])
    ]
    if at_rest.size == 0:
        return at_rest
    start = at_rest[0] + int(round(STANDSTILL_SETTLE / outcome.period))
    return mine[mine >= start]


def rms_peak(values: np.ndarray) -> tuple[float, float]:
    """(RMS, largest absolute value) of an array; NaN for an empty one."""
    if values.size == 0:
        return math.nan, math.nan
    return float(np.sqrt(np.mean(np.square(values)))), float(np.max(np.abs(values)))


def position_error(outcome: Outcome, index: np.ndarray) -> np.ndarray:
    """Reference minus measured position at the records, m."""
    servo = outcome.servo
    return servo['reference_position'][index] - servo['measured_position'][index]


def step_metrics(
    outcome: Outcome, first_move: int = FIRST_STEP_MOVE, count: int = len(D1_MOVES)
) -> list[tuple[float, float, float]]:
    """(undershoot um, overshoot um, settling ms) of count steps from move first_move on
    (NaN settling for a move that never settled; all NaN for one the run did not reach,
    after a fault)."""
    by_id = {move['move_id']: move for move in outcome.moves}
    rows = []
    for move_id in range(first_move, first_move + count):
        move = by_id.get(move_id)
        if move is None:
            rows.append((math.nan, math.nan, math.nan))
            continue
        settle = move['settling_time'] * 1e3 if move['settled'] else math.nan
        rows.append((move['undershoot'] * 1e6, move['overshoot'] * 1e6, settle))
    return rows


def last_move_id(outcome: Outcome) -> int:
    """The id of the run's last move."""
    return int(outcome.servo['move_id'].max())


def cruise_velocity_error(outcome: Outcome, speed: float, skip: float) -> tuple[float, float]:
    """(RMS, peak) m/s of reference minus estimated velocity at constant speed."""
    index = cruise_indices(outcome, speed, skip)
    servo = outcome.servo
    return rms_peak(servo['reference_velocity'][index] - servo['estimated_velocity'][index])


def velocity_bias(outcome: Outcome, speed: float) -> float:
    """Mean estimated minus true velocity at constant speed (m/s), after the transient."""
    index = cruise_indices(outcome, speed, CRUISE_TRANSIENT)
    if index.size == 0:
        return math.nan
    return float(
        np.mean(outcome.servo['estimated_velocity'][index] - outcome.truth['velocity'][index])
    )


def current_roughness(outcome: Outcome, move_id: int) -> float:
    """RMS of the period-to-period change of the commanded current over a move's
    standstill window, A: how noisy the current is (Fig. 5.3: raw velocity)."""
    index = standstill_indices(outcome, move_id)
    if index.size < 2:
        return math.nan
    return rms_peak(np.diff(outcome.servo['current_command'][index]))[0]
