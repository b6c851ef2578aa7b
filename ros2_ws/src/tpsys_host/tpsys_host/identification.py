"""Identification of a rig's friction and cogging the way the thesis measured its rigs
(Sec. 4.3.1, 4.3.2), from runs through the servo (no rclpy).

* Friction: constant-speed runs at +-0.1 ... +-2.0 m/s in 0.1 m/s steps (the thesis's
  40 runs), each over the same stretch of the axis.  The mean force over each
  constant-speed part within a whole number of electrical cycles where every run
  cruises -- the servo's current times its force constant, as the thesis took it --
  against speed, and a line per direction:
  F = F_c+ + b+ v for v > 0, F = -F_c- + b- v for v < 0 (Eq. 4.11, 4.13).
* Cogging (closed-loop, position-dependent, after Bascetta et al.): the residual force
  of the slow runs (<= COGGING_MAX_SPEED) less the friction line, against position; a
  least-squares fit of the fundamental and second harmonic of 2 pi / Ec as
  A_n sin(2 pi n x / Ec + phi_n) (Eq. 4.12, 4.14).
* Stribeck region: slow constant-speed runs (STRIBECK_SPEEDS) whose
  force above the Coulomb line shows the fall from breakaway to sliding friction.
* Static friction: the thesis's second method, a slowly increasing
  current: the reference creeps, the stuck wagon's position error makes the feedback
  ramp the current until the wagon breaks away; the force at the last sample before it
  moves, less the cogging there, at STATIC_TRIALS positions per direction.

Each value comes with a 95 % confidence interval from the fit's residuals.  The results
turn into a servo parameter file (`identified.yaml`) a run loads after the rig's
(``orchestrate --params-file``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from tpsys_host import experiments as ex
from tpsys_host.rigs import Rig

#: Friction runs: speeds (m/s), each in both directions.
FRICTION_SPEEDS = tuple(round(0.1 * n, 1) for n in range(1, 21))
#: Runs slow enough for the cogging fit: the feedback follows the cogging force there.
COGGING_MAX_SPEED = 0.5
#: Cogging harmonics fitted (of the electrical cycle).
COGGING_HARMONICS = (1.0, 2.0)
#: Stribeck sweep speeds (m/s) and the constant-speed time of each (s).
STRIBECK_SPEEDS = (0.002, 0.005, 0.01, 0.02, 0.05)
STRIBECK_CRUISE = 0.6
#: Static friction: creep speed (m/s), trials per direction, how far (m) the wagon must
#: move from where it stood to count as broken away (one encoder count), and how long (s)
#: it must have stood before (a trial that starts while the wagon still hunts is void).
STATIC_CREEP = 5.0e-6
STATIC_TRIALS = 3
BREAKAWAY_DISTANCE = 0.5e-6
STOOD_STILL = 0.1
#: Where the runs start and the travel they use (m).
START = 0.2
FAR_END = 1.2
#: Two-sided 95 % quantile of the normal distribution.
Z95 = 1.959964


@dataclass(frozen=True)
class Estimate:
    """An identified value with its 95 % confidence half-width, in SI units."""

    value: float
    half_width: float

    def as_dict(self) -> dict:
        return {
            'value': self.value,
            'ci95': [self.value - self.half_width, self.value + self.half_width],
        }


def _ramp_distance(speed: float, rig: Rig) -> float:
    """Distance (m) of speeding up to and down from speed at the servo's limits."""
    servo = rig.servo
    return speed * (speed / servo.max_acceleration + servo.max_acceleration / servo.max_jerk)


