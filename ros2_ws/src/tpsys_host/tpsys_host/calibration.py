"""The thesis's rigs as built: their unknowns, bounds and reasons, and the fit (no rclpy).

The ideal rigs (air_y, ball_y) carry the physics as the thesis specifies it; the servo
there knows the plant exactly.  The rigs the thesis measured on were not so: Sec. 4.1,
5.5, 6 and 8.1 name the error sources.  Each is an unknown here, with a bound from the
thesis or from the hardware, applied to the plant only -- the servo keeps the seed's
settings, nothing on its side is fitted -- and hardware both rigs share (motor,
amplifier, encoder, CMOT) takes one value for both.

``ros2 run tpsys_host fit`` searches the unknowns within their bounds so that Table D.1
(both rigs) and Tables 5.1-5.4 (air rig) come out as measured, and writes the values
into the as-built overlays rigs/air_y_as_built.yaml and rigs/ball_y_as_built.yaml.  The
other figures of the report (Tables 6.1, 6.2, Fig. 5.6, Figs. 5.2-5.4, the half sample
period) are not fitted: they check the calibration.
"""

from __future__ import annotations

import argparse
import functools
import math
import random
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from tpsys_host import experiments as ex
from tpsys_host.comparison import table_d1, tables_5
from tpsys_host.rigs import Rig, load_rig, rig_file
from tpsys_host.thesis import band
from ywagon_common.parameters import build_config

#: The ideal rig each as-built rig overlays.
IDEAL_RIGS = {'air': 'air_y', 'ball': 'ball_y'}
#: The as-built overlays.
AS_BUILT_RIGS = {'air': 'air_y_as_built', 'ball': 'ball_y_as_built'}
#: Table D.1's experiments.
STEPS = ('steps_air', 'steps_ball')
#: The experiments the fit runs (Table D.1 and Tables 5.1-5.4).
FITTED = (
    *STEPS,
    'tables5_benchmark',
    'tables5_cogging_ff',
    'tables5_dual_observer',
    'tables5_integral_observer',
)


@dataclass(frozen=True)
class Unknown:
    """A physical quantity of a rig the thesis does not give, searched within a bound."""

    name: str
    rigs: tuple[str, ...]
    low: float
    high: float
    unit: str
    reason: str
    log_scale: bool = False
    integer: bool = False

    def value_at(self, fraction: float) -> float:
        """The value at a fraction (0..1) of the bound (on a log scale if log_scale,
        rounded to a whole number if integer)."""
        fraction = min(1.0, max(0.0, fraction))
        if self.log_scale:
            return self.low * (self.high / self.low) ** fraction
        value = self.low + (self.high - self.low) * fraction
        return float(round(value)) if self.integer else value

    def fraction_of(self, value: float) -> float:
        """The inverse of value_at."""
        if self.log_scale:
            return math.log(value / self.low) / math.log(self.high / self.low)
        return (value - self.low) / (self.high - self.low)


