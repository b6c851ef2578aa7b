"""The same cores as the ROS graph, looped in one process without ROS.

The data flow per sample period k is the graph's: the plant's truth and encoder latch
of k, the servo's control step k, the host's reaction to that step (commands queued
for a later start step), then the plant's advance to k+1 with the current that drives
period k (with output_delay_periods d, the one the servo computed at k-d).
An air rig's supply pressure reaches the servo as the plant node publishes it, a reading
every air_pressure_period stamped with its instant (the servo uses a reading from the
next step on), and the scenario's faults are scheduled in the plant as the host's
FaultCommands would.  In sim-clock mode the graph must give bit-identical signals;
test_graph_equals_in_process_loop checks it through the signal digests.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from tpsys_host.metrics import format_table
from tpsys_host.rigs import (
    DEFAULT_RIG,
    DEFAULT_SCENARIO,
    Rig,
    check_scenario_on_rig,
    load_rig,
    rig_file,
    rig_for_scenario,
    scenario_file,
)
from tpsys_host.scenario import (
    FAULTS,
    Scenario,
    ScenarioError,
    ScenarioResult,
    ScenarioRunner,
    load_scenario,
    servo_fault_line,
)
from ywagon_common.parameters import FileSyntaxError, ParameterError
from ywagon_common.timebase import seconds_to_ns
from ywagon_plant.period_schedule import ReferenceLine
from ywagon_plant.plant_model import FaultKind, PlantSample, WagonPlant
from ywagon_servo.sampled_input import SampledInput
from ywagon_servo.servo_core import ServoController, ServoCycle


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


def _control_step(
    rig: Rig, plant: WagonPlant, servo: ServoController, runner: ScenarioRunner
) -> Callable[..., ServoCycle]:
    """servo.update(step, ticks, signal_ok, ...), given the air_pressure readings the plant node
    would publish (every air_pressure_period, stamped with the instant) where they can
    matter: an air supply that an injected loss lowers, one below the servo's limit, or
    readings further apart than the servo's timeout.  Otherwise they would all be the
    full supply, fresh, and are left out (they cost 3 % of the loop)."""
    supply_can_fall = (
        any(f.fault == FAULTS['air_pressure_loss'] for f in runner.faults)
        or rig.plant.air_supply_pressure < rig.servo.air_pressure_min
        or rig.plant_loop.air_pressure_period > rig.servo_loop.air_pressure_timeout
    )
    update = servo.update
    lag = 1 + rig.plant.output_delay_periods  # the monitor's period was driven from k-lag
    if plant.air_pressure is None or not supply_can_fall:

        def control(
            step: int, ticks: int, signal_ok: bool, ready: bool, current: float, sensed: float
        ) -> ServoCycle:
            return update(
                step, ticks, signal_ok, None, ready, current, max(-1, step - lag), sensed
            )

        return control
    every = max(1, round(rig.plant_loop.air_pressure_period / rig.plant.sample_period))
    period_ns = seconds_to_ns(rig.servo.sample_period)
    readings = SampledInput(seconds_to_ns(rig.servo_loop.air_pressure_timeout))

    def control_with_pressure(
        step: int, ticks: int, signal_ok: bool, ready: bool, current: float, sensed: float
    ) -> ServoCycle:
        if step % every == 0:
            readings.add(step * period_ns, plant.air_pressure)
        return update(
            step,
            ticks,
            signal_ok,
            readings.value_at(step * period_ns),
            ready,
            current,
            max(-1, step - lag),
            sensed,
        )

    return control_with_pressure


def simulate(
    rig: Rig,
    scenario: Scenario,
    *,
    use_truth: bool = True,
    max_steps: int = 10_000_000,
    keep_records: bool = False,
) -> SimulationRun:
    """Run a scenario on a rig with the plant, servo and host cores in this process.

    The scenario's own parameter values (its plant and servo sections) apply on top of
    the rig.  keep_records: also return every servo cycle and plant sample (for comparisons).
    Raises ScenarioError for a fault the rig cannot have.
    """
    rig = rig_for_scenario(rig, scenario)
    check_scenario_on_rig(scenario, rig)
    plant = WagonPlant(rig.plant)
    servo = ServoController(rig.servo)
    runner = ScenarioRunner(scenario, rig.servo.sample_period, use_truth=use_truth)
    for fault in runner.faults:
        plant.schedule_fault(fault.step, FaultKind(fault.fault), fault.inject)
    control = _control_step(rig, plant, servo, runner)
    send = ReferenceLine(rig.plant.output_delay_periods).send
    servo_records: list[ServoCycle] = []
    truth_records: list[PlantSample] = []
    # Bound methods in locals: the loop body runs some 10^4 times a simulated second.
    latch, advance = plant.latch, plant.update
    on_truth, on_servo = runner.on_truth_record, runner.on_servo_record
    started = time.perf_counter()
    step = 0
    truth = plant.truth()
    while not runner.finished and step < max_steps:
        if use_truth:
            on_truth(truth)
        _, ticks, signal_ok, ready, current, sensed = latch()
        cycle = control(step, ticks, signal_ok, ready, current, sensed)
        if keep_records:
            servo_records.append(cycle)
            truth_records.append(truth)
        for command in on_servo(cycle):
            response = servo.submit(command.request(), step)
            if not response.accepted:
                runner.on_command_rejected(command.move_id, response.message, int(response.reason))
        truth = advance(*send(cycle.current_command, cycle.amplifier_enable))
        step += 1
    loop_time = time.perf_counter() - started
    return SimulationRun(
        runner.result(), step, loop_time, rig.servo.sample_period, servo_records, truth_records
    )


def main(argv: list[str] | None = None) -> int:
    """``ros2 run tpsys_host simulate``: a scenario in-process, metrics table, JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rig', default=DEFAULT_RIG, help='rig name or parameters file')
    parser.add_argument('--scenario', default=DEFAULT_SCENARIO, help='scenario name or file')
    parser.add_argument('--results', help='write the results JSON here')
    args = parser.parse_args(argv)
    try:
        run = simulate(load_rig(rig_file(args.rig)), load_scenario(scenario_file(args.scenario)))
    except (ParameterError, ScenarioError, FileSyntaxError, FileNotFoundError) as err:
        print(f'error: {err}', file=sys.stderr)
        return 2
    print(format_table(run.result.moves))
    fault_line = servo_fault_line(run.result.servo_fault_step, run.period)
    if fault_line:
        print(fault_line)
    print(f'{run.steps} steps in {run.wall_time:.2f} s: {run.real_time_factor:.1f} x real time')
    for error in run.result.errors:
        print(f'error: {error}', file=sys.stderr)
    if args.results:
        with open(args.results, 'w', encoding='utf-8') as stream:
            json.dump(
                {
                    'mode': 'in-process',
                    'rig': args.rig,
                    **run.result.as_dict(),
                    'steps': run.steps,
                    'wall_time': run.wall_time,
                },
                stream,
                indent=2,
            )
    return 0 if run.result.ok else 1