def _cruise_runs(speeds: tuple[float, ...], cruise_time: float, rig: Rig) -> list[dict]:
    """Scenario moves: for each speed out from START and back, each with at least
    cruise_time (s) at constant speed after the transient, up to FAR_END (an infinite
    cruise_time: every run over the whole stretch)."""
    moves: list[dict[str, Any]] = [{'target': START, 'hold': 0.2}]
    for speed in speeds:
        distance = min(
            _ramp_distance(speed, rig) + speed * (cruise_time + ex.CRUISE_TRANSIENT),
            FAR_END - START,
        )
        moves += [
            {
                'by': distance,
                'profile': 'constant_velocity',
                'cruise_velocity': speed,
                'hold': 0.1,
            },
            {
                'by': -distance,
                'profile': 'constant_velocity',
                'cruise_velocity': speed,
                'hold': 0.1,
            },
        ]
    return moves


def experiments_for(
    rig_name: str, rig: Rig, speeds: tuple[float, ...] = FRICTION_SPEEDS
) -> list[ex.Experiment]:
    """The identification runs on a rig, as experiments (scenario documents) for
    experiments.run_in_process or run_graph.  The servo runs without cogging
    feedforward, as the thesis's identification did; its friction feedforward stays
    (the total current is what is measured).  speeds: the friction runs' (a test may
    take fewer)."""
    servo = {'feedforward_cogging': False}
    found = [
        ex.Experiment(
            'friction',
            rig_name,
            {
                'name': 'identification_friction',
                'start_time': 0.05,
                'servo': servo,
                'moves': _cruise_runs(speeds, math.inf, rig),
            },
        )
    ]
    found.append(
        ex.Experiment(
            'stribeck',
            rig_name,
            {
                'name': 'identification_stribeck',
                'start_time': 0.05,
                'servo': servo,
                'moves': _cruise_runs(STRIBECK_SPEEDS, STRIBECK_CRUISE, rig),
            },
        )
    )
    step = rig.servo.electrical_cycle / (2.0 * STATIC_TRIALS + 1.0)
    moves = [{'target': START, 'hold': 0.3}]
    for _ in range(STATIC_TRIALS):
        for direction in (1.0, -1.0):
            # creep 10 um (the stuck wagon breaks away on the way), rest, then move on
            moves += [{'by': direction * 10e-6, 'max_velocity': STATIC_CREEP, 'hold': 0.3}]
        moves += [{'by': step, 'hold': 0.3}]
    # without friction feedforward, whose step at the start of the creep would push a
    # wagon that stuck with some force already on it past breakaway in one period
    found.append(
        ex.Experiment(
            'static',
            rig_name,
            {
                'name': 'identification_static',
                'start_time': 0.05,
                'servo': {**servo, 'feedforward_friction': False},
                'moves': moves,
            },
        )
    )
    return found


