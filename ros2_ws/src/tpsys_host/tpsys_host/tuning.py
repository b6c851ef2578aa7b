"""Tuning of the 'beyond' servo options on the as-built air rig, by the emulator (no rclpy).

    python -m tpsys_host.tuning [--evaluations 120] [--seed 1] [--period 210e-6]
    python -m tpsys_host.tuning --standstill [--from-chosen] [--evaluations 60] [--seed 1]
        [--noise-seeds 1,2,3] [--workers 2]
    python -m tpsys_host.tuning --moving [--from-chosen] [--evaluations 40] [--seed 1]
        [--noise-seeds 1,2,3] [--workers 2]
    python -m tpsys_host.tuning --rig ball [--evaluations 80] [--seed 1]

Searches the Kalman filter's noise settings and the state feedback's poles with a
seeded (1+1) evolution strategy (step size adapted by the 1/5 rule) on log scales, and
prints the best settings as a servo parameter section.  Each candidate runs the six
steps of Table D.1 and a standstill hold in-process on the as-built air rig at the
nominal point and at the four robustness points (plant mass +-20 %, force constant
+-10 %, tpsys_host.beyond.CASES).

Objective (smaller is better), stated once: the worst over the five points of

    sum over the six steps of  relu(u/8 um - 1) + relu(o/8 um - 1) + relu(s/25 ms - 1)
                              (a step that never settles: 4)
  + 4 relu(ripple / ripple_seed - 1)

plus a tenth of their mean, with ripple the RMS of the commanded current's deviation
from its mean at standstill and ripple_seed the seed controller's at the nominal
point.  The settings are design inputs of real numerical designs (Kalman gain from the
Riccati equation, gains by pole placement); only those inputs are searched.

With --standstill it searches the standstill settings (standstill_poles_hz, the
standstill Kalman noise, standstill_blend_time; standstill_delay fixed at
tpsys_host.beyond.STANDSTILL_DELAY, so that the blend ends before the standstill
figures' window opens, 0.2 s after the reference ends) on top of
tpsys_host.beyond.CHOSEN's moving ones, SPACE_STANDSTILL.  Objective: the worst over
the five points and the plant's noise seeds --noise-seeds of the step term above, plus

    4 relu(ripple / ripple_seed - 1) + 4 relu(rms_6.2 / 0.2 um - 1)
  + 0.1 (ripple / ripple_seed + rms_6.2 / 0.2 um + s_max / 25 ms)   (margin)

with ripple / ripple_seed the worst over the noise seeds of the nominal point's ripple
over the seed controller's on the same noise, rms_6.2 the worst standstill RMS error
under Table 6.2's hand disturbance and s_max the longest settling time of all the steps:
the settings must hold on every noise realisation judged, not on average (settling to
+-1 um is the last passage of a noisy error).  The runs go to --workers processes.  The
chosen standstill settings (tpsys_host.beyond.CHOSEN, 2026-12-22) are
`--standstill --from-chosen --noise-seeds 1,2,3,4,5 --seed 11 --evaluations 40`
(objective 0.2718, 17 minutes) started from the best point of an earlier run of the
same (seed 7, with the means over the noise seeds in place of the worst: poles
[-31.1, -19.7, -12.3] Hz), itself from the settings before, which
`--noise-seeds 1 --seed 1 --evaluations 60` had found from beyond.STANDSTILL_START on the
rig's own noise alone (docs/beyond.md).

With --moving it searches the moving set (SPACE_MOVING: SPACE and how little the filter
trusts the accelerometer while moving) from tpsys_host.beyond.CHOSEN's, the standstill
set kept as chosen, with the --standstill objective on the same runs, from MOVING_START
(--from-chosen: from CHOSEN's).  The chosen moving set (2026-12-22) is `--moving
--noise-seeds 1,2,3,4,5 --seed 3 --evaluations 40` (objective 0.6292 at the start,
0.2398 after 10 evaluations and no better after; 16 minutes); its fastest pole is at the
space's bound (158 Hz).

With --rig ball it searches the moving set (SPACE, from beyond.ours('ball'), the
standstill set and the accelerometer's trust kept) on the as-built ball rig, where the
target is to be no worse than its seed controller on any figure.  Objective, at the
nominal point, against the seed's figures (primed):

    sum over the six steps of  relu((u - u')/0.5 um) + relu((o - o')/0.5 um)
                              + relu((s - s')/1 ms)   (a step that never settles: 20)
  + 4 relu(ripple / ripple' - 1) + 4 relu(rms_6.2 / rms_6.2' - 1)
"""