UNKNOWNS = (
    Unknown(
        'motor_force_factor',
        ('air', 'ball'),
        0.90,
        1.10,
        '1',
        "the motor's true force constant over the data sheet's 38.3 N/A, which the "
        'servo uses: Table 2.1 states every figure to +-10 %.  The friction and cogging '
        'the thesis identified from the current times 38.3 N/A (Sec. 4.3.1, 4.3.2, '
        '4.4) are in truth this much larger (with the flying-height factor on the air '
        'rig, where they were measured with the motor raised), so their current stays '
        'as measured',
    ),
    Unknown(
        'flying_height_force_factor',
        ('air',),
        0.60,
        1.00,
        '1',
        'the air rig only: its motor was mounted at a flying height above the '
        'recommended to cut the magnetic attraction the pads carry (Sec. 4.1, 8.1: '
        '"this made it harder to estimate the motor force constant"); the force '
        'constant falls with the field across the gap and the attraction with its '
        'square.  0.6 is an attraction cut to 36 %',
    ),
    Unknown(
        'cmot_delay_periods',
        ('air', 'ball'),
        1.0,
        4.0,
        'periods',
        "whole sample periods from the encoder sample to the period its current drives; "
        'the servo assumes 1 (its DAC written at the next interrupt).  The CMOT reads '
        'the counter, sends and receives over its buses and computes in its interrupts, '
        'so the true count may be larger: Sec. 5.6.4 suspects "the delay from '
        'calculating cogging force to outputting it", and Sec. 8.2 saw the overshoot '
        'fall to a third with half the sample period, which a delay counted in periods '
        'does and a delay in seconds does not.  Up to 4 (1.7 ms)',
        integer=True,
    ),
    Unknown(
        'amplifier_delay',
        ('air', 'ball'),
        0.0,
        0.5e-3,
        's',
        "delay of the new current after the CMOT's DAC has written it, in seconds: the "
        "amplifier's sampling of the +-10 V line, its input filter and PWM; up to "
        '0.5 ms, a slow digital drive',
    ),
    Unknown(
        'current_loop_bandwidth',
        ('air', 'ball'),
        300.0,
        5000.0,
        'Hz',
        "bandwidth of the amplifier's current loop (not given; the winding's own "
        'corner is 21 Hz, digital servo amplifiers close the loop at 0.3-5 kHz)',
        log_scale=True,
    ),
    Unknown(
        'current_noise',
        ('air', 'ball'),
        0.0,
        0.1,
        'A',
        "RMS of the amplifier's current noise per sample period (its current sensing "
        'and PWM; the motor was heard at standstill, Sec. 7)',
    ),
    Unknown(
        'encoder_noise',
        ('air', 'ball'),
        0.02e-6,
        0.3e-6,
        'm',
        "RMS of the read head's jitter against the scale before the 0.5 um counter "
        '(interpolation and vibration; up to 0.6 count).  Never none: an interpolating '
        "read head's own jitter is typically of the order of 0.01 um (not given by the "
        'thesis) and the air wagon floats (Sec. 8.1), so at least 0.02 um (a fit over '
        'noise realisations with the bound at 0 had taken it to 0)',
    ),
    Unknown(
        'bearing_mount_stiffness',
        ('air',),
        2.0e4,
        5.0e6,
        'N/m',
        'the air wagon was not stiff sideways, for its body and the pads\' mounting, '
        'and could be moved by millimetres (Sec. 8.1): lateral stiffness per pad '
        'mounting; 2e4 is 1.25 mm of the wagon under 100 N, 5e6 a stiff mounting.  It '
        'sets the yaw mode that turns the read head (Eq. 4.4, 4.8)',
        log_scale=True,
    ),
    Unknown(
        'bearing_mount_damping_ratio',
        ('air',),
        0.01,
        0.3,
        '1',
        'damping of that mode: a bolted steel frame 0.01-0.05, joints that slip up to 0.3',
        log_scale=True,
    ),
    Unknown(
        'motor_force_offset',
        ('air',),
        -0.05,
        0.05,
        'm',
        "lateral offset of the motor's force from the centre of mass, which turns the "
        'wagon (Eq. 4.4): the 20 kg of plates on one bolt and the raised motor put it '
        'within a few centimetres',
    ),
    Unknown(
        'friction_stribeck_velocity',
        ('ball',),
        1.0e-5,
        1.0e-2,
        'm/s',
        "speed scale of the ball guides' fall from breakaway to Coulomb friction: the "
        'thesis measured the Stribeck region at 0.01-0.09 mm/s (Sec. 4.3.1); up to '
        '10 mm/s',
        log_scale=True,
    ),
    Unknown(
        'friction_presliding_distance',
        ('ball',),
        0.5e-6,
        20e-6,
        'm',
        "the ball guides' elastic displacement before they roll (presliding): a stuck "
        'wagon is not rigid at the micrometre scale; rolling guides presslide some '
        'micrometres',
        log_scale=True,
    ),
    Unknown(
        'friction_breakaway',
        ('ball',),
        30.0,
        45.0,
        'N',
        'the ball rig\'s breakaway force: "approximately 40 N", varying along the axis '
        'with the 10 N cogging it was measured with (Sec. 4.3.1)',
    ),
)
BY_NAME = {unknown.name: unknown for unknown in UNKNOWNS}
#: The noise realisations (the plant's noise_seed) the fit judges Table D.1 on at the
#: values, by its mean loss, the rigs' own (1) first.  With noise and a 0.5 um counter
#: the closed loop is chaotic, so one realisation's cells are one sample of the rig's.
NOISE_SEEDS = (1, 2, 3, 4)
#: The fit's robustness term: Table D.1 at this many joint draws within +-ROBUST_SPREAD,
#: each on a noise realisation of its own.
ROBUST_DRAWS = 4
ROBUST_SPREAD = 0.05
#: The seed of those draws (the report's own draws use other seeds: they stay a check).
ROBUST_SEED = 1000


