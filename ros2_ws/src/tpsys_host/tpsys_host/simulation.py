"""The same cores as the ROS graph, looped in one process without ROS.

The data flow per sample period k is the graph's: the plant's truth and encoder latch
of k, the servo's control step k, the host's reaction to that step (commands queued
for a later start step), then the plant's advance to k+1 with the servo's current.
In sim-clock mode the graph must give bit-identical signals; test_equivalence checks it
through the signal digests.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass, field

from tpsys_host.metrics import format_table
from tpsys_host.rigs import DEFAULT_RIG, DEFAULT_SCENARIO, Rig, load_rig, rig_file, \
    scenario_file
from tpsys_host.scenario import PROFILES, PlannedCommand, Scenario, ScenarioResult, \
    ScenarioRunner, load_scenario
from ywagon_plant.plant_model import PlantSample, WagonPlant
from ywagon_servo.servo_core import MoveRequest, ServoController, ServoCycle


def move_request(command: PlannedCommand) -> MoveRequest:
    """The servo core's request for a planned command."""
    move = command.move
    return MoveRequest(move_id=command.move_id, profile=PROFILES[move.profile],
                       target_position=command.target_position,
                       start_step=command.start_step, max_velocity=move.max_velocity,
                       max_acceleration=move.max_acceleration, max_jerk=move.max_jerk,
                       cruise_velocity=move.cruise_velocity, window_start=move.window_start,
                       window_end=move.window_end)


@dataclass(frozen=True)
class SimulationRun:
    """Outcome of an in-process run: the result, steps run, wall time of the loop (s), period (s).

    The wall time covers the steps, not the digests and the result built after them
    (as the graph's real-time factor covers its first to its last record).
    """

    result: ScenarioResult
    steps: int
    wall_time: float
    period: float
    servo_records: list[ServoCycle] = field(default_factory=list)
    truth_records: list[PlantSample] = field(default_factory=list)

    @property
    def real_time_factor(self) -> float:
        """Simulated time over wall time."""
        return 0.0 if self.wall_time <= 0.0 else self.steps * self.period / self.wall_time


def simulate(rig: Rig, scenario: Scenario, *, use_truth: bool = True,
             max_steps: int = 10_000_000, keep_records: bool = False) -> SimulationRun:
    """Run a scenario on a rig with the plant, servo and host cores in this process.

    keep_records: also return every servo cycle and plant sample (for comparisons).
    """
    plant = WagonPlant(rig.plant)
    servo = ServoController(rig.servo)
    runner = ScenarioRunner(scenario, rig.servo.sample_period, use_truth=use_truth)
    servo_records: list[ServoCycle] = []
    truth_records: list[PlantSample] = []
    # Bound methods in locals: the loop body runs some 10^4 times a simulated second.
    latch, advance = plant.latch, plant.update
    control, on_truth, on_servo = servo.update, runner.on_truth_record, runner.on_servo_record
    started = time.perf_counter()
    step = 0
    truth = plant.truth()
    while not runner.finished and step < max_steps:
        if use_truth:
            on_truth(truth)
        _, ticks, signal_ok = latch()
        cycle = control(step, ticks, signal_ok)
        if keep_records:
            servo_records.append(cycle)
            truth_records.append(truth)
        for command in on_servo(cycle):
            response = servo.submit(move_request(command), step)
            if not response.accepted:
                runner.on_command_rejected(command.move_id, response.message)
        truth = advance(cycle.current_command, cycle.amplifier_enable)
        step += 1
    loop_time = time.perf_counter() - started
    return SimulationRun(runner.result(), step, loop_time, rig.servo.sample_period,
                         servo_records, truth_records)


def main(argv: list[str] | None = None) -> int:
    """``ros2 run tpsys_host simulate``: a scenario in-process, metrics table, JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rig', default=DEFAULT_RIG, help='rig name or parameters file')
    parser.add_argument('--scenario', default=DEFAULT_SCENARIO, help='scenario name or file')
    parser.add_argument('--results', help='write the results JSON here')
    args = parser.parse_args(argv)
    run = simulate(load_rig(rig_file(args.rig)), load_scenario(scenario_file(args.scenario)))
    print(format_table(run.result.moves))
    print(f'{run.steps} steps in {run.wall_time:.2f} s: '
          f'{run.real_time_factor:.1f} x real time')
    for error in run.result.errors:
        print(f'error: {error}', file=sys.stderr)
    if args.results:
        with open(args.results, 'w', encoding='utf-8') as stream:
            json.dump({'mode': 'in-process', 'rig': args.rig, **run.result.as_dict(),
                       'steps': run.steps, 'wall_time': run.wall_time}, stream, indent=2)
    return 0 if run.result.ok else 1