from __future__ import annotations

import argparse
import math
import random
import sys
from collections.abc import Callable
from concurrent.futures import Executor, ProcessPoolExecutor
from typing import Any

from tpsys_host import beyond
from ywagon_servo.config import ServoConfig

#: Searched settings: name -> (low, high) on a log10 scale (the poles: of -p in Hz).
SPACE = {
    'kalman_force_noise': (-1.5, 1.0),
    'kalman_disturbance_noise': (-1.0, 1.5),
    'kalman_measurement_noise': (-7.2, -5.8),
    'pole_1': (1.5, 2.2),
    'pole_2': (1.4, 2.0),
    'pole_3': (1.0, 1.9),
}

#: The --moving search: SPACE and the accelerometer's noise while moving (log10 m/s^2).
SPACE_MOVING = {**SPACE, 'kalman_acceleration_noise': (0.5, 1.5)}
#: Where --moving starts (without --from-chosen): the moving set of 2026-12-18 (by hand,
#: the ball rig's since) and the accelerometer's trust while moving of the morning of
#: 2026-12-22.
MOVING_START = {**beyond.BALL_MOVING, 'kalman_acceleration_noise': 10.0}

#: The standstill search: log10 of -pole (Hz), of the noise values, of the blend time (s).
SPACE_STANDSTILL = {
    'pole_1': (1.0, 1.7),
    'pole_2': (0.9, 1.6),
    'pole_3': (0.8, 1.5),
    'standstill_kalman_force_noise': (-0.7, 0.7),
    'standstill_kalman_disturbance_noise': (-0.7, 0.7),
    'standstill_kalman_measurement_noise': (-6.9, -6.2),
    'standstill_blend_time': (-1.5, -0.9),
}


def standstill_settings_of(point: dict[str, float], base: dict) -> dict:
    """The servo settings of a point in SPACE_STANDSTILL on top of base."""
    found = dict(base, standstill_delay=beyond.STANDSTILL_DELAY)
    found['standstill_poles_hz'] = [
        round(p, 3) for p in sorted((-(10.0 ** point[f'pole_{i}']) for i in (1, 2, 3)))
    ]
    for name in (
        'standstill_kalman_force_noise',
        'standstill_kalman_disturbance_noise',
        'standstill_kalman_measurement_noise',
        'standstill_blend_time',
    ):
        found[name] = float(f'{10.0 ** point[name]:.4g}')
    return found


def _steps_at(job: tuple[dict, str, int]) -> beyond.Steps | None:
    """The six steps of settings at a point and noise seed (None: the servo refuses)."""
    settings, case, noise_seed = job
    try:
        return beyond.steps('air', settings, case, noise_seed)
    except Exception:  # noqa: BLE001 -- a design the servo refuses scores worst
        return None


def _hand_at(job: tuple[dict, int]) -> float:
    """Table 6.2's RMS (um) of settings at a noise seed (NaN: the servo refuses)."""
    settings, noise_seed = job
    try:
        return beyond.hand_disturbance('air', settings, noise_seed)[0]
    except Exception:  # noqa: BLE001 -- a design the servo refuses scores worst
        return math.nan


def robust_objective(
    settings: dict,
    ripple_seed: dict[int, float],
    pool: Executor | None = None,
) -> float:
    """The --standstill and --moving objective (see the module docstring); ripple_seed:
    the seed controller's ripple (A) per noise seed, the seeds judged."""
    mapped = pool.map if pool is not None else map
    noise_seeds = tuple(ripple_seed)
    jobs = [(settings, case, seed) for case in beyond.CASES for seed in noise_seeds]
    found = list(mapped(_steps_at, jobs))
    if any(steps is None for steps in found):
        return 1e3
    steps_found = [steps for steps in found if steps is not None]
    terms = [penalty(steps.rows, 0.0, 1.0) for steps in steps_found]
    if max(terms) >= 100.0:
        return max(terms)
    ratios = [
        steps.ripple_a / ripple_seed[seed]
        for (_, case, seed), steps in zip(jobs, steps_found)
        if case == 'nominal'
    ]
    rms_values = list(mapped(_hand_at, [(settings, seed) for seed in noise_seeds]))
    settling = [row[2] for steps in steps_found for row in steps.rows]
    if any(math.isnan(value) for value in (*ratios, *rms_values, *settling)):
        return 100.0
    ratio_ripple, rms = max(ratios), max(rms_values)
    ratio_rms = rms / beyond.SPEC_6_2_UM
    return (
        max(terms)
        + 4.0 * max(0.0, ratio_ripple - 1.0)
        + 4.0 * max(0.0, ratio_rms - 1.0)
        + 0.1 * (ratio_ripple + ratio_rms + max(settling) / beyond.SPEC_MS)
    )