def unknowns_of(rig: str) -> tuple[Unknown, ...]:
    """The unknowns of the air ('air') or ball ('ball') rig."""
    return tuple(u for u in UNKNOWNS if rig in u.rigs)


def plant_values(values: dict[str, float], rig: str, ideal: Any) -> dict[str, Any]:
    """The as-built plant parameters of a rig for the unknowns' values (those of the
    rig's unknowns that values holds; the ideal PlantConfig gives the rest)."""
    mine = {name: value for name, value in values.items() if rig in BY_NAME[name].rigs}
    out: dict[str, Any] = {}
    gap = mine.get('flying_height_force_factor', 1.0)
    motor = mine.get('motor_force_factor', 1.0)
    force = motor * gap
    if force != 1.0:
        out['force_constant'] = ideal.force_constant * force
        out['peak_force'] = ideal.peak_force * force
        # identified as current x 38.3 N/A on the rig as it was (the air motor raised):
        # the true forces are the true constant's share of the identified ones
        for name in (
            'friction_coulomb_positive',
            'friction_coulomb_negative',
            'friction_viscous_positive',
            'friction_viscous_negative',
        ):
            out[name] = getattr(ideal, name) * force
        out['cogging_amplitudes'] = [a * force for a in ideal.cogging_amplitudes]
    if gap != 1.0:
        out['magnetic_attraction'] = ideal.magnetic_attraction * gap * gap
    if 'cmot_delay_periods' in mine:
        out['output_delay_periods'] = round(mine['cmot_delay_periods'])
    if mine.get('amplifier_delay', 0.0) > 0.0:
        out['output_delay'] = mine['amplifier_delay']
    if 'current_loop_bandwidth' in mine:
        out['current_loop'] = 'first_order'
        out['current_loop_bandwidth'] = mine['current_loop_bandwidth']
    for name in (
        'current_noise',
        'encoder_noise',
        'bearing_mount_stiffness',
        'bearing_mount_damping_ratio',
        'motor_force_offset',
        'friction_stribeck_velocity',
        'friction_presliding_distance',
        'friction_breakaway',
    ):
        if name in mine:
            out[name] = mine[name]
    return out


def as_built_rig(
    ideal: Rig, rig: str, values: dict[str, float], noise_seed: int | None = None
) -> Rig:
    """The ideal rig with the as-built plant for the unknowns' values (noise_seed: another
    realisation of its current and encoder noise; None: the rig's own)."""
    changes = plant_values(values, rig, ideal.plant)
    if noise_seed is not None:
        changes['noise_seed'] = noise_seed
    plant = build_config(type(ideal.plant), {**asdict(ideal.plant), **changes})
    return replace(ideal, plant=plant)


def ideal_rigs() -> dict[str, Rig]:
    """The installed ideal rigs, by 'air' and 'ball'."""
    return {rig: load_rig(rig_file(name)) for rig, name in IDEAL_RIGS.items()}


def run_experiments(
    rigs: dict[str, Rig], names: tuple[str, ...] | None = None
) -> dict[str, ex.Outcome]:
    """The report's experiments (or those named) in-process on rigs by 'air' and 'ball'."""
    outcomes = {}
    for experiment in ex.experiments({'air': 'air', 'ball': 'ball'}):
        if names is None or experiment.name in names:
            outcomes[experiment.name] = ex.run_in_process(experiment, rigs[experiment.rig])
    return outcomes