# ------------------------------------------------------------------------------ fitting
def _least_squares(design: np.ndarray, observed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients and their covariance (from the residuals) of observed ~ design @ c."""
    coefficients, _, rank, _ = np.linalg.lstsq(design, observed, rcond=None)
    if rank < design.shape[1]:
        raise ValueError(
            'the identification runs do not determine the model '
            f'(rank {rank} of {design.shape[1]})'
        )
    residual = observed - design @ coefficients
    dof = max(1, design.shape[0] - design.shape[1])
    covariance = float(residual @ residual) / dof * np.linalg.inv(design.T @ design)
    return coefficients, covariance


def force_of(outcome: ex.Outcome, rig: Rig) -> np.ndarray:
    """The force the servo drove per record: its current times its force constant (N)."""
    return outcome.servo['current_command'] * rig.servo.force_constant


def cogging_basis(position: np.ndarray, cycle: float) -> np.ndarray:
    """Columns sin and cos of 2 pi n x / Ec for each fitted harmonic n."""
    angle = 2.0 * math.pi / cycle
    return np.column_stack(
        [f(n * angle * position) for n in COGGING_HARMONICS for f in (np.sin, np.cos)]
    )


@dataclass
class Cogging:
    """The cogging fit: amplitude (N) and phase (rad) per harmonic of COGGING_HARMONICS."""

    amplitudes: list[Estimate]
    phases: list[Estimate]
    coefficients: np.ndarray
    cycle: float

    def force(self, position: np.ndarray) -> np.ndarray:
        """The identified cogging force at positions (m), N."""
        return cogging_basis(np.asarray(position, dtype=float), self.cycle) @ self.coefficients


def _cogging_from(coefficients: np.ndarray, covariance: np.ndarray, cycle: float) -> Cogging:
    """Amplitude and phase per harmonic from its sin/cos coefficients (a, b): a sin +
    b cos = A sin(. + phi) with A = hypot(a, b), phi = atan2(b, a); their intervals by
    the delta method."""
    amplitudes, phases = [], []
    for index in range(len(COGGING_HARMONICS)):
        a, b = coefficients[2 * index], coefficients[2 * index + 1]
        block = covariance[2 * index : 2 * index + 2, 2 * index : 2 * index + 2]
        amplitude = math.hypot(a, b)
        grad_amplitude = np.array([a, b]) / amplitude if amplitude > 0 else np.zeros(2)
        grad_phase = np.array([-b, a]) / amplitude**2 if amplitude > 0 else np.zeros(2)
        amplitudes.append(
            Estimate(amplitude, Z95 * math.sqrt(float(grad_amplitude @ block @ grad_amplitude)))
        )
        phases.append(
            Estimate(math.atan2(b, a), Z95 * math.sqrt(float(grad_phase @ block @ grad_phase)))
        )
    return Cogging(amplitudes, phases, coefficients, cycle)


@dataclass
class Friction:
    """The friction lines per direction: Coulomb (N, magnitude) and viscous (N s/m), and
    the mean force of every run (speed m/s signed, force N)."""

    coulomb_positive: Estimate
    viscous_positive: Estimate
    coulomb_negative: Estimate
    viscous_negative: Estimate
    points: list[tuple[float, float]]

    def force(self, velocity: np.ndarray) -> np.ndarray:
        """The identified sliding friction at velocities (m/s), N."""
        velocity = np.asarray(velocity, dtype=float)
        return np.where(
            velocity > 0.0,
            self.coulomb_positive.value + self.viscous_positive.value * velocity,
            -self.coulomb_negative.value + self.viscous_negative.value * velocity,
        )


def constant_speed_parts(
    outcome: ex.Outcome,
    speeds: tuple[float, ...],
    window: tuple[float, float] = (-math.inf, math.inf),
) -> list[tuple[float, np.ndarray]]:
    """(signed speed, record indices) of each constant-speed part of the runs, within a
    window of positions (m)."""
    runs = []
    velocity = outcome.servo['reference_velocity']
    position = outcome.servo['measured_position']
    for speed in speeds:
        index = ex.cruise_indices(outcome, speed, ex.CRUISE_TRANSIENT)
        index = index[(position[index] >= window[0]) & (position[index] <= window[1])]
        for sign in (1.0, -1.0):
            mine = index[velocity[index] * sign > 0.0]
            if mine.size:
                runs.append((sign * speed, mine))
    return runs


def friction_window(rig: Rig) -> tuple[float, float]:
    """Positions (m) where every friction run cruises, a whole number of electrical
    cycles long: a position-dependent force (the cable chain) then weighs alike at every
    speed, and the cogging -- however the loop follows it at that speed -- averages out."""
    fastest = max(FRICTION_SPEEDS)
    ramp = _ramp_distance(fastest, rig) / 2.0
    low, high = START + ramp + fastest * ex.CRUISE_TRANSIENT, FAR_END - ramp
    cycle = rig.servo.electrical_cycle
    return low, low + math.floor((high - low) / cycle) * cycle


def _friction_lines(points: list[tuple[float, float]]) -> Friction:
    """A line per direction through the runs' (speed, mean force) points."""
    estimates = []
    for sign in (1.0, -1.0):
        mine = np.array([(v, f) for v, f in points if v * sign > 0.0])
        design = np.column_stack([np.full(len(mine), sign), mine[:, 0]])
        coefficients, covariance = _least_squares(design, mine[:, 1])
        half = Z95 * np.sqrt(np.diag(covariance))
        estimates += [
            Estimate(float(coefficients[0]), float(half[0])),
            Estimate(float(coefficients[1]), float(half[1])),
        ]
    return Friction(estimates[0], estimates[1], estimates[2], estimates[3], points)


def identify_friction_and_cogging(
    outcome: ex.Outcome, rig: Rig, speeds: tuple[float, ...] = FRICTION_SPEEDS
) -> tuple[Friction, Cogging]:
    """Friction lines and cogging from the friction runs at speeds (see the module
    docstring)."""
    force = force_of(outcome, rig)
    position = outcome.servo['measured_position']
    velocity = outcome.servo['reference_velocity']
    runs = constant_speed_parts(outcome, speeds, friction_window(rig))
    cycle = rig.servo.electrical_cycle  # the servo's own belief, as on a real axis
    slow = np.concatenate([index for v, index in runs if abs(v) <= COGGING_MAX_SPEED])

    def friction_then_cogging(residual: np.ndarray) -> tuple[Friction, Cogging]:
        """Friction lines from the runs' mean residual force (N), then the cogging left
        in the slow runs' force once that friction is taken off."""
        friction = _friction_lines([(v, float(np.mean(residual[index]))) for v, index in runs])
        coefficients, covariance = _least_squares(
            cogging_basis(position[slow], cycle), force[slow] - friction.force(velocity[slow])
        )
        return friction, _cogging_from(coefficients, covariance, cycle)

    _, cogging = friction_then_cogging(force)
    # the means again with the first pass's cogging removed
    return friction_then_cogging(force - cogging.force(position))


@dataclass
class Stiction:
    """Stribeck sweep points (signed speed m/s, force above the Coulomb line N) and the
    static friction (N; None when fewer than two trials found the wagon standing and
    breaking away, as on air bearings) with the breakaway forces of each trial."""

    stribeck_points: list[tuple[float, float]]
    static_friction: Estimate | None
    breakaways: list[float]


def identify_stiction(
    stribeck: ex.Outcome, static: ex.Outcome, rig: Rig, friction: Friction, cogging: Cogging
) -> Stiction:
    """Stribeck excess force and static friction (see the module docstring)."""
    force = force_of(stribeck, rig) - cogging.force(stribeck.servo['measured_position'])
    points = []
    for v, index in constant_speed_parts(stribeck, STRIBECK_SPEEDS):
        points.append((v, float(np.mean(force[index]) - friction.force(np.array([v]))[0])))
    servo = static.servo
    position, move_id = servo['measured_position'], servo['move_id']
    breakaways = []
    for move in range(2, int(move_id.max()) + 1):
        mine = np.flatnonzero(move_id == move)
        velocity = servo['reference_velocity'][mine]
        if (
            mine.size == 0
            or not np.any(velocity != 0.0)
            or np.max(np.abs(velocity)) > 1.01 * STATIC_CREEP
        ):
            continue  # not a creep move
        first = mine[np.argmax(velocity != 0.0)]
        stood = position[max(0, first - round(STOOD_STILL / static.period)) : first + 1]
        if np.ptp(stood) > 0.0:
            continue  # the wagon was not at rest when the creep began
        moved = np.flatnonzero(np.abs(position[mine] - position[first]) >= BREAKAWAY_DISTANCE)
        moved = moved[mine[moved] > first]
        if moved.size == 0:
            continue
        before = mine[moved[0]] - 1
        breakaways.append(
            abs(
                float(
                    force_of(static, rig)[before] - cogging.force(position[before : before + 1])[0]
                )
            )
        )
    if len(breakaways) < 2:
        return Stiction(points, None, breakaways)
    values = np.array(breakaways)
    half = Z95 * float(np.std(values, ddof=1)) / math.sqrt(values.size)
    return Stiction(points, Estimate(float(values.mean()), half), breakaways)
