"""The experiments' figures beside the thesis's: table cells, orderings, held-out checks.

Pure functions of the experiments' outcomes (experiments.Outcome by experiment name),
used by the report and by the calibration's objective.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tpsys_host import experiments as ex
from tpsys_host.thesis import (
    CASES,
    CONTROLLERS,
    D1_METRICS,
    D1_MOVES,
    FIG_5_4_FILTERED,
    FIG_5_6_RMS,
    FIG_5_6_SPEED,
    HALF_PERIOD_OVERSHOOT_RATIO,
    TABLE_6_1,
    TABLE_6_1_AIR_STEADY_RMS,
    TABLE_6_2,
    TABLE_D1,
    TABLES_5,
    Cell,
    in_band,
    within_factor,
)

#: "Removes" in the orderings: at most this fraction of the figure it is compared with.
REMOVES = 0.5


def table_d1(outcomes: dict[str, ex.Outcome]) -> list[Cell]:
    """Table D.1: both rigs, six steps, undershoot / overshoot / settling."""
    cells = []
    for rig in ('air', 'ball'):
        rows = ex.step_metrics(outcomes[f'steps_{rig}'])
        for (label, _), seeds, values in zip(D1_MOVES, TABLE_D1[rig], rows):
            for metric, seed, value in zip(D1_METRICS, seeds, values):
                kind = 'D.1 ms' if metric == 'settling_ms' else 'D.1 um'
                cells.append(
                    Cell(
                        'D.1',
                        (('rig', rig), ('move', label)),
                        metric,
                        seed,
                        value,
                        in_band(seed, value, kind),
                    )
                )
    return cells


def tables_5(outcomes: dict[str, ex.Outcome]) -> list[Cell]:
    """Tables 5.1-5.4: air rig, four controllers, three speeds and standstill."""
    cells = []
    for controller in CONTROLLERS:
        outcome = outcomes[f'tables5_{controller}']
        for (case, speed), seeds in zip(CASES, TABLES_5[controller]):
            if speed == 0.0:
                index = ex.standstill_indices(outcome, ex.last_move_id(outcome))
            else:
                index = ex.cruise_indices(outcome, speed, ex.CRUISE_TRANSIENT)
            values = [v * 1e6 for v in ex.rms_peak(ex.position_error(outcome, index))]
            for metric, seed, value in zip(('rms_um', 'peak_um'), seeds, values):
                cells.append(
                    Cell(
                        '5.1-5.4',
                        (('controller', controller), ('case', case)),
                        metric,
                        seed,
                        value,
                        in_band(seed, value, '5.x um'),
                    )
                )
    return cells


def table_6_1(outcomes: dict[str, ex.Outcome]) -> list[Cell]:
    """Table 6.1 (held out): velocity error at 1.8 m/s, within a factor of 2."""
    cells = []
    for rig in ('air', 'ball'):
        values = ex.cruise_velocity_error(outcomes[f'steps_{rig}'], ex.CRUISE_6_1, 0.0)
        for metric, seed, value in zip(('rms_m_s', 'peak_m_s'), TABLE_6_1[rig], values):
            cells.append(
                Cell('6.1', (('rig', rig),), metric, seed, value, within_factor(seed, value))
            )
    steady = ex.cruise_velocity_error(outcomes['steps_air'], ex.CRUISE_6_1, ex.CRUISE_TRANSIENT)[0]
    cells.append(
        Cell(
            '6.1',
            (('rig', 'air'),),
            'rms_m_s_without_initial_oscillation',
            TABLE_6_1_AIR_STEADY_RMS,
            steady,
            within_factor(TABLE_6_1_AIR_STEADY_RMS, steady),
        )
    )
    return cells


def table_6_2(outcomes: dict[str, ex.Outcome]) -> list[Cell]:
    """Table 6.2 (held out): standstill with the rig shaken by hand, within a factor of 2."""
    cells = []
    for rig in ('air', 'ball'):
        outcome = outcomes[f'hand_disturbance_{rig}']
        index = ex.standstill_indices(outcome, ex.last_move_id(outcome))
        values = [v * 1e6 for v in ex.rms_peak(ex.position_error(outcome, index))]
        for metric, seed, value in zip(('rms_um', 'peak_um'), TABLE_6_2[rig], values):
            cells.append(
                Cell('6.2', (('rig', rig),), metric, seed, value, within_factor(seed, value))
            )
    return cells


@dataclass
class FrictionBias:
    """Fig. 5.6 (held out): per estimator the velocity bias (m/s) and RMS error (um)."""

    bias: dict[str, float] = field(default_factory=dict)
    rms_um: dict[str, float] = field(default_factory=dict)


def friction_bias(outcomes: dict[str, ex.Outcome]) -> FrictionBias:
    """Fig. 5.6: the ball rig at 0.3 m/s with too high a static friction in the servo."""
    found = FrictionBias()
    for estimator in FIG_5_6_RMS:
        outcome = outcomes[f'friction_bias_{estimator}']
        found.bias[estimator] = ex.velocity_bias(outcome, FIG_5_6_SPEED)
        index = ex.cruise_indices(outcome, FIG_5_6_SPEED, ex.CRUISE_TRANSIENT)
        found.rms_um[estimator] = ex.rms_peak(ex.position_error(outcome, index))[0] * 1e6
    return found


def velocity_estimates(outcomes: dict[str, ex.Outcome]) -> dict[str, dict[str, float]]:
    """Figs. 5.2-5.4: per velocity (observed, raw, filtered) the mean undershoot and
    overshoot (um) and settling (ms) of the two 1.1 m steps, and the current's roughness
    at standstill (A)."""
    found = {}
    for label in ex.VELOCITY_ESTIMATORS:
        outcome = outcomes[f'velocity_{label}']
        rows = ex.step_metrics(outcome, count=2)
        found[label] = {
            'undershoot_um': float(np.mean([r[0] for r in rows])),
            'overshoot_um': float(np.mean([r[1] for r in rows])),
            'settling_ms': float(np.mean([r[2] for r in rows])),
            'current_roughness_a': ex.current_roughness(outcome, ex.last_move_id(outcome)),
        }
    return found


def half_period_ratio(outcomes: dict[str, ex.Outcome]) -> float:
    """Sec. 8.2: mean overshoot of the six steps at half the sample period over that at
    the full one (air rig)."""
    full = np.mean([row[1] for row in ex.step_metrics(outcomes['steps_air'])])
    half = np.mean([row[1] for row in ex.step_metrics(outcomes['half_period'])])
    return float(half / full) if full > 0.0 else math.nan


def _by(cells: list[Cell], **key: str) -> dict[str, float]:
    """metric -> emulator figure of the cells whose key has the given values."""
    return {
        c.metric: c.emulator for c in cells if all(dict(c.key).get(k) == v for k, v in key.items())
    }


def air_worse_than_ball(d1: list[Cell]) -> bool:
    """Table D.1's central ordering: the air rig overshoots more and settles later than
    the ball rig on every step (a move that never settles is worse than one that does)."""
    worse = []
    for label, _ in D1_MOVES:
        air, ball = _by(d1, rig='air', move=label), _by(d1, rig='ball', move=label)
        for metric in ('overshoot_um', 'settling_ms'):
            worse.append(
                air[metric] > ball[metric]
                or (math.isnan(air[metric]) and not math.isnan(ball[metric]))
            )
    return all(worse)


def orderings(
    d1: list[Cell],
    tables5: list[Cell],
    bias: FrictionBias,
    velocities: dict[str, dict[str, float]],
) -> list[dict]:
    """The thesis's qualitative findings, each with whether the emulator reproduces it."""
    found = [
        {
            'name': 'air worse than ball on every step in overshoot and settling (Table D.1)',
            'holds': air_worse_than_ball(d1),
        }
    ]
    rms = {
        (dict(c.key)['controller'], dict(c.key)['case']): c.emulator
        for c in tables5
        if c.metric == 'rms_um'
    }
    at = {
        case: {controller: rms[controller, case] for controller in CONTROLLERS}
        for case, _ in CASES
    }
    found.append(
        {
            'name': 'cogging feedforward best at 0.5 m/s (Table 5.2, RMS)',
            'holds': min(at['0.5 m/s'], key=at['0.5 m/s'].get) == 'cogging_ff',
        }
    )
    moving_worst = all(
        max(at[case], key=at[case].get) == 'integral_observer' for case in ('0.5 m/s', '0.1 m/s')
    )
    found.append(
        {
            'name': 'integral observer worst while moving (0.5 and 0.1 m/s) and best '
            'at standstill (Tables 5.2-5.4, RMS)',
            'holds': moving_worst
            and min(at['standstill'], key=at['standstill'].get) == 'integral_observer',
        }
    )
    found.append(
        {
            'name': 'dual observer removes the velocity bias of a too-high static '
            'friction (Fig. 5.6)',
            'holds': abs(bias.bias['dual_observer']) <= REMOVES * abs(bias.bias['luenberger']),
        }
    )
    found.append(
        {
            'name': 'raw velocity removes the undershoot (Fig. 5.3)',
            'holds': velocities['raw']['undershoot_um']
            <= REMOVES * velocities['observed']['undershoot_um'],
        }
    )
    return found