def cell_loss(seed: float, emulator: float, kind: str) -> float:
    """A cell's share of the fit's objective: log(1 + r^2) of the residual r in band
    half-widths (a cell far out counts for little more than one just out); a move that
    never settled counts as 3 half-widths out."""
    if math.isnan(emulator):
        return math.log(10.0)
    residual = (emulator - seed) / band(seed, kind)
    return math.log1p(residual * residual)


def _d1_loss(outcomes: dict[str, ex.Outcome]) -> float:
    cells = table_d1(outcomes)
    return sum(
        cell_loss(c.seed, c.emulator, 'D.1 ms' if c.metric == 'settling_ms' else 'D.1 um')
        for c in cells
    ) / len(cells)


def _as_built(
    values: dict[str, float], ideal: dict[str, Rig], noise_seed: int | None = None
) -> dict[str, Rig]:
    return {rig: as_built_rig(ideal[rig], rig, values, noise_seed) for rig in ideal}


def steps_outcomes(
    values: dict[str, float], ideal: dict[str, Rig], noise_seed: int | None = None
) -> dict[str, ex.Outcome]:
    """Table D.1's runs on both as-built rigs for the unknowns' values (noise_seed: another
    realisation of their noise; None: the rigs' own)."""
    return run_experiments(_as_built(values, ideal, noise_seed), STEPS)


def _steps_loss(values: dict[str, float], ideal: dict[str, Rig], noise_seed: int) -> float:
    """Table D.1's mean cell loss for the values on one noise realisation."""
    return _d1_loss(steps_outcomes(values, ideal, noise_seed))


def clipped(name: str, value: float) -> float:
    """A value of an unknown held within its bound."""
    return min(BY_NAME[name].high, max(BY_NAME[name].low, value))


def perturbed(
    values: dict[str, float], generator: random.Random, spread: float
) -> dict[str, float]:
    """The values each scaled by a uniform draw within 1 +- spread, held within their
    bounds (the plant rounds an integer unknown back to its count)."""
    return {
        name: clipped(name, value * (1.0 + generator.uniform(-spread, spread)))
        for name, value in values.items()
    }


def draw_noise_seed(draw: int, noise_seeds: tuple[int, ...]) -> int:
    """The noise realisation the fit's robustness draw `draw` (from 0) runs on: the one
    realisation judged, or, with several, one after them per draw."""
    return noise_seeds[0] if len(noise_seeds) == 1 else max(noise_seeds) + 1 + draw


def objective(
    values: dict[str, float],
    ideal: dict[str, Rig] | None = None,
    draws: int = ROBUST_DRAWS,
    noise_seeds: tuple[int, ...] = NOISE_SEEDS,
) -> float:
    """The fit's objective for the unknowns' values: half the mean cell loss of Table D.1
    (its mean over noise_seeds) and Tables 5.1-5.4 at the values (each table weighted
    alike), half the mean Table D.1 loss at `draws` seeded joint draws within +-5 %
    (draw_noise_seed's realisations): a fit that holds only at one point, or on one
    realisation, is no model of a rig."""
    ideal = ideal or ideal_rigs()
    outcomes = run_experiments(_as_built(values, ideal), FITTED[len(STEPS) :])
    t5 = [cell_loss(c.seed, c.emulator, '5.x um') for c in tables_5(outcomes)]
    d1 = [_steps_loss(values, ideal, seed) for seed in noise_seeds]
    nominal = 0.5 * (sum(d1) / len(d1) + sum(t5) / len(t5))
    generator = random.Random(ROBUST_SEED)
    spread = [
        _steps_loss(
            perturbed(values, generator, ROBUST_SPREAD), ideal, draw_noise_seed(i, noise_seeds)
        )
        for i in range(draws)
    ]
    return 0.5 * nominal + 0.5 * sum(spread) / len(spread) if spread else nominal


