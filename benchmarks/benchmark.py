"""Performance benchmarks of the emulator (not tests): measure, print, write a results file.

    scripts/benchmark.sh [--runs N] [--in-process-runs N] [--executors events single]
                         [--output FILE]

(a) real-time factor of the three-process sim-clock graph on the ~1 s benchmark_1s
    scenario (simulated time over the wall time between the host's first and last record),
    with the orchestrator's default CPU pinning of plant and servo and with --no-pin;
(b) the same scenario through the in-process cores, and (b)/(a), the middleware's cost;
(c) the servo control step's compute time (mean, p99, max in µs): inside the graph (the
    ServoState.compute_time of every cycle) and as a pure loop over ServoController.update;
(d) wall-clock runs of benchmark_wall (~12000 cycles), with the normal scheduler and with
    the orchestrator's --realtime (SCHED_FIFO for plant and servo): period jitter from
    the servo's sample stamps (p50, p99, max), late inputs and missed cycles from
    /diagnostics, and the plant's answer time (sample out to reference in, p50 and p99)
    with the share of answers that took half a period or more: the margin of this host
    (a host twice as slow would make those late);
(e) CPU time per node process per simulated second of the lockstep, from the kernel's
    accounting at exit: the difference between a long (benchmark_wall, ~5 s) and the
    short scenario, so that start-up (imports, discovery) drops out;
(f) the default scenario --wall-runs times on the wall clock with the normal scheduler
    (scripts/run.sh --clock wall): how many pass, the largest ratio of a move's metrics to
    the sim-clock run's (undershoot, overshoot, settling, RMS position error; each at
    least one count or one period in the denominator), and the fraction of periods run
    on a held reference (late) or missed by the servo;
(g) the host's own stalls, measured before the graph runs: a busy loop pinned to each CPU
    (both at once, nothing else of ours running) counts the gaps in its own progress
    longer than 0.5 and 2 ms -- the time the CPU was taken from a runnable process (by
    the hypervisor or the kernel).  A gap longer than two periods on the servo's CPU
    makes periods late whatever the loop does; the wall-clock figures depend on it;
(h) a host with less CPU, as a stand-in for a slower one of this kind: the default
    scenario on the wall clock (normal scheduler) with the whole graph confined to one
    CPU (--no-pin inside that CPU's affinity), then the same with a busy loop competing
    on that CPU: how many pass, the late and missed periods, the answer time.  Half the
    CPU, then a quarter, for the same loop: where the period can still be held.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from tpsys_host.rigs import load_rig, rig_file, scenario_file
from tpsys_host.scenario import load_scenario
from tpsys_host.simulation import simulate
from tpsys_host.timing import distribution_us
from ywagon_plant.period_schedule import ReferenceLine
from ywagon_plant.plant_model import WagonPlant
from ywagon_servo.servo_core import MoveRequest, ServoController

ROOT = Path(__file__).resolve().parent.parent
ORCHESTRATE = ROOT / 'ros2_ws' / 'install' / 'tpsys_host' / 'lib' / 'tpsys_host' / 'orchestrate'
RIG = 'air_y'


def machine() -> dict:
    """What the figures were measured on."""
    model = ''
    try:
        model = next(
            line.split(':', 1)[1].strip()
            for line in Path('/proc/cpuinfo').read_text().splitlines()
            if line.startswith('model name')
        )
    except (OSError, StopIteration):
        pass
    return {
        'cpu': model,
        'cores': os.cpu_count(),
        'python': platform.python_version(),
        'kernel': platform.release(),
        'date': time.strftime('%Y-%m-%d %H:%M:%S'),
    }


#: The busy loop of (g): gaps in its own progress, per CPU (argv: cpu, seconds).
_STALL_PROBE = """
import json, os, sys, time
os.sched_setaffinity(0, {int(sys.argv[1])})
clock, gaps = time.perf_counter, []
last = clock()
end = last + float(sys.argv[2])
while last < end:
    now = clock()
    if now - last > 1e-4:
        gaps.append(now - last)
    last = now