@dataclass
class Comparison:
    """Everything the report states about one set of rigs."""

    d1: list[Cell]
    tables5: list[Cell]
    table_6_1: list[Cell]
    table_6_2: list[Cell]
    friction_bias: FrictionBias
    velocities: dict[str, dict[str, float]]
    half_period_ratio: float
    orderings: list[dict]

    @property
    def d1_in_band(self) -> int:
        """Table D.1 cells in band (of 36)."""
        return sum(c.in_band for c in self.d1)

    @property
    def tables5_in_band(self) -> int:
        """Tables 5.1-5.4 cells in band (of 32)."""
        return sum(c.in_band for c in self.tables5)

    def as_dict(self) -> dict:
        """The report.json form."""
        return {
            'tables': {
                'D.1': [c.as_dict() for c in self.d1],
                '5.1-5.4': [c.as_dict() for c in self.tables5],
                '6.1': [c.as_dict() for c in self.table_6_1],
                '6.2': [c.as_dict() for c in self.table_6_2],
            },
            'in_band': {
                'D.1': [self.d1_in_band, len(self.d1)],
                '5.1-5.4': [self.tables5_in_band, len(self.tables5)],
            },
            'fig_5_6': {
                'velocity_bias_m_s': self.friction_bias.bias,
                'rms_um': self.friction_bias.rms_um,
                'seed_rms_um': FIG_5_6_RMS,
            },
            'figs_5_2_5_4': {
                'velocities': self.velocities,
                'seed_filtered': {
                    'overshoot_um': FIG_5_4_FILTERED[0],
                    'settling_ms': FIG_5_4_FILTERED[1],
                },
            },
            'half_sample_period': {
                'overshoot_ratio': self.half_period_ratio,
                'seed_ratio': HALF_PERIOD_OVERSHOOT_RATIO,
                'at_most_one_half': self.half_period_ratio <= 0.5,
            },
            'orderings': self.orderings,
        }


def compare(outcomes: dict[str, ex.Outcome]) -> Comparison:
    """All figures of a set of experiments' outcomes beside the thesis's."""
    d1, tables5 = table_d1(outcomes), tables_5(outcomes)
    bias, velocities = friction_bias(outcomes), velocity_estimates(outcomes)
    return Comparison(
        d1,
        tables5,
        table_6_1(outcomes),
        table_6_2(outcomes),
        bias,
        velocities,
        half_period_ratio(outcomes),
        orderings(d1, tables5, bias, velocities),
    )