def _values_at(fractions: tuple[float, ...]) -> dict[str, float]:
    """The unknowns' values at fractions of their bounds, as the overlays write them (six
    significant digits: a run is chaotic in the last digits, so the fit judges exactly
    what it writes)."""
    return {u.name: float(_number(u.value_at(f))) for u, f in zip(UNKNOWNS, fractions)}


def _evaluate(
    fractions: tuple[float, ...],
    draws: int = ROBUST_DRAWS,
    noise_seeds: tuple[int, ...] = NOISE_SEEDS,
) -> float:
    values = _values_at(fractions)
    try:
        return objective(values, draws=draws, noise_seeds=noise_seeds)
    except Exception:  # a value the plant or servo refuses: as bad as can be
        return math.inf


def fit(
    start: dict[str, float],
    generations: int,
    population: int,
    seed: int,
    workers: int,
    draws: int = ROBUST_DRAWS,
    noise_seeds: tuple[int, ...] = NOISE_SEEDS,
) -> tuple[dict[str, float], float]:
    """A seeded (1+lambda) evolution strategy in the unknowns' bounds (as fractions):
    each candidate moves a random third of the unknowns from the best point so far by a
    Gaussian step; the step grows by 1.3 when a generation improves and shrinks by 0.85
    when none does.  Returns the best values and their objective."""
    generator = random.Random(seed)
    best = tuple(u.fraction_of(start[u.name]) for u in UNKNOWNS)
    moved = max(1, len(UNKNOWNS) // 3)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        evaluate = functools.partial(_evaluate, draws=draws, noise_seeds=noise_seeds)
        best_loss, step = evaluate(best), 0.15
        for generation in range(generations):
            candidates = []
            for _ in range(population):
                chosen = set(generator.sample(range(len(UNKNOWNS)), moved))
                candidates.append(
                    tuple(
                        min(1.0, max(0.0, f + generator.gauss(0.0, step))) if i in chosen else f
                        for i, f in enumerate(best)
                    )
                )
            losses = list(pool.map(evaluate, candidates))
            index = min(range(population), key=losses.__getitem__)
            if losses[index] < best_loss:
                best, best_loss = candidates[index], losses[index]
                step = min(0.3, step * 1.3)
            else:
                step = max(0.01, step * 0.85)
            print(
                f'generation {generation + 1}/{generations}: objective {best_loss:.4f}, '
                f'step {step:.3f}',
                flush=True,
            )
    return _values_at(best), best_loss


def _number(value: float, digits: int | None = 6) -> str:
    """A value as a YAML float (PyYAML reads '1e+06' as text): to six significant
    digits, or exactly (digits None: repr)."""
    text = repr(float(value)) if digits is None else f'{value:.{digits}g}'
    mantissa, _, exponent = text.partition('e')
    if '.' not in mantissa and exponent:
        text = f'{mantissa}.0e{exponent}'
    elif '.' not in mantissa and 'n' not in mantissa:
        text = f'{mantissa}.0'
    return text


def overlay_text(
    rig: str,
    values: dict[str, float],
    loss: float,
    noise_seeds: tuple[int, ...] = NOISE_SEEDS,
    draws: int = ROBUST_DRAWS,
) -> str:
    """The as-built overlay file of a rig for the unknowns' values, with the fit's
    objective and the settings it was judged with."""
    ideal = ideal_rigs()[rig]
    parameters = plant_values(values, rig, ideal.plant)
    lines = [
        f'# {rig.capitalize()}-bearing Y rig as the thesis measured it: an overlay on '
        f'{IDEAL_RIGS[rig]}.yaml (the nodes read',
        f'# both, in this order: --params-file {IDEAL_RIGS[rig]}.yaml --params-file '
        f'{AS_BUILT_RIGS[rig]}.yaml).',
        '# Written by `ros2 run tpsys_host fit` (scripts/fit.sh); objective '
        f'{loss:.4f} (--noise-seeds {",".join(str(seed) for seed in noise_seeds)} '
        f'--robust-draws {draws}).',
        f"# The servo keeps {IDEAL_RIGS[rig]}.yaml's"
        ' settings: only the plant, the truth, differs.  Each unknown, its bound and '
        'why: docs/calibration.md.',
        '#',
    ]
    for unknown in unknowns_of(rig):
        lines.append(
            f'#   {unknown.name} = {_number(values[unknown.name])} {unknown.unit} '
            f'(bound {_number(unknown.low)} .. {_number(unknown.high)})'
        )
    lines += ['/**/plant:', '  ros__parameters:']
    for name, value in parameters.items():
        # exactly: the fit judged these numbers, and a run is chaotic in the last digits
        if isinstance(value, list):
            text = '[' + ', '.join(_number(v, None) for v in value) + ']'
        elif isinstance(value, (str, int)):
            text = str(value)
        else:
            text = _number(value, None)
        lines.append(f'    {name}: {text}')
    return '\n'.join(lines) + '\n'


def values_of_overlays(directory: Path) -> dict[str, float] | None:
    """The unknowns' values written in the overlays of a directory (None if missing)."""
    values: dict[str, float] = {}
    for rig, name in AS_BUILT_RIGS.items():
        path = directory / f'{name}.yaml'
        if not path.is_file():
            return None
        for line in path.read_text(encoding='utf-8').splitlines():
            parts = line.split()
            if len(parts) >= 4 and parts[0] == '#' and parts[2] == '=' and parts[1] in BY_NAME:
                values[parts[1]] = float(parts[3])
    return values if set(values) == set(BY_NAME) else None


def _noise_seeds(text: str) -> tuple[int, ...]:
    """--noise-seeds: distinct plant noise seeds, comma-separated."""
    try:
        seeds = tuple(int(seed) for seed in text.split(','))
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r}: not comma-separated integers') from None
    if len(set(seeds)) != len(seeds) or min(seeds) < 0:
        raise argparse.ArgumentTypeError(f'{text!r}: the seeds must be distinct and >= 0')
    return seeds