print(json.dumps(gaps))
"""


def host_stalls(seconds: float = 10.0) -> dict:
    """(g): per CPU, the gaps (> 0.5 ms, > 2 ms, per second), the longest (ms) and the
    share of the time lost in gaps over 0.1 ms, from a busy loop pinned to each CPU."""
    cpus = sorted(os.sched_getaffinity(0))
    probes = [
        subprocess.Popen(
            [sys.executable, '-c', _STALL_PROBE, str(cpu), str(seconds)],
            stdout=subprocess.PIPE,
            text=True,
        )
        for cpu in cpus
    ]
    found = {}
    for cpu, probe in zip(cpus, probes):
        output, _ = probe.communicate(timeout=seconds + 60)
        gaps = json.loads(output)
        found[f'cpu{cpu}'] = {
            'gaps_over_0.5ms_per_s': round(sum(g > 5e-4 for g in gaps) / seconds, 2),
            'gaps_over_2ms_per_s': round(sum(g > 2e-3 for g in gaps) / seconds, 2),
            'longest_ms': round(max(gaps, default=0.0) * 1e3, 2),
            'lost_percent': round(100.0 * sum(gaps) / seconds, 2),
        }
    return {'seconds': seconds, **found}


def orchestrate(
    scenario: str,
    clock: str,
    executor: str,
    workdir: Path,
    options: tuple[str, ...] = (),
    cpus: set[int] | None = None,
) -> dict:
    """One orchestrated run (options: more orchestrator arguments; cpus: the CPUs the
    orchestrator and all its nodes may run on, None for all); its summary."""
    results = workdir / f'{scenario}_{clock}_{executor}_{time.monotonic_ns()}.json'
    environment = dict(os.environ, YWAGON_EXECUTOR=executor)
    completed = subprocess.run(
        [
            str(ORCHESTRATE),
            '--rig',
            RIG,
            '--scenario',
            scenario,
            '--clock',
            clock,
            '--results',
            str(results),
            '--log-dir',
            str(results.with_suffix('')),
            *options,
        ],
        capture_output=True,
        text=True,
        env=environment,
        timeout=900,
        preexec_fn=None if cpus is None else lambda: os.sched_setaffinity(0, cpus),
    )
    if completed.returncode != 0:
        raise RuntimeError(
            f'{scenario} ({clock}, {executor}) failed:\n{completed.stdout}\n{completed.stderr}'
        )
    return json.loads(results.read_text())


def graph_lockstep(runs: int, executor: str, workdir: Path, options: tuple[str, ...] = ()) -> dict:
    """(a), (c) in the graph and (e): the sim-clock graph on benchmark_1s."""
    period = load_rig(rig_file(RIG)).servo.sample_period
    factors, compute, short_runs = [], [], []
    for _ in range(runs):
        summary = orchestrate('benchmark_1s', 'sim', executor, workdir, options)
        timing = summary['results']['timing']
        factors.append(timing['real_time_factor'])
        compute.append(timing['compute_time_us'])
        short_runs.append(summary)
    long_run = orchestrate('benchmark_wall', 'sim', executor, workdir, options)
    simulated = (
        long_run['results']['timing']['cycles']
        - statistics.median(s['results']['timing']['cycles'] for s in short_runs)
    ) * period
    cpu = {
        node: round(
            (seconds - statistics.median(s['cpu_time'][node] for s in short_runs)) / simulated, 3
        )
        for node, seconds in long_run['cpu_time'].items()
    }
    return {
        'executor': executor,
        'options': list(options),
        'runs': runs,
        'real_time_factor': {
            'median': statistics.median(factors),
            'min': min(factors),
            'max': max(factors),
        },
        'real_time_factor_long_run': long_run['results']['timing']['real_time_factor'],
        'servo_compute_time_us_median_run': sorted(compute, key=lambda c: c['p99'])[
            len(compute) // 2
        ],
        'e_cpu_seconds_per_simulated_second': cpu,
    }


def in_process(runs: int) -> dict:
    """(b): the same scenario through the cores in this process, after one warm-up run."""
    rig = load_rig(rig_file(RIG))
    scenario = load_scenario(scenario_file('benchmark_1s'))
    simulate(rig, scenario)
    factors = [simulate(rig, scenario).real_time_factor for _ in range(runs)]
    return {
        'runs': runs,
        'real_time_factor': {
            'median': statistics.median(factors),
            'min': min(factors),
            'max': max(factors),
        },
    }


def core_step_times(steps: int = 20000) -> dict:
    """(c) as a pure loop: ServoController.update and WagonPlant.update, per call."""
    rig = load_rig(rig_file(RIG))
    plant, servo = WagonPlant(rig.plant), ServoController(rig.servo)
    line = ReferenceLine(rig.plant.output_delay_periods)
    servo_times, plant_times = np.empty(steps), np.empty(steps)
    clock = time.perf_counter
    for step in range(steps):
        _, ticks, signal_ok, ready, current, acceleration = plant.latch()
        started = clock()
        cycle = servo.update(step, ticks, signal_ok, None, ready, current, step - 2, acceleration)
        middle = clock()
        plant.update(*line.send(cycle.current_command, cycle.amplifier_enable))
        servo_times[step], plant_times[step] = middle - started, clock() - middle
        if step == 0:  # a move once the servo runs: 0.3 m at 1 m/s and back
            for move_id, (start, by) in enumerate(((10, 0.3), (1500, -0.3)), 1):
                servo.submit(
                    MoveRequest(
                        move_id,
                        0,
                        rig.plant.initial_position + max(0.0, by),
                        start_step=start,
                        max_velocity=1.0,
                    )
                )
    return {
        'steps': steps,
        'servo_update_us': distribution_us(servo_times),
        'plant_update_us': distribution_us(plant_times),
    }


def wall_clock(executor: str, workdir: Path, options: tuple[str, ...] = ()) -> dict:
    """(d): benchmark_wall in real time (options: e.g. --realtime)."""
    summary = orchestrate('benchmark_wall', 'wall', executor, workdir, options)
    results = summary['results']
    timing = results['timing']
    diagnostics = results.get('diagnostics', {})
    servo = diagnostics.get('ywagon servo: control loop', {})
    plant = diagnostics.get('ywagon plant: loop', {})
    cycles = timing['cycles']

    def count(report: dict, key: str) -> int:
        return int(report.get(key, 0))

    steps = results['last_step'] - results['first_step'] + 1
    return {
        'executor': executor,
        'options': list(options),
        'cycles': cycles,
        'period_error_us': timing.get('period_error_us'),
        'servo_compute_time_us': timing['compute_time_us'],
        'servo_late_samples': count(servo, 'late_inputs'),
        'servo_missed_cycles': count(servo, 'missed_cycles'),
        'plant_late_references': count(plant, 'late_inputs'),
        'plant_missed_cycles': count(plant, 'missed_cycles'),
        'plant_overrun_percent': round(
            100.0 * count(plant, 'missed_cycles') / count(plant, 'cycles'), 3
        ),
        'late_reference_percent': round(
            100.0 * count(plant, 'late_inputs') / count(plant, 'cycles'), 3
        ),
        'scenario_late_percent': round(100.0 * results['late_periods'] / steps, 3),
        'scenario_missed_percent': round(100.0 * results['missed_periods'] / steps, 3),
        'answer_time_us': {
            quantile: float(plant[f'answer_time_{quantile}_us'])
            for quantile in ('p50', 'p99')
            if f'answer_time_{quantile}_us' in plant
        },
        'answers_over_half_period_percent': round(
            100.0 * count(plant, 'answers_over_half_period') / count(plant, 'cycles'), 3
        ),
    }


#: The competing load of (h): a busy loop on one CPU until it is stopped (argv: cpu).
_BUSY_LOOP = """
import os, sys
os.sched_setaffinity(0, {int(sys.argv[1])})
while True:
    pass
