"""Friction of the emulated rigs: true stick-slip without chattering, the cable chain.

Pure Python.  Expected values come from the thesis's friction data (Eq. 4.11, 4.13,
Sec. 4.3.1, 5.3) and elementary mechanics, not from the code under test.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from plant_support import KF, PERIOD
from ywagon_plant.config import PlantConfig
from ywagon_plant.forces import (
    CableChain,
    chain_level,
    friction_coefficients,
    sliding_friction,
    sliding_law,
)
from ywagon_plant.plant_model import WagonPlant

NO_COGGING = {'cogging_amplitudes': (), 'cogging_harmonics': (), 'cogging_phases': ()}
NO_CABLE_CHAIN = {
    'cable_chain_forces_positive': (),
    'cable_chain_positions_positive': (),
    'cable_chain_forces_negative': (),
    'cable_chain_positions_negative': (),
}
#: Ball rig friction (Sec. 4.3.1), no cogging.
BALL = replace(
    PlantConfig(),
    mass=40.0,
    friction_model='stick_slip',
    friction_breakaway=40.0,
    friction_coulomb_positive=27.92,
    friction_coulomb_negative=26.34,
    friction_viscous_positive=10.91,
    friction_viscous_negative=9.87,
    air_bearings=False,
    **NO_COGGING,
    **NO_CABLE_CHAIN,
)
#: Air rig with the cable chain's bumps but without cogging.
AIR_CHAIN = replace(PlantConfig(), **NO_COGGING)


def test_ball_rig_sticks_and_slips_when_pulled_through_a_spring():
    """Pulled at 2 mm/s through a 20 N/mm spring, the wagon sticks until 40 N, then slips."""
    # static friction above kinetic gives the classic relaxation cycle: long stuck phases
    # (the spring winds up by (F_s - F_c) ~ 12 N per cycle) and short slips in which the
    # friction falls toward Coulomb's 27.9 N and the spring force overshoots below it
    stiffness, pull_speed = 2e4, 2e-3
    plant = WagonPlant(BALL)
    x0 = BALL.initial_position
    breakaways, slip_frictions, stuck = [], [], True
    for k in range(int(6.0 / PERIOD)):
        spring = stiffness * (x0 + pull_speed * k * PERIOD - plant.truth().position)
        sample = plant.update(spring / KF)
        if stuck and not sample.stuck:
            breakaways.append(spring)
        if not sample.stuck:
            slip_frictions.append(sample.friction_force)
        else:
            assert sample.velocity == 0.0
        stuck = sample.stuck
    assert len(breakaways) >= 4
    # each slip starts when the spring exceeds the breakaway force (one period of pull late)
    step = stiffness * pull_speed * PERIOD
    assert all(40.0 < force <= 40.0 + step + 1e-9 for force in breakaways)
    # sliding friction falls from breakaway toward Coulomb friction (Stribeck)
    assert min(slip_frictions) < 35.0
    assert max(slip_frictions) < 40.5  # breakaway plus the viscous part at low speed


def test_stick_slip_transitions_follow_the_force_without_chattering():
    """A 60 N, 0.5 Hz force: one breakaway per half cycle at 40 N, one stop between two."""
    plant = WagonPlant(BALL)
    frequency, amplitude, duration = 0.5, 60.0, 4.0
    increment = amplitude * 2.0 * math.pi * frequency * PERIOD  # largest force change per period
    transitions, stuck = [], plant.truth().stuck
    for k in range(int(duration / PERIOD)):
        force = amplitude * math.sin(2.0 * math.pi * frequency * k * PERIOD)
        sample = plant.update(force / KF)
        if sample.stuck != stuck:
            transitions.append((k, sample.stuck, force))
        stuck = sample.stuck
    breakaways = [(k, force) for k, becomes_stuck, force in transitions if not becomes_stuck]
    assert len(breakaways) == int(2 * frequency * duration)  # one in each half cycle
    assert all(40.0 < abs(force) <= 40.0 + increment for _, force in breakaways)
    assert [s for _, s, _ in transitions] == [False, True] * (len(transitions) // 2) + [False] * (
        len(transitions) % 2
    )  # slip, stick, slip, ...: never twice the same
    gaps = [b[0] - a[0] for a, b in zip(transitions, transitions[1:])]
    assert min(gaps) > 10  # no stick-slip flicker within a few periods


@pytest.mark.parametrize('holding_force', [0.0, 20.0])
def test_rest_position_after_a_stop_does_not_depend_on_the_sub_step(holding_force):
    """A slip that ends in sticking comes to rest at the same place with 10, 20 or 40 sub-steps."""
    rests = []
    for substeps in (10, 20, 40):
        plant = WagonPlant(replace(BALL, substeps=substeps))
        for _ in range(40):
            plant.update(60.0 / KF)
        for _ in range(200):
            sample = plant.update(holding_force / KF)
        assert sample.stuck
        rests.append(sample.position)
    assert max(rests) - min(rests) < 1e-12


@pytest.mark.parametrize('force', [10.0, -39.0])
def test_stuck_ball_wagon_stays_exactly_still_below_breakaway(force):
    """Below breakaway the ball wagon does not creep at all, however long the force acts."""
    plant = WagonPlant(BALL)
    for _ in range(5000):
        sample = plant.update(force / KF)
    assert sample.stuck and sample.velocity == 0.0
    assert sample.position == BALL.initial_position
    assert sample.friction_force == pytest.approx(force, rel=1e-12)


def test_air_rig_never_sticks_and_settles_exactly_under_a_pd_loop():
    """Under a PD loop the air wagon never sticks: friction vanishes at rest, no offset remains."""
    plant = WagonPlant(AIR_CHAIN)
    target = AIR_CHAIN.initial_position + 5e-6
    positions = []
    for _ in range(2000):
        truth = plant.truth()
        force = 4e5 * (target - truth.position) - 2e3 * truth.velocity
        sample = plant.update(force / KF)
        assert not sample.stuck
        positions.append(sample.position)
    assert positions[-1] == pytest.approx(target, abs=0.2e-6)


def _bump(force: float, centre: float, x: float, width: float = 0.1) -> float:
    """A Gaussian cable-chain bump of peak force at centre, evaluated at x (N)."""
    return force * math.exp(-0.5 * ((x - centre) / width) ** 2)


def test_cable_chain_levels_are_gaussian_bumps_per_direction():
    """Air rig defaults: 1.5 N at 0.8 m and 2 N at 1.3 m moving up, 2.5 N at 0.5 m moving down."""
    chain = CableChain(PlantConfig())
    for x in np.linspace(0.0, 1.3, 27):
        up = chain_level(float(x), chain.positive, chain.inverse_width)
        down = chain_level(float(x), chain.negative, chain.inverse_width)
        assert up == pytest.approx(_bump(1.5, 0.8, x) + _bump(2.0, 1.3, x), rel=1e-12, abs=1e-15)
        assert down == pytest.approx(_bump(2.5, 0.5, x), rel=1e-12, abs=1e-15)
    assert not CableChain(
        replace(
            PlantConfig(),
            cable_chain_forces_positive=(0.0, 0.0),
            cable_chain_forces_negative=(0.0,),
        )
    )


def test_cable_chain_adds_to_eq_4_13_and_vanishes_at_standstill():
    """The smooth law with chain levels: (C + C_chain) tanh(v / v_s) + D v, zero at v = 0."""
    law = sliding_law(friction_coefficients(PlantConfig()), 1.5, 2.5, 0.0)
    assert law.breakaway == 0.0
    assert sliding_friction(0.0, 1.0, law) == 0.0 and sliding_friction(0.0, -1.0, law) == 0.0
    for v in (0.001, 0.01, 0.5, 2.0):
        assert sliding_friction(v, 1.0, law) == pytest.approx(
            (7.39 + 1.5) * math.tanh(v / 0.005) + 2.56 * v
        )
        assert sliding_friction(-v, -1.0, law) == pytest.approx(
            (9.74 + 2.5) * math.tanh(-v / 0.005) - 4.54 * v
        )


@pytest.mark.parametrize('direction', [1.0, -1.0])
def test_cable_chain_force_varies_slowly_along_the_axis(direction):
    """Driven at 0.2 m/s over the axis, friction minus Eq. 4.13 traces the chain's bumps."""
    speed = 0.2 * direction
    start, end = (0.05, 1.2) if direction > 0 else (1.25, 0.1)
    plant = WagonPlant(replace(AIR_CHAIN, initial_position=start))
    coulomb, viscous = (7.39, 2.56) if direction > 0 else (9.74, 4.54)
    centres = ((1.5, 0.8), (2.0, 1.3)) if direction > 0 else ((2.5, 0.5),)
    seen = []
    for _ in range(int(1.2 / abs(speed) / PERIOD)):
        truth = plant.truth()
        if (truth.position - end) * direction > 0.0:
            break
        # Eq. 4.13 as feedforward plus a dead-beat velocity loop (gain m / h)
        force = direction * coulomb + viscous * speed + 30.0 * (speed - truth.velocity) / PERIOD
        seen.append(plant.update(force / KF))
    cruising = [s for s in seen if abs(s.velocity - speed) < 1e-3]
    assert len(cruising) > 1000
    for sample in cruising:
        bearing = (
            direction * coulomb * math.tanh(abs(sample.velocity) / 0.005)
            + viscous * sample.velocity
        )
        chain = direction * sum(_bump(f, c, sample.position) for f, c in centres)
        # the law is evaluated at the period's start position: at 0.2 m/s, 84 um earlier
        assert sample.friction_force - bearing == pytest.approx(chain, abs=0.01)
    peak = max(cruising, key=lambda s: abs(s.friction_force - direction * coulomb))
    assert peak.position == pytest.approx(0.8 if direction > 0 else 0.5, abs=0.05)
