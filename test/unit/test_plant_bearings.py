"""Bearing dynamics of Sec. 4.2 and the read-head offset they cause (Eq. 3.2, 4.1-4.8).

Pure Python.  The figures to match are the thesis's: 477 kN s/m and 1.3 kN s/m of
damping (Sec. 3.1.1), the 1 N step responses of Fig. A.1-A.2, the yaw of Fig. A.3 (400 N
at a 100 mm offset: about 1e-3 degrees) and the conclusion of Sec. 4.2.2 that a force
offset of at most 10 cm keeps dy = r_enc sin(dphi) below the 2 um of the encoder.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from plant_support import KF, without_friction_and_cogging
from ywagon_plant.bearings import bearing_modes, encoder_offset
from ywagon_plant.config import PlantConfig, squeeze_film_damping
from ywagon_plant.plant_model import WagonPlant

#: Sec. 4.2.2: the motor force at the 10 m/s^2 of the Y-axis, "400 N".
MAX_FORCE = 400.0
#: Slocum's reduction of the pad dimensions for reflow through the porous pad (Sec. 3.1.1).
REDUCTION = 4.4
THEORETICAL = PlantConfig()
SCALED = replace(
    THEORETICAL, bearing_damping=squeeze_film_damping(0.04 / REDUCTION, 0.08 / REDUCTION, 5e-6)
)


def test_squeeze_film_damping_of_eq_3_2():
    """40 x 80 mm at 5 um: about 477 kN s/m; dimensions / 4.4: about 1.3 kN s/m."""
    assert squeeze_film_damping(0.04, 0.08, 5e-6) == pytest.approx(477e3, rel=0.02)
    assert squeeze_film_damping(0.04 / REDUCTION, 0.08 / REDUCTION, 5e-6) == pytest.approx(
        1.3e3, rel=0.02
    )
    assert THEORETICAL.bearing_damping == squeeze_film_damping(0.04, 0.08, 5e-6)


def test_static_compliance_matches_figures_a1_and_a2():
    """1 N deflects the wagon 1 / (2k + 4k cos 40) = 3.4 nm in z, 1 / (4k sin 40) = 6.7 nm in x."""
    modes = bearing_modes(THEORETICAL)
    k = 58e6
    assert modes.vertical.static_compliance == pytest.approx(
        1.0 / (2 * k + 4 * k * math.cos(math.radians(40))), rel=1e-12
    )
    assert modes.vertical.static_compliance == pytest.approx(3.4e-9, rel=0.02)
    assert modes.lateral.static_compliance == pytest.approx(6.7e-9, rel=0.02)


@pytest.mark.parametrize('axis', ['vertical', 'lateral'])
def test_theoretical_damping_does_not_ring_and_the_scaled_one_does(axis):
    """Fig. A.1-A.2: no oscillation with Eq. 3.2's damping, a lightly damped one with / 4.4."""
    dt = 20e-6
    for config, rings in ((THEORETICAL, False), (SCALED, True)):
        mode = getattr(bearing_modes(config), axis)
        response = np.array(mode.discrete(dt).step_response(1.0, 25_000))  # 0.5 s
        static = mode.static_compliance
        assert response[-1] == pytest.approx(static, rel=1e-3)
        overshoot = response.max() / static - 1.0
        if rings:
            assert mode.damping_ratio < 0.1 and overshoot > 0.7
        else:
            assert mode.damping_ratio > 1.0 and overshoot < 1e-9


def test_yaw_for_400_newton_at_10_cm_is_a_thousandth_of_a_degree():
    """Fig. A.3: 400 N at 100 mm turn the wagon 0.9e-3 deg (its peak twice that when scaled)."""
    torque = MAX_FORCE * 0.1
    for config, lowest, highest in ((THEORETICAL, 0.8e-3, 1.0e-3), (SCALED, 1.5e-3, 1.9e-3)):
        mode = bearing_modes(config).yaw
        response = np.degrees(mode.discrete(20e-6).step_response(torque, 10_000))
        assert np.degrees(mode.static_compliance * torque) == pytest.approx(0.91e-3, rel=0.02)
        assert lowest <= response.max() <= highest


@pytest.mark.parametrize(
    'config, too_far', [(THEORETICAL, 0.25), (SCALED, 0.12)], ids=['eq_3_2', 'reduced_4_4']
)
def test_force_offset_up_to_10_cm_keeps_the_encoder_offset_below_2_um(config, too_far):
    """Sec. 4.2.2: r_F <= 10 cm gives |dy| < 2 um at the largest force, a larger offset not."""
    # the bound is tight for the lightly damped pads (their yaw overshoots to twice the
    # static angle): 12 cm exceeds it there, 25 cm with Eq. 3.2's overdamped pads
    mode = bearing_modes(config).yaw.discrete(20e-6)
    for offset, below in ((0.05, True), (0.1, True), (too_far, False)):
        angles = mode.step_response(MAX_FORCE * offset, 10_000)
        worst = max(abs(encoder_offset(angle, config.encoder_lever_arm)) for angle in angles)
        assert (worst < 2e-6) is below


def test_plant_encoder_reads_the_yaw_offset():
    """With r_F = 0.1 m the latched count includes r_enc sin(phi_static) for the applied force."""
    config = replace(without_friction_and_cogging(THEORETICAL), motor_force_offset=0.1, mass=500.0)
    plant = WagonPlant(config)
    for _ in range(500):  # 0.2 s: the overdamped yaw's slow pole (8.3 ms) has settled
        sample = plant.update(5.0)
    yaw = bearing_modes(config).yaw
    expected = config.encoder_lever_arm * math.sin(KF * 5.0 * 0.1 * yaw.static_compliance)
    assert sample.encoder_offset == pytest.approx(expected, rel=1e-6)
    assert plant.latch().ticks == math.floor((sample.position + expected) / 0.5e-6)
