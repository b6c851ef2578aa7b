"""The committed regression bags against today's cores (no DDS: the bags are read and the
cores replayed in-process), and proof that the comparison tolerates a last-bit change
and catches a small real one.

.ci/run runs this module under every OpenBLAS kernel (OPENBLAS_CORETYPE).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

import ywagon_servo.servo_core as servo_core
from tpsys_host.bags import Recording
from tpsys_host.regression import (
    RecordedRun,
    check_bag,
    compare_closed_loop,
    replay_plant,
    replay_servo,
)
from tpsys_host.rigs import rig_file, scenario_file
from tpsys_host.simulation import simulate
from ywagon_plant.plant_model import WagonPlant
from ywagon_servo.servo_core import ServoController

DATA = Path(__file__).resolve().parent / 'data'
CASES = (DATA / 'cases.txt').read_text().split()
RERECORD = 'scripts/record_regression_bags.sh'
ULP = 2.0**-52


@pytest.fixture(scope='module')
def typical():
    """The air rig's typical cases, as recorded."""
    return RecordedRun.load(DATA / 'air_y_typical')


@pytest.mark.parametrize('case', CASES)
def test_regression_bag_holds(case):
    """The bag was recorded with today's rig file and scenario, and servo replay, plant
    replay and closed loop all hold within their tolerances."""
    bag = DATA / case.replace('/', '_')
    rig, scenario = case.split('/')
    stored = Recording(bag).run_metadata
    assert stored['rig'] == rig_file(rig).read_text(
        encoding='utf-8'
    ), f'{rig}.yaml changed since the bag was recorded: re-record with {RERECORD} {case}'
    assert stored['scenario'] == scenario_file(scenario).read_text(
        encoding='utf-8'
    ), f'{scenario}.yaml changed since the bag was recorded: re-record with {RERECORD} {case}'
    divergences = check_bag(bag)
    assert not divergences, '\n'.join(str(d) for d in divergences) + (
        f'\nif the change is intended, re-record: {RERECORD} {case}'
    )


def test_regression_bags_are_small():
    """All bags together stay near 2 MB (the batch topics, compressed chunks)."""
    size = sum(path.stat().st_size for path in DATA.glob('*/*.mcap'))
    assert size < 2.3e6, f'{size / 1e6:.2f} MB'


def scaled_gains(monkeypatch, factor: float) -> None:
    """Make every servo core built from now on use its state-feedback gains times factor."""
    design = servo_core.state_feedback_gains
    monkeypatch.setattr(servo_core, 'state_feedback_gains', lambda *args: design(*args) * factor)


def test_a_five_percent_gain_change_is_caught(typical, monkeypatch):
    """Gains 5 % higher: the servo replay fails before the first move starts (at rest the
    loop already works against cogging), naming the field, both values and the
    tolerance."""
    scaled_gains(monkeypatch, 1.05)
    divergence = replay_servo(typical, ServoController(typical.rig.servo))
    assert divergence is not None
    first_move = int(typical.servo.steps[typical.servo.columns['move_id'] > 0].min())
    assert divergence.step <= first_move
    text = str(divergence)
    assert f'step {divergence.step}' in text and 'tolerance' in text and divergence.field in text


def test_a_small_plant_change_is_caught(typical):
    """0.1 % more mass on the plant: the plant replay fails once the wagon moves."""
    heavier = WagonPlant(replace(typical.rig.plant, mass=typical.rig.plant.mass * 1.001))
    divergence = replay_plant(typical, heavier)
    assert divergence is not None and divergence.what == 'plant replay'


def test_a_changed_scenario_is_caught(typical):
    """A hold 10 ms longer: the closed loop has other step indices."""
    moves = list(typical.scenario.moves)
    moves[0] = replace(moves[0], hold=moves[0].hold + 0.01)
    rerun = simulate(typical.rig, replace(typical.scenario, moves=tuple(moves)))
    assert compare_closed_loop(typical, rerun) is not None


def test_a_last_bit_change_is_tolerated(typical, monkeypatch):
    """What another CPU may do: the servo's gains and the plant's force constant one ulp
    off.  Every comparison still holds."""
    scaled_gains(monkeypatch, 1.0 + ULP)
    plant_config = replace(
        typical.rig.plant, force_constant=typical.rig.plant.force_constant * (1.0 + ULP)
    )
    assert replay_servo(typical, ServoController(typical.rig.servo)) is None
    assert replay_plant(typical, WagonPlant(plant_config)) is None
    rerun = simulate(replace(typical.rig, plant=plant_config), typical.scenario)
    assert compare_closed_loop(typical, rerun) is None
