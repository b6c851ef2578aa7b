"""The as-built rigs reproduce Table D.1 (in-process, the same cores as the graph): the
fitted overlays keep the calibration's result, and the thesis's central ordering holds."""

from __future__ import annotations

import pytest

from tpsys_host import calibration as cal
from tpsys_host.comparison import air_worse_than_ball, table_d1
from tpsys_host.rigs import load_rig, rig_file

#: Table D.1 cells in band the calibration reached (docs/calibration.md: the target of
#: 30 is not reached).
D1_IN_BAND_AT_LEAST = 28


@pytest.fixture(scope='module')
def d1_cells():
    rigs = {rig: load_rig(rig_file(name)) for rig, name in cal.AS_BUILT_RIGS.items()}
    return table_d1(cal.run_experiments(rigs, ('steps_air', 'steps_ball')))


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
