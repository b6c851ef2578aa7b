"""Fault scenarios through the in-process loop (tpsys_host.simulation), no rclpy."""

from __future__ import annotations

import math

import pytest

from tpsys_host.rigs import load_rig, rig_file, scenario_file
from tpsys_host.scenario import ScenarioError, load_scenario
from tpsys_host.simulation import simulate
from ywagon_plant.config import ATMOSPHERIC_PRESSURE

AIR_LOSS_AT = 0.3  # s: scenarios/air_loss.yaml


def test_air_loss_stops_the_wagon_before_the_pads_touch_down():
    """air_loss on air_y: the servo detects the falling supply within 0.1 s of the cut,
    brakes to rest (the true velocity too) and is held there before the pressure reaches
    the pads' lift pressure; the interrupted move has no metrics."""
    rig = load_rig(rig_file('air_y'))
    period = rig.servo.sample_period
    run = simulate(rig, load_scenario(scenario_file('air_loss')), keep_records=True)
    assert run.result.ok and run.result.moves == []
    cut = round(AIR_LOSS_AT / period)
    detected = run.result.servo_fault_step
    assert cut < detected < cut + round(0.1 / period)
    touchdown = (
        cut
        + rig.plant.air_pressure_time_constant
        * math.log(
            (rig.plant.air_supply_pressure - ATMOSPHERIC_PRESSURE)
            / (rig.plant.air_lift_pressure - ATMOSPHERIC_PRESSURE)
        )
        / period
    )
    after = run.servo_records[detected:]
    assert after[0].reference_velocity == pytest.approx(2.0)  # at full speed
    stopped = next(c.step for c in after if c.reference_velocity == 0.0)
    assert stopped < touchdown
    truth = {t.step: t for t in run.truth_records}
    resting = [truth[k].velocity for k in range(stopped + 20, int(touchdown))]
    assert max(abs(v) for v in resting) < 1e-3  # m/s: the wagon itself at rest
    assert all(c.amplifier_enable for c in after)


def test_a_scenario_cutting_the_air_supply_needs_air_bearings():
    """air_loss on the ball rig: a clear error before anything runs."""
    with pytest.raises(ScenarioError, match='air bearings'):
        simulate(load_rig(rig_file('ball_y')), load_scenario(scenario_file('air_loss')))
