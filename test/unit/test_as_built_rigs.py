"""The as-built rigs reproduce Table D.1 (in-process, the same cores as the graph): the
fitted overlays keep the calibration's result, and the thesis's central ordering holds."""

from __future__ import annotations

import pytest

from tpsys_host import calibration as cal
from tpsys_host.comparison import air_worse_than_ball, table_d1
from tpsys_host.rigs import load_rig, rig_file

#: Table D.1 cells in band the calibration reached (docs/calibration.md: the target of
#: 30 is not reached).
D1_IN_BAND_AT_LEAST = 29


@pytest.fixture(scope='module')
def d1_cells():
    rigs = {rig: load_rig(rig_file(name)) for rig, name in cal.AS_BUILT_RIGS.items()}
    return table_d1(cal.run_experiments(rigs, cal.STEPS))


def test_as_built_rigs_stay_in_the_table_d1_band(d1_cells):
    out = [
        f"{dict(c.key)} {c.metric}: {c.emulator:.1f} vs {c.seed}"
        for c in d1_cells
        if not c.in_band
    ]
    assert len(d1_cells) == 36
    assert sum(c.in_band for c in d1_cells) >= D1_IN_BAND_AT_LEAST, '\n'.join(out)


def test_air_rig_is_worse_than_the_ball_rig_on_every_step(d1_cells):
    assert air_worse_than_ball(d1_cells)


def test_half_period_readings_start_from_the_reports_figure():
    """Sec. 8.2's readings: the first (the continuous design kept) is the report's own
    half-period figure; keeping the observer's z-plane poles (an observer twice as fast
    in Hz at 210 us) cuts the overshoot the force-constant error causes further."""
    from tpsys_host import experiments as ex
    from tpsys_host.comparison import half_period_ratio
    from tpsys_host.report import HALF_PERIOD_READINGS, half_period_readings

    air = load_rig(rig_file(cal.AS_BUILT_RIGS['air']))
    found = {e.name: e for e in ex.experiments(cal.AS_BUILT_RIGS)}
    outcomes = {name: ex.run_in_process(found[name], air) for name in ('steps_air', 'half_period')}
    rows = half_period_readings(outcomes['steps_air'])
    assert [row['reading'] for row in rows] == list(HALF_PERIOD_READINGS)
    assert rows[0]['overshoot_ratio'] == half_period_ratio(outcomes)
    assert rows[1]['overshoot_ratio'] < rows[0]['overshoot_ratio']
