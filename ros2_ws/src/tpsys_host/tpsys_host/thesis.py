"""The thesis's measurements on its two rigs, and when an emulated figure matches one.

The numbers are those of Amann (2012) as SPEC Sec. 6 distils them: Table D.1 (steps),
Tables 5.1-5.4 (air rig, constant speed and standstill, four controllers), Table 6.1
(1.8 m/s velocity error), Table 6.2 (standstill with the rig shaken by hand), Fig. 5.6
(the ball rig with too high a static friction), Figs. 5.3-5.4 (raw and filtered
velocity) and Sec. 8.2 (half the sample period).  Units: um, ms and m/s as the tables
print them.

A figure is in band when it lies within +-30 % of the thesis's or within an absolute
slack (3 um and 10 ms for Table D.1, 0.5 um for Tables 5.x), whichever is looser; the
held-out Tables 6.1 and 6.2 are compared within a factor of two.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Relative half-width of the band.
RELATIVE_BAND = 0.30
#: Absolute half-width of the band per kind of figure.
ABSOLUTE_BAND = {'D.1 um': 3.0, 'D.1 ms': 10.0, '5.x um': 0.5}
#: Held-out figures: within this factor of the thesis's, either way.
HELD_OUT_FACTOR = 2.0
#: Slack of the band's edge and of the held-out factor's, in the tables' units (um, ms):
#: the emulator's figures are differences of positions on the 0.5 um encoder grid, off
#: the grid by ~1e-11 um where a target is not a whole count (two counts print as
#: 0.9999999999871 um).
EDGE_SLACK = 1e-9

#: Table D.1, the order of its rows: (move label, distance m).
D1_MOVES = (
    ('1.1 m +', 1.1),
    ('1.1 m -', -1.1),
    ('0.01 m +', 0.01),
    ('0.01 m -', -0.01),
    ('0.001 m +', 0.001),
    ('0.001 m -', -0.001),
)
#: Table D.1's metrics, in the order of its columns.
D1_METRICS = ('undershoot_um', 'overshoot_um', 'settling_ms')
#: Table D.1: rig -> (undershoot um, overshoot um, settling ms) per move, in D1_MOVES order.
TABLE_D1 = {
    'air': ((26, 15, 100), (26, 15, 100), (29, 13, 62), (36, 18, 75), (34, 30, 85), (33, 28, 75)),
    'ball': ((6, 1, 13), (7, 4, 25), (9, 2, 20), (9, 3, 22), (8, 6, 16), (8, 6, 17)),
}

#: Tables 5.1-5.4: the controllers, as the tables' columns.
CONTROLLERS = ('benchmark', 'cogging_ff', 'dual_observer', 'integral_observer')
#: Tables 5.1-5.4: the cases (constant speed m/s, or 0 for standstill), as the tables.
CASES = (('2 m/s', 2.0), ('0.5 m/s', 0.5), ('0.1 m/s', 0.1), ('standstill', 0.0))
#: Tables 5.1-5.4: controller -> (RMS um, peak um) per case in CASES order.
TABLES_5 = {
    'benchmark': ((4.4, 8), (2.2, 5), (1.0, 3), (0.69, 1.5)),
    'cogging_ff': ((4.0, 7), (1.4, 2), (0.8, 2), (0.68, 1.5)),
    'dual_observer': ((4.2, 8), (2.3, 5), (1.0, 3), (0.65, 1.5)),
    'integral_observer': ((3.9, 8), (3.4, 7), (1.5, 4), (0.37, 1.0)),
}

#: Table 6.1: 1.8 m/s, velocity error (RMS m/s, peak m/s); the air rig's RMS without
#: the initial oscillation is 0.0012 (Sec. 6.2).
TABLE_6_1 = {'air': (0.0014, 0.006), 'ball': (0.0010, 0.0025)}
TABLE_6_1_AIR_STEADY_RMS = 0.0012
#: Table 6.2: standstill, the rig moved ~100 um by hand, position error (RMS um, peak um).
TABLE_6_2 = {'air': (0.44, 3.0), 'ball': (0.16, 1.0)}
#: Fig. 5.6, ball rig, static friction set too high: RMS position error at 0.3 m/s (um)
#: with the state observer and with the dual observer.
FIG_5_6_RMS = {'luenberger': 0.59, 'dual_observer': 0.47}
FIG_5_6_SPEED = 0.3
#: Fig. 5.4: filtered velocity, overshoot (um) and settling to 1 um (ms).
FIG_5_4_FILTERED = (9.0, 50.0)
#: Sec. 8.2: half the sample period cut the overshoot to about this fraction.
HALF_PERIOD_OVERSHOOT_RATIO = 1.0 / 3.0

#: The figures the calibration does not fit: the report's held-out checks.
HELD_OUT = ('6.1', '6.2', 'Fig. 5.6', 'Figs. 5.2-5.4', 'Sec. 8.2 half sample period')


def band(seed: float, kind: str) -> float:
    """Half-width of the band around a thesis figure of a kind in ABSOLUTE_BAND."""
    return max(RELATIVE_BAND * abs(seed), ABSOLUTE_BAND[kind])


def in_band(seed: float, emulator: float, kind: str) -> bool:
    """Whether an emulated figure lies in the band of the thesis's (NaN: never)."""
    return not math.isnan(emulator) and abs(emulator - seed) <= band(seed, kind) + EDGE_SLACK


def within_factor(seed: float, emulator: float, factor: float = HELD_OUT_FACTOR) -> bool:
    """Whether an emulated figure lies within a factor of the thesis's, either way."""
    return (
        not math.isnan(emulator)
        and seed / factor - EDGE_SLACK <= emulator <= seed * factor + EDGE_SLACK
    )


@dataclass(frozen=True)
class Cell:
    """One table cell: where it is, the thesis's figure, the emulator's, in band or not."""

    table: str
    key: tuple[tuple[str, str], ...]
    metric: str
    seed: float
    emulator: float
    in_band: bool

    def as_dict(self) -> dict:
        """The report.json form: the key fields, metric, seed, emulator, in_band."""
        emulator = None if math.isnan(self.emulator) else round(self.emulator, 4)
        return {
            **dict(self.key),
            'metric': self.metric,
            'seed': self.seed,
            'emulator': emulator,
            'in_band': self.in_band,
        }