"""


def default_wall_runs(
    runs: int, workdir: Path, options: tuple[str, ...] = (), cpus: set[int] | None = None
) -> tuple[list[dict], list[str]]:
    """The default scenario on the wall clock, runs times: the results of the runs that
    passed and the last line of each failure."""
    passed, failures = [], []
    for _ in range(runs):
        try:
            passed.append(
                orchestrate('default', 'wall', 'events', workdir, options, cpus)['results']
            )
        except RuntimeError as err:
            failures.append(str(err).splitlines()[-1])
    return passed, failures


def percent_of_periods(results: dict, key: str) -> float:
    """results[key] (a count of periods) in percent of the run's periods."""
    return 100.0 * results[key] / (results['last_step'] - results['first_step'] + 1)


def spread(values: list[float]) -> dict | None:
    """Median and maximum, rounded; None for no values."""
    if not values:
        return None
    return {'median': round(statistics.median(values), 2), 'max': round(max(values), 2)}


def constrained_host(runs: int, workdir: Path) -> dict:
    """(h): the default scenario on the wall clock, the graph on one CPU; alone there,
    then with a busy loop competing on it."""
    cpu = max(os.sched_getaffinity(0))
    found = {}
    for variant in ('one_cpu', 'one_cpu_with_busy_loop'):
        busy = None
        if variant == 'one_cpu_with_busy_loop':
            busy = subprocess.Popen([sys.executable, '-c', _BUSY_LOOP, str(cpu)])
        try:
            passed, failures = default_wall_runs(runs, workdir, ('--no-pin',), {cpu})
        finally:
            if busy is not None:
                busy.kill()
                busy.wait()
        plant = [r.get('diagnostics', {}).get('ywagon plant: loop', {}) for r in passed]
        found[variant] = {
            'runs': runs,
            'passed': len(passed),
            'failures': failures,
            'late_percent': spread([percent_of_periods(r, 'late_periods') for r in passed]),
            'missed_percent': spread([percent_of_periods(r, 'missed_periods') for r in passed]),
            **{
                f'answer_time_{q}_us': spread(
                    [float(d[f'answer_time_{q}_us']) for d in plant if f'answer_time_{q}_us' in d]
                )
                for q in ('p50', 'p99')
            },
        }
    return {'cpu': cpu, **found}


