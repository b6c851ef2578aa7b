"""Tuning of the 'beyond' servo options on the as-built air rig, by the emulator (no rclpy).

    python -m tpsys_host.tuning [--evaluations 120] [--seed 1] [--period 210e-6]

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
"""

from __future__ import annotations

import argparse
import math
import random
import sys

from tpsys_host import beyond

#: Searched settings: name -> (low, high) on a log10 scale (the poles: of -p in Hz).
SPACE = {
    'kalman_force_noise': (-1.5, 1.0),
    'kalman_disturbance_noise': (-1.0, 1.5),
    'kalman_measurement_noise': (-7.2, -5.8),
    'pole_1': (1.5, 2.2),
    'pole_2': (1.4, 2.0),
    'pole_3': (1.0, 1.9),
}


def settings_of(point: dict[str, float], base: dict) -> dict:
    """The servo settings of a point in SPACE on top of base."""
    poles = sorted((-(10.0 ** point[f'pole_{i}']) for i in (1, 2, 3)))
    found = dict(base)
    for name in ('kalman_force_noise', 'kalman_disturbance_noise', 'kalman_measurement_noise'):
        found[name] = 10.0 ** point[name]
    found['controller_poles_hz'] = [round(p, 3) for p in poles]
    return found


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
    args = parser.parse_args(argv)
    base = beyond.settings(args.period)
    ripple_seed = beyond.steps('air', {}, 'nominal').ripple_a
    generator = random.Random(args.seed)
    point = {name: 0.5 * (low + high) for name, (low, high) in SPACE.items()}
    start = beyond.SETTINGS_SEARCHED.get(args.period)
    if start:
        point = dict(start)
    best = objective(settings_of(point, base), ripple_seed)
    print(f'start {best:.4f} {settings_of(point, base)}', flush=True)
    sigma = 0.15
    for evaluation in range(args.evaluations):
        candidate = {name: min(high, max(low, point[name] + sigma * (high - low)
                                         * generator.gauss(0.0, 1.0)))
                     for name, (low, high) in SPACE.items()}
        score = objective(settings_of(candidate, base), ripple_seed)
        if score < best:
            point, best = candidate, score
            sigma *= 1.5
            print(f'[{evaluation + 1}] {best:.4f} {settings_of(point, base)}', flush=True)
        else:
            sigma = max(0.01, sigma * 1.5 ** -0.25)
    print('best point:', {name: round(value, 4) for name, value in point.items()})
    print('best settings:', settings_of(point, base))
    return 0


if __name__ == '__main__':
    sys.exit(main())
