"""The standstill settings of the servo (standstill_poles_hz and the standstill Kalman
noise), no rclpy: the designed family, its walk once in position, the bumpless integral,
the way back at a move, and nothing of it without the option.

The plant is test_servo_core's exact double integrator with an external force, so the
integral holds a current the switch must keep.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from test_servo_core import DoubleIntegrator, move, run
from ywagon_servo.config import BLEND_POINTS, ServoConfig
from ywagon_servo.control_design import state_feedback_gains
from ywagon_servo.servo_core import MotionState, ServoController, blend_poles

H = 210e-6
KALMAN = dataclasses.replace(
    ServoConfig(),
    sample_period=H,
    velocity_estimator='kalman',
    output_delay_periods=1,
    controller_poles_hz=(-80.0, -60.0, -45.0),
    kalman_force_noise=0.5,
    kalman_disturbance_noise=5.0,
    feedforward_friction=False,
)
SCHEDULED = dataclasses.replace(
    KALMAN,
    standstill_poles_hz=(-20.0, -15.0, -12.0),
    standstill_delay=0.02,
    standstill_blend_time=0.03,
    standstill_kalman_disturbance_noise=0.5,
)
FORCE = -6.0  # N, held by the loop (integral and disturbance estimate)


def test_family_poles_are_geometric_and_gains_placed():
    poles = blend_poles(SCHEDULED.controller_poles_hz, SCHEDULED.standstill_poles_hz)
    assert len(poles) == BLEND_POINTS
    assert poles[0] == pytest.approx(sorted(SCHEDULED.controller_poles_hz))
    assert poles[-1] == pytest.approx(sorted(SCHEDULED.standstill_poles_hz))
    middle = poles[(BLEND_POINTS - 1) // 2]
    a = ((BLEND_POINTS - 1) // 2) / (BLEND_POINTS - 1)
    assert middle[0] == pytest.approx(-(80.0 ** (1 - a)) * 20.0**a)
    controller = ServoController(SCHEDULED)
    for index in (0, 7, BLEND_POINTS - 1):
        np.testing.assert_allclose(
            controller._gain_table[index],
            state_feedback_gains(poles[index], H, SCHEDULED.force_constant, SCHEDULED.mass),
            rtol=1e-12,
        )


def _hold_then_move(config: ServoConfig):
    controller = ServoController(config)
    plant = DoubleIntegrator(config, position=0.1)
    cycles = run(controller, plant, 1, force=FORCE)
    gains = []

    def note(_k):
        gains.append(controller.gains)

    cycles += run(controller, plant, 900, first=1, force=FORCE, on_step=note)
    assert controller.submit(move(0.1001), 900).accepted
    cycles += run(controller, plant, 300, first=901, force=FORCE, on_step=note)
    return controller, cycles, gains


def test_walks_to_the_standstill_set_in_position_and_back_at_a_move():
    controller, cycles, gains = _hold_then_move(SCHEDULED)
    moving = ServoController(KALMAN).gains
    still = state_feedback_gains(
        SCHEDULED.standstill_poles_hz, H, SCHEDULED.force_constant, SCHEDULED.mass
    )
    delay = round(SCHEDULED.standstill_delay / H)
    blend = round(SCHEDULED.standstill_blend_time / H)
    # the gains note() saw before step k+1's update: those step k used
    assert gains[delay - 2] == pytest.approx(moving)
    assert gains[delay + blend + 20] == pytest.approx(tuple(still))
    changes = [k for k in range(1, len(gains)) if gains[k] != gains[k - 1]]
    assert len([k for k in changes if k < 899]) == BLEND_POINTS - 1  # the walk down
    back = next(k for k in changes if k >= 899)  # one step back when the move starts
    assert gains[back] == pytest.approx(moving)
    assert cycles[back].state is MotionState.MOVING


def test_the_change_keeps_the_integral_current():
    controller, _, _ = _hold_then_move(SCHEDULED)
    controller._integral = 2.0e-7
    before = controller.gains[2] * controller._integral
    controller._state = MotionState.STANDSTILL
    controller._standstill_steps = 10**6  # long in position: the last point next
    controller._schedule(True)
    assert controller._schedule_index == BLEND_POINTS - 1
    assert controller.gains[2] * controller._integral == pytest.approx(before, rel=1e-12)


def test_holds_the_force_across_the_walk_without_a_bump():
    """Through the walk the servo holds the force: the current's mean is the force's and
    the wagon stays within two counts of where it stands."""
    _, cycles, _ = _hold_then_move(SCHEDULED)
    current = np.array([c.current_command for c in cycles[:900]])
    position = np.array([c.measured_position for c in cycles[:900]])
    assert np.mean(current[500:900]) == pytest.approx(-FORCE / SCHEDULED.force_constant, rel=0.02)
    assert np.max(np.abs(position[200:900] - 0.1)) <= 1.0e-6 + 1e-12


def test_a_family_from_the_moving_set_to_itself_changes_nothing():
    """Standstill settings equal to the moving ones: the walk happens (the servo stands in
    position), but every set is the same to rounding (the geometric means of equal values
    differ from them in the last bits), so the currents are those without the option."""
    same = dataclasses.replace(
        KALMAN,
        standstill_poles_hz=KALMAN.controller_poles_hz,
        standstill_kalman_force_noise=KALMAN.kalman_force_noise,
        standstill_delay=0.02,
        standstill_blend_time=0.03,
    )
    plain, walked = ServoController(KALMAN), ServoController(same)
    first = run(plain, DoubleIntegrator(KALMAN, position=0.1), 400, force=FORCE)
    second = run(walked, DoubleIntegrator(KALMAN, position=0.1), 400, force=FORCE)
    assert walked.describe()['standstill_gains'] == walked.describe()['gains']
    np.testing.assert_allclose(
        [c.current_command for c in second],
        [c.current_command for c in first],
        rtol=1e-9,
        atol=1e-12,
    )
    assert 'standstill_gains' not in plain.describe()
