"""Sub-step convergence: halving the integration step changes no reported metric.

The in-process loop (no ROS) runs the default scenario on each Y rig with the rig's
sub-steps N and with 2N.

* Open loop, the same currents into both plants: the positions agree to far below an
  encoder count (RK4 at 10 sub-steps: ~1e-11 m), so the integration has converged.
* Closed loop: every step metric agrees within the resolution it is measured with (one
  encoder count for positions, one sample period for times: tpsys_host.regression).  In
  the loop a count can flip where the true position passes a count edge within the
  integration error, and a flipped count moves a metric by at most that resolution.
"""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from tpsys_host.regression import metric_resolution
from tpsys_host.rigs import load_rig, rig_file, scenario_file
from tpsys_host.scenario import load_scenario
from tpsys_host.simulation import simulate
from ywagon_plant.period_schedule import ReferenceLine
from ywagon_plant.plant_model import WagonPlant


def _differences(coarse, fine, resolution) -> list[tuple[int, str, float]]:
    """(move, metric, |difference|) of every metric that differs by more than its resolution."""
    found = []
    for a, b in zip(coarse, fine):
        for name, allowed in resolution.items():
            first, second = getattr(a, name), getattr(b, name)
            pairs = (
                [(name, first, second)]
                if not hasattr(first, 'rms')
                else [
                    (f'{name}.{part}', getattr(first, part), getattr(second, part))
                    for part in ('rms', 'peak')
                ]
            )
            for label, x, y in pairs:
                if math.isnan(x) and math.isnan(y):
                    continue
                if not abs(x - y) <= allowed + 1e-15:
                    found.append((a.move_id, label, abs(x - y)))
    return found


@pytest.mark.parametrize('rig_name', ['air_y', 'ball_y'])
def test_halving_the_sub_step_changes_no_metric_by_its_resolution(rig_name):
    """Default scenario with N and 2N sub-steps: the open-loop positions agree to 1e-9 m,
    and every metric of every move within its resolution."""
    rig = load_rig(rig_file(rig_name))
    substeps = rig.plant.substeps
    assert 10 <= substeps <= 20
    finer = replace(rig.plant, substeps=2 * substeps)
    scenario = load_scenario(scenario_file('default'))
    coarse = simulate(rig, scenario, keep_records=True)
    fine = simulate(replace(rig, plant=finer), scenario)
    assert coarse.result.ok and fine.result.ok
    assert len(coarse.result.moves) == len(fine.result.moves) == len(scenario.moves)
    assert _differences(coarse.result.moves, fine.result.moves, metric_resolution(rig)) == []
    plants = WagonPlant(rig.plant), WagonPlant(finer)
    lines = [ReferenceLine(rig.plant.output_delay_periods) for _ in plants]
    largest = 0.0
    for cycle in coarse.servo_records:
        a, b = (
            plant.update(*line.send(cycle.current_command, cycle.amplifier_enable))
            for plant, line in zip(plants, lines)
        )
        largest = max(largest, abs(a.position - b.position))
    assert largest < 1e-9