def wall_runs(runs: int, workdir: Path) -> dict:
    """(f): the default scenario on the wall clock, normal scheduler, runs times.

    Each move's metrics against the sim-clock run's, as a ratio with a floor of one
    encoder count (undershoot, overshoot, RMS error) or one period (settling time) under
    the sim value (a move that never settled: an infinite ratio); per metric the largest
    ratio, the run and move it came from, and the share of the runs' moves within 2x.
    """
    rig = load_rig(rig_file(RIG))
    count, period = rig.plant.encoder_resolution, rig.servo.sample_period
    floors = {
        'undershoot': count,
        'overshoot': count,
        'settling_time': period,
        'position_error_rms': count,
    }
    sim = orchestrate('default', 'sim', 'events', workdir)['results']['moves']
    passed, failures = default_wall_runs(runs, workdir)
    ratios: dict[str, list[tuple[float, int, int, float, float]]] = {k: [] for k in floors}
    for run, results in enumerate(passed):
        for wall, reference in zip(results['moves'], sim):
            for key, floor in floors.items():

                def value(metrics: dict, name: str = key) -> float:
                    if name == 'position_error_rms':
                        return metrics['position_error']['rms'] or 0.0
                    if name == 'settling_time' and not metrics['settled']:
                        return math.inf  # never back in the window for good: no ratio holds
                    return metrics[name] or 0.0

                ratios[key].append(
                    (
                        value(wall) / max(value(reference), floor),
                        run,
                        wall['move_id'],
                        value(wall),
                        value(reference),
                    )
                )
    metrics = {}
    for key, found in ratios.items():
        if found:
            worst = max(found)
            metrics[key] = {
                'largest_ratio': round(worst[0], 2)
                if math.isfinite(worst[0])
                else 'never settled',
                'run': worst[1],
                'move': worst[2],
                'wall': worst[3] if math.isfinite(worst[3]) else None,
                'sim': worst[4],
                'within_2x_percent': round(
                    100.0 * sum(r[0] <= 2.0 for r in found) / len(found), 1
                ),
            }
    return {
        'runs': runs,
        'passed': len(passed),
        'failures': failures,
        'metrics_to_sim': metrics,
        'late_percent': spread([percent_of_periods(r, 'late_periods') for r in passed]),
        'missed_percent': spread([percent_of_periods(r, 'missed_periods') for r in passed]),
    }


def main(argv: list[str] | None = None) -> int:
    """Run the benchmarks, print the figures, write the results file."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=3, help='repetitions of (a)')
    parser.add_argument(
        '--in-process-runs', type=int, default=9, help='repetitions of (b) (~0.06 s each)'
    )
    parser.add_argument(
        '--executors',
        nargs='+',
        default=['events'],
        choices=['events', 'single'],
        help='executors to measure (a) with',
    )
    parser.add_argument(
        '--wall-runs',
        type=int,
        default=20,
        help='repetitions of (f), the default scenario on the wall clock',
    )
    parser.add_argument(
        '--constrained-runs',
        type=int,
        default=5,
        help='repetitions of each variant of (h), the graph on one CPU',
    )
    parser.add_argument(
        '--output', type=Path, default=ROOT / 'benchmarks' / 'results' / 'latest.json'
    )
    args = parser.parse_args(argv)
    report: dict[str, Any] = {'machine': machine(), 'g_host_stalls': host_stalls()}
    with tempfile.TemporaryDirectory(prefix='ywagon-bench-') as work:
        workdir = Path(work)
        report['b_in_process'] = in_process(args.in_process_runs)
        report['c_core_step_times'] = core_step_times()
        report['a_graph_lockstep'] = [
            graph_lockstep(args.runs, e, workdir) for e in args.executors
        ]
        report['a_graph_lockstep'].append(
            graph_lockstep(args.runs, args.executors[0], workdir, ('--no-pin',))
        )
        first = report['a_graph_lockstep'][0]['real_time_factor']['median']
        report['b_over_a'] = round(report['b_in_process']['real_time_factor']['median'] / first, 2)
        report['d_wall_clock'] = {}
        for variant, options in (('normal_scheduler', ()), ('realtime', ('--realtime',))):
            try:
                report['d_wall_clock'][variant] = wall_clock(args.executors[0], workdir, options)
            except RuntimeError as err:
                report['d_wall_clock'][variant] = {
                    'error': str(err).splitlines()[0],
                    'detail': str(err).splitlines()[-1],
                }
        report['f_wall_clock_default_scenario'] = wall_runs(args.wall_runs, workdir)
        report['h_constrained_host'] = constrained_host(args.constrained_runs, workdir)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(report, indent=2) + '\n')
    print(json.dumps(report, indent=2))
    print(f'written to {args.output}', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