def ball_objective(settings: dict, seed: tuple[beyond.Steps, float]) -> float:
    """The --rig ball objective (see the module docstring)."""
    seed_steps, seed_rms = seed
    try:
        found = beyond.steps('ball', settings)
    except Exception:  # noqa: BLE001 -- a design the servo refuses scores worst
        return 1e3
    total = 0.0
    for (u, o, s), (u0, o0, s0) in zip(found.rows, seed_steps.rows):
        if any(math.isnan(v) for v in (u, o, found.ripple_a)):
            return 100.0
        total += max(0.0, (u - u0) / 0.5) + max(0.0, (o - o0) / 0.5)
        total += 20.0 if math.isnan(s) else max(0.0, s - s0)
    rms = beyond.hand_disturbance('ball', settings)[0]
    return (
        total
        + 4.0 * max(0.0, found.ripple_a / seed_steps.ripple_a - 1.0)
        + 4.0 * max(0.0, rms / seed_rms - 1.0)
    )


def settings_of(point: dict[str, float], base: dict) -> dict:
    """The servo settings of a point in SPACE or SPACE_MOVING on top of base."""
    poles = sorted((-(10.0 ** point[f'pole_{i}']) for i in (1, 2, 3)))
    found = dict(base)
    for name, value in point.items():
        if not name.startswith('pole_'):
            found[name] = float(f'{10.0**value:.4g}')
    found['controller_poles_hz'] = [round(p, 3) for p in poles]
    return found


def point_of(
    settings: dict, space: dict[str, tuple[float, float]], poles: str = 'controller_poles_hz'
) -> dict[str, float]:
    """The point of a space (SPACE, SPACE_MOVING; SPACE_STANDSTILL with poles
    'standstill_poles_hz') that settings_of() or standstill_settings_of() makes settings
    of (a value settings leave out: the servo's default).  Raises ValueError for a value
    that is not positive (e.g. the accelerometer's noise of settings that do not fuse
    it)."""
    ordered = sorted((-p for p in settings[poles]), reverse=True)
    point = {f'pole_{i}': math.log10(p) for i, p in enumerate(ordered, start=1)}
    for name in space:
        if not name.startswith('pole_'):
            value = settings.get(name, getattr(ServoConfig(), name))
            if value <= 0.0:
                raise ValueError(f'{name} is {value}: the search needs it positive')
            point[name] = math.log10(value)
    return point


def penalty(rows: list[tuple[float, float, float]], ripple: float, ripple_seed: float) -> float:
    """The objective's term of one point (see the module docstring)."""
    total = 0.0
    for undershoot, overshoot, settling in rows:
        if any(math.isnan(v) for v in (undershoot, overshoot)):
            return 100.0
        total += max(0.0, undershoot / beyond.SPEC_UM - 1.0)
        total += max(0.0, overshoot / beyond.SPEC_UM - 1.0)
        total += 4.0 if math.isnan(settling) else max(0.0, settling / beyond.SPEC_MS - 1.0)
    if math.isnan(ripple):
        return 100.0
    return total + 4.0 * max(0.0, ripple / ripple_seed - 1.0)


