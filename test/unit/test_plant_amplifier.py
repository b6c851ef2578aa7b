"""The emulated servo amplifier: reference line, DAC, current loops, output delay, ripple.

Pure Python.  Expected values come from circuit and motion laws (first-order lags,
R-L charging, constant-force motion) and the motor data of Table 2.1.
"""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from plant_support import FREE, KF, PERIOD
from ywagon_plant.amplifier import Amplifier
from ywagon_plant.plant_model import WagonPlant


#: Per-phase winding of the Anorad motor (half the phase-to-phase R and L), Ke per phase.
R_PHASE, L_PHASE, KE_PHASE = 1.3, 10e-3, 45.3 / math.sqrt(3.0)
VOLTAGE_LIMIT = 325.0 / math.sqrt(3.0)


@pytest.mark.parametrize('command, expected', [(30.0, 25.0), (-100.0, -25.0), (12.5, 12.5)])
def test_reference_line_ends_at_the_peak_current(command, expected):
    """+-10 V is +-25 A: larger commands drive the amplifier's peak current, no more."""
    plant = WagonPlant(FREE)
    assert plant.update(command).current == expected


def test_dac_quantises_the_reference_in_steps_of_its_lsb():
    """A 12-bit DAC over +-10 V: 50 A / 4096 steps, two's complement, rounding to nearest."""
    amplifier = Amplifier(replace(FREE, dac_bits=12), (PERIOD,))
    lsb = 50.0 / 4096
    for command in (0.0, 0.004, 1.0, -3.3333, 7.77, 24.99):
        quantised = amplifier.reference(command)
        assert quantised / lsb == pytest.approx(round(quantised / lsb), abs=1e-9)
        assert abs(quantised - command) <= 0.5 * lsb + 1e-12
    assert amplifier.reference(25.0) == pytest.approx(2047 * lsb)
    assert amplifier.reference(-25.0) == pytest.approx(-2048 * lsb)


def test_first_order_current_loop_lags_with_its_bandwidth():
    """'first_order': a 10 A step gives i(t) = 10 (1 - exp(-2 pi f_c t)) at every sample."""
    bandwidth = 1000.0
    plant = WagonPlant(replace(FREE, current_loop='first_order', current_loop_bandwidth=bandwidth))
    for n in range(1, 6):
        expected = 10.0 * (1.0 - math.exp(-2.0 * math.pi * bandwidth * n * PERIOD))
        assert plant.update(10.0).current == pytest.approx(expected, rel=1e-12)


def test_rl_pi_loop_at_rest_is_a_first_order_lag_at_its_bandwidth():
    """'rl_pi' at rest, unsaturated: the PI zero cancels the R-L pole, i = i_ref (1 - e^-wt)."""
    bandwidth = 500.0
    amplifier = Amplifier(
        replace(FREE, current_loop='rl_pi', current_loop_bandwidth=bandwidth), (PERIOD / 20,)
    )
    currents = amplifier.currents(2.0, 40, PERIOD / 20, 0.0, True)
    for k, current in enumerate(currents):
        expected = 2.0 * (1.0 - math.exp(-2.0 * math.pi * bandwidth * k * PERIOD / 20))
        assert current == pytest.approx(expected, rel=1e-9, abs=1e-12)
    # the voltage stayed below the limit: K_p * 2 A = L w_c * 2 A = 63 V < 188 V
    assert L_PHASE * 2.0 * math.pi * bandwidth * 2.0 < VOLTAGE_LIMIT


@pytest.mark.parametrize('velocity', [0.0, 4.5])
def test_rl_pi_loop_is_voltage_limited_by_bus_and_back_emf(velocity):
    """A 25 A step saturates the bridge: i charges like an R-L circuit toward (U - Ke v) / R."""
    amplifier = Amplifier(replace(FREE, current_loop='rl_pi'), (PERIOD / 20,))
    dt = PERIOD / 20
    currents = amplifier.currents(25.0, 40, dt, velocity, True)
    final = (VOLTAGE_LIMIT - KE_PHASE * velocity) / R_PHASE
    for k, current in enumerate(currents[:20]):
        expected = final * (1.0 - math.exp(-R_PHASE / L_PHASE * k * dt))
        assert current == pytest.approx(expected, rel=1e-9, abs=1e-12)
    # at 4.5 m/s the back-EMF (118 V of 188 V) slows the rise by a factor ~2.7
    assert currents[20] < (12.5 if velocity else 25.0)


def test_rl_pi_loop_rejects_the_back_emf_in_steady_state():
    """At a constant 2 m/s the integrator supplies Ke v: the current settles on the reference."""
    # with the PI zero on the winding pole the back-EMF error decays with L / R = 7.7 ms
    amplifier = Amplifier(replace(FREE, current_loop='rl_pi'), (PERIOD / 20,))
    currents = amplifier.currents(5.0, 2000, PERIOD / 20, 2.0, True)  # 42 ms = 5.5 L / R
    assert abs(currents[-1] - 5.0) < 0.01
    currents = amplifier.currents(5.0, 8000, PERIOD / 20, 2.0, True)  # 27 L / R more
    assert currents[-1] == pytest.approx(5.0, rel=1e-9)
    assert amplifier.currents(5.0, 1, PERIOD / 20, 2.0, False).tolist() == [0.0, 0.0]  # off


def test_output_delay_applies_the_previous_reference_first():
    """With a 100 us delay the new force acts for h - 100 us, the old one for the rest."""
    delay, mass = 100e-6, FREE.mass
    plant = WagonPlant(replace(FREE, output_delay=delay))
    first = plant.update(5.0)
    assert first.velocity == pytest.approx(KF * 5.0 * (PERIOD - delay) / mass, rel=1e-12)
    second = plant.update(0.0)
    assert second.velocity == pytest.approx(KF * 5.0 * PERIOD / mass, rel=1e-12)
    assert second.current == 0.0
    third = plant.update(0.0)
    assert third.velocity == pytest.approx(second.velocity, rel=1e-15)


def test_force_ripple_modulates_the_force_constant_with_position():
    """Eq. 3.7: F = Kf i (1 + r sin(2 pi x / Ec + phase)) at the wagon's position."""
    ripple = {
        'force_ripple_amplitudes': (0.05,),
        'force_ripple_harmonics': (1.0,),
        'force_ripple_phases': (0.3,),
    }
    for x0 in (0.2, 0.215, 0.23, 0.245):
        plant = WagonPlant(replace(FREE, mass=500.0, initial_position=x0, **ripple))
        sample = plant.update(5.0)
        expected = KF * 5.0 * (1.0 + 0.05 * math.sin(2.0 * math.pi * sample.position / 0.06 + 0.3))
        # the ripple is evaluated along the path predicted at the period start: here
        # x0 (at rest), 35 nm short of the true position
        assert sample.motor_force == pytest.approx(expected, rel=1e-6)
