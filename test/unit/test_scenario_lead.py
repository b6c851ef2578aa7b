"""When the runner plans moves: the lead invariant the host's CommandHorizon rests on,
and a late first record."""

from __future__ import annotations

import pytest

from tpsys_host.rigs import load_rig, rig_file, scenario_file
from tpsys_host.scenario import MINIMUM_LEAD, ScenarioRunner, load_scenario
from tpsys_host.simulation import simulate
from ywagon_plant.plant_model import WagonPlant
from ywagon_servo.servo_core import ServoController


@pytest.mark.parametrize('scenario', ['default', 'seed_steps', 'smoke'])
def test_every_command_starts_at_least_lead_steps_after_the_record_that_planned_it(
    scenario, monkeypatch
):
    """A command planned from the record of step s starts at s + lead_steps or later."""
    planned = []
    original = ScenarioRunner.on_servo_record

    def recording(self, record):
        commands = original(self, record)
        planned.extend((record.step, command.start_step, self.lead_steps) for command in commands)
        return commands

    monkeypatch.setattr(ScenarioRunner, 'on_servo_record', recording)
    run = simulate(load_rig(rig_file('air_y')), load_scenario(scenario_file(scenario)))
    assert run.result.ok
    assert len(planned) == len(run.result.moves) >= 1
    for step, start_step, lead_steps in planned:
        assert lead_steps == round(MINIMUM_LEAD / 420e-6)
        assert start_step >= step + lead_steps, (step, start_step)


def _first_commands(late_start: bool, first_seen: int):
    """The runner's answer to servo records that it sees only from step first_seen on."""
    rig = load_rig(rig_file('air_y'))
    plant, servo = WagonPlant(rig.plant), ServoController(rig.servo)
    runner = ScenarioRunner(
        load_scenario(scenario_file('smoke')),
        rig.servo.sample_period,
        use_truth=False,
        wall_clock=late_start,
    )
    for step in range(first_seen + 1):
        reading = plant.latch()
        cycle = servo.update(step, reading.ticks, reading.signal_ok)
        plant.update(cycle.current_command, cycle.amplifier_enable)
    return runner, runner.on_servo_record(cycle)


def test_a_late_first_record_fails_the_scenario_unless_late_start():
    """Seen first at step 500 (0.21 s, after the smoke scenario's start): an error in sim
    mode; with late_start (wall clock) the first move starts a lead after that record."""
    strict, commands = _first_commands(late_start=False, first_seen=500)
    assert commands == [] and strict.finished
    assert 'too late' in strict.result().errors[0]
    tolerant, (command,) = _first_commands(late_start=True, first_seen=500)
    assert command.start_step == 500 + tolerant.lead_steps
    assert not tolerant.finished
