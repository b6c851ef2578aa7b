"""The host's promise to the servo (CommandHorizon) rests on the runner's lead invariant."""

from __future__ import annotations

import pytest

from tpsys_host.rigs import load_rig, rig_file, scenario_file
from tpsys_host.scenario import MINIMUM_LEAD, ScenarioRunner, load_scenario
from tpsys_host.simulation import simulate


@pytest.mark.parametrize('scenario', ['default', 'seed_steps', 'smoke'])
def test_every_command_starts_at_least_lead_steps_after_the_record_that_planned_it(
        scenario, monkeypatch):
    """A command planned from the record of step s starts at s + lead_steps or later."""
    planned = []
    original = ScenarioRunner.on_servo_record

    def recording(self, record):
        commands = original(self, record)
        planned.extend((record.step, command.start_step, self.lead_steps)
                       for command in commands)
        return commands

    monkeypatch.setattr(ScenarioRunner, 'on_servo_record', recording)
    run = simulate(load_rig(rig_file('air_y')), load_scenario(scenario_file(scenario)))
    assert run.result.ok
    assert len(planned) == len(run.result.moves) >= 1
    for step, start_step, lead_steps in planned:
        assert lead_steps == round(MINIMUM_LEAD / 420e-6)
        assert start_step >= step + lead_steps, (step, start_step)
