"""Faults injected into the emulated rig by step: encoder, air supply, amplifier (Sec. 8.1-8.2).

Pure Python.  Expected values come from the fault models: a stopped counter, an
exponential pressure decay, dry friction mu (F_attraction + m g) of touched-down pads.
"""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace

import pytest

from plant_support import FREE, KF, PERIOD
from ywagon_plant import faults
from ywagon_plant.config import ATMOSPHERIC_PRESSURE, GRAVITY
from ywagon_plant.plant_model import FaultKind, WagonPlant

RESOLUTION = 0.5e-6  # m


def _coasting_plant(config=FREE) -> WagonPlant:
    """A frictionless wagon coasting at 1 mm/s (0.84 counts per period)."""
    plant = WagonPlant(config)
    plant.update(1e-3 * config.mass / PERIOD / KF)
    return plant


@pytest.mark.parametrize(
    'kind, signal_ok', [(FaultKind.ENCODER_SIGNAL_LOST, False), (FaultKind.ENCODER_FROZEN, True)]
)
def test_encoder_fault_stops_the_counter_and_the_counts_stay_lost(kind, signal_ok):
    """While the fault lasts the count holds; then it counts on from there, off by the gap."""
    plant = _coasting_plant()
    plant.schedule_fault(10, kind)
    plant.schedule_fault(30, kind, inject=False)
    readings, positions = {}, {}
    for _ in range(40):
        reading = plant.latch()
        readings[reading.step], positions[reading.step] = reading, plant.truth().position
        plant.update(0.0)
    true_count = {k: math.floor(x / RESOLUTION) for k, x in positions.items()}
    assert all(readings[k].ticks == true_count[k] and readings[k].signal_ok for k in range(1, 10))
    assert {readings[k].ticks for k in range(10, 30)} == {true_count[10]}
    assert all(readings[k].signal_ok is signal_ok for k in range(10, 30))
    lost = true_count[30] - true_count[10]
    assert lost == pytest.approx(20 * 0.84, abs=1.0)  # 20 periods at 0.84 counts each
    assert all(
        readings[k].ticks == true_count[k] - lost and readings[k].signal_ok for k in range(30, 40)
    )
    assert plant.faults == frozenset()


def test_fault_scheduled_in_the_past_applies_at_once():
    """A fault for an instant already reached shows in the next latch of the current step."""
    plant = _coasting_plant()
    for _ in range(5):
        plant.update(0.0)
    plant.schedule_fault(2, FaultKind.ENCODER_SIGNAL_LOST)
    assert plant.latch().step == 6 and not plant.latch().signal_ok
    assert plant.faults == {FaultKind.ENCODER_SIGNAL_LOST}


def test_amplifier_disabled_fault_removes_the_current():
    """AMPLIFIER_DISABLED: whatever the reference, no current and no force until it is cleared."""
    plant = WagonPlant(FREE)
    plant.schedule_fault(3, FaultKind.AMPLIFIER_DISABLED)
    plant.schedule_fault(6, FaultKind.AMPLIFIER_DISABLED, inject=False)
    samples = [plant.update(2.0) for _ in range(8)]
    currents = [s.current for s in samples]  # the truth at k + 1 of the period from k
    assert currents == [2.0, 2.0, 2.0, 0.0, 0.0, 0.0, 2.0, 2.0]
    coasting = samples[3:6]
    assert all(s.velocity == coasting[0].velocity and s.motor_force == 0.0 for s in coasting)


def test_air_pressure_falls_with_its_time_constant_and_recovers():
    """AIR_PRESSURE_LOSS: p - p_atm decays as exp(-t / tau); cleared, it returns to supply."""
    tau = 0.05
    config = replace(FREE, air_pressure_time_constant=tau)
    plant = WagonPlant(config)
    supply = config.air_supply_pressure
    assert plant.air_pressure == supply
    plant.schedule_fault(0, FaultKind.AIR_PRESSURE_LOSS)
    for k in range(1, 301):
        plant.update(0.0)
        expected = ATMOSPHERIC_PRESSURE + (supply - ATMOSPHERIC_PRESSURE) * math.exp(
            -k * PERIOD / tau
        )
        assert plant.air_pressure == pytest.approx(expected, rel=1e-9)
    plant.schedule_fault(plant.step, FaultKind.AIR_PRESSURE_LOSS, inject=False)
    low = plant.air_pressure
    for _ in range(int(25 * tau / PERIOD)):
        plant.update(0.0)
    assert low < config.air_lift_pressure
    assert plant.air_pressure == supply  # settled exactly: no more work per period


def test_pads_touch_down_and_brake_the_wagon_when_the_pressure_is_lost():
    """Without air the pads carry attraction and weight: mu (3416 N + m g) of dry friction."""
    config = replace(FREE, air_pressure_time_constant=0.01)
    contact = config.pad_friction_coefficient * (3416.0 + config.mass * GRAVITY)
    assert contact == pytest.approx(556.5, abs=0.1)
    plant = WagonPlant(config)
    for _ in range(20):
        moving = plant.update(5.0)
    assert moving.velocity > 0.0 and moving.friction_force == 0.0
    plant.schedule_fault(plant.step, FaultKind.AIR_PRESSURE_LOSS)
    samples = [plant.update(10.0) for _ in range(int(0.2 / PERIOD))]  # 380 N < mu F_N
    assert any(0.0 < s.friction_force < contact for s in samples)  # partly touched down
    final = samples[-1]
    assert final.stuck and final.velocity == 0.0
    assert plant.air_pressure == pytest.approx(ATMOSPHERIC_PRESSURE, abs=1.0)
    assert final.friction_force == pytest.approx(final.motor_force, rel=1e-9)  # held by the pads
    # more than mu F_N breaks the pads loose: they slide with that friction
    pushed = [plant.update(25.0) for _ in range(20)]
    assert not pushed[-1].stuck and pushed[-1].velocity > 0.0
    assert pushed[-1].friction_force == pytest.approx(contact, rel=1e-3)


def test_air_fault_on_a_rig_without_air_bearings_is_rejected():
    """A ball rig has no air supply: scheduling AIR_PRESSURE_LOSS raises and changes nothing."""
    plant = WagonPlant(replace(FREE, air_bearings=False))
    assert plant.air_pressure is None
    with pytest.raises(ValueError, match='air bearings'):
        plant.schedule_fault(0, FaultKind.AIR_PRESSURE_LOSS)
    assert plant.faults == frozenset()


def test_fault_names_load_without_the_plant_kernels():
    """The host, the recorder and the orchestrator read scenarios (their fault names)
    through tpsys_host.rigs and .scenario; those must not load numba (0.3 s of every
    node's start-up) nor scipy.  A fresh interpreter, so that nothing here counts."""
    loaded = subprocess.run(
        [
            sys.executable,
            '-c',
            'import sys, tpsys_host.rigs, tpsys_host.scenario; '
            "print(sorted({'numba', 'scipy', 'ywagon_plant.plant_model'} & set(sys.modules)))",
        ],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    assert loaded == '[]'
    assert FaultKind is faults.FaultKind  # (plant_model's name is the same enum)