def main(argv: list[str] | None = None) -> int:
    """``ros2 run tpsys_host fit``: search the unknowns, write the as-built overlays."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        '--output-dir',
        type=Path,
        required=True,
        help='where to write air_y_as_built.yaml and ball_y_as_built.yaml '
        '(the source tree: ros2_ws/src/tpsys_host/rigs)',
    )
    parser.add_argument('--generations', type=int, default=40)
    parser.add_argument('--population', type=int, default=8)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument(
        '--robust-draws',
        type=int,
        default=ROBUST_DRAWS,
        help='joint +-5 %% draws in the objective (0: the values alone)',
    )
    parser.add_argument(
        '--noise-seeds',
        type=_noise_seeds,
        default=NOISE_SEEDS,
        help='noise realisations Table D.1 is judged on at the values, comma-separated '
        '(default: 1,2,3,4; 1 is the rigs\' own)',
    )
    parser.add_argument(
        '--from-scratch',
        action='store_true',
        help='start from the middle of the bounds, not from the overlays',
    )
    args = parser.parse_args(argv)
    start = None if args.from_scratch else values_of_overlays(args.output_dir)
    if start is None:
        start = {u.name: u.value_at(0.5) for u in UNKNOWNS}
    started = time.monotonic()
    values, loss = fit(
        start,
        args.generations,
        args.population,
        args.seed,
        args.workers,
        args.robust_draws,
        args.noise_seeds,
    )
    for unknown in UNKNOWNS:
        print(f'{unknown.name:32s} {_number(values[unknown.name]):>12s} {unknown.unit}')
    print(f'objective {loss:.4f} in {time.monotonic() - started:.0f} s')
    if not math.isfinite(loss):
        print('no candidate ran (every one refused): the overlays are left as they were')
        return 1
    for rig, name in AS_BUILT_RIGS.items():
        path = args.output_dir / f'{name}.yaml'
        path.write_text(
            overlay_text(rig, values, loss, args.noise_seeds, args.robust_draws),
            encoding='utf-8',
        )
        print(f'written {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