def objective(settings: dict, ripple_seed: float) -> float:
    """Worst plus a tenth of the mean penalty over the five points."""
    terms = []
    for case in beyond.CASES:
        try:
            steps = beyond.steps('air', settings, case)
        except Exception:  # noqa: BLE001 -- a design the servo refuses scores worst
            return 1e3
        terms.append(penalty(steps.rows, steps.ripple_a, ripple_seed))
        if terms[-1] >= 100.0:
            break
    return max(terms) + 0.1 * sum(terms) / len(terms)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--evaluations', type=int, default=120)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--period', type=float, default=beyond.BEYOND_PERIOD)
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument(
        '--standstill',
        action='store_true',
        help='search the standstill settings on top of the chosen ones',
    )
    mode.add_argument(
        '--moving',
        action='store_true',
        help='search the moving set, judged like --standstill (from MOVING_START)',
    )
    mode.add_argument(
        '--rig',
        choices=('ball',),
        help='ball: the moving set against the ball seed (docstring)',
    )
    parser.add_argument(
        '--noise-seeds',
        default='1,2,3',
        help='--standstill, --moving: the plant noise seeds every figure is judged on '
        '(the worst)',
    )
    parser.add_argument(
        '--from-chosen',
        action='store_true',
        help='--standstill, --moving: start from beyond.CHOSEN, not STANDSTILL_START / '
        'MOVING_START',
    )
    parser.add_argument(
        '--workers', type=int, default=2, help='--standstill, --moving: processes for the runs'
    )
    args = parser.parse_args(argv)
    ripple_seed: Any = None
    score_of: Callable[[dict, Any], float]
    start: dict | None
    pool: ProcessPoolExecutor | None = None
    if args.rig == 'ball':
        ripple_seed = (beyond.steps('ball', {}), beyond.hand_disturbance('ball', {})[0])
        base, space = {**beyond.ours('ball'), **beyond.settings(args.period)}, SPACE
        start = point_of(base, SPACE)
        make, score_of = settings_of, ball_objective
    elif args.standstill or args.moving:
        seeds = tuple(int(seed) for seed in args.noise_seeds.split(','))
        if 1 not in seeds:
            parser.error('--noise-seeds must hold 1, the rig\'s own noise')
        ripple_seed = {seed: beyond.steps('air', {}, 'nominal', seed).ripple_a for seed in seeds}
        base = beyond.chosen(args.period)
        if args.moving:
            space, make = SPACE_MOVING, settings_of
            start = point_of(base if args.from_chosen else {**base, **MOVING_START}, space)
        else:
            space, make = SPACE_STANDSTILL, standstill_settings_of
            start = (
                point_of(base, space, 'standstill_poles_hz')
                if args.from_chosen
                else beyond.STANDSTILL_START
            )
        pool = ProcessPoolExecutor(max_workers=args.workers)

        def score_of(settings: dict, ripple: Any) -> float:
            return robust_objective(settings, ripple, pool)
    else:
        ripple_seed = beyond.steps('air', {}, 'nominal').ripple_a
        base, space = beyond.settings(args.period), SPACE
        start, make, score_of = None, settings_of, objective  # (from the middle of SPACE)
    try:
        _search(args, space, start, lambda point: make(point, base), score_of, ripple_seed)
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
    return 0


def _search(
    args: argparse.Namespace,
    space: dict[str, tuple[float, float]],
    start: dict | None,
    make: Callable[[dict], dict],
    score_of: Callable[[dict, Any], float],
    ripple_seed: Any,
) -> None:
    """The (1+1) evolution strategy from start (None: the middle of space), printing
    each improvement and the best settings."""
    generator = random.Random(args.seed)
    point = (
        dict(start) if start else {name: 0.5 * (low + high) for name, (low, high) in space.items()}
    )
    best = score_of(make(point), ripple_seed)
    print(f'start {best:.4f} {make(point)}', flush=True)
    sigma = 0.15
    for evaluation in range(args.evaluations):
        candidate = {
            name: min(
                high, max(low, point[name] + sigma * (high - low) * generator.gauss(0.0, 1.0))
            )
            for name, (low, high) in space.items()
        }
        score = score_of(make(candidate), ripple_seed)
        if score < best:
            point, best = candidate, score
            sigma *= 1.5
            print(f'[{evaluation + 1}] {best:.4f} {make(point)}', flush=True)
        else:
            sigma = max(0.01, sigma * 1.5**-0.25)
    print('best point:', {name: round(value, 4) for name, value in point.items()})
    print('best settings:', make(point))


if __name__ == '__main__':
    sys.exit(main())
