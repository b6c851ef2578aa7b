"""The plant and servo nodes of the air rig together (sim clock, real DDS): thesis §8.2's
air-supply loss is detected by the servo, which stops the wagon before the pads touch down."""

from __future__ import annotations

import rclpy
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import FluidPressure
from ywagon_msgs.msg import CurrentReference, FaultCommand, MoveCommand, ServoState, ServoStatus

from ros_support import private_context, spin_until
from tpsys_host.rigs import rig_file
from ywagon_common.ros_io import COMMAND_QOS, LOG_QOS, STATUS_QOS, control_qos
from ywagon_common.timebase import time_to_ns
from ywagon_plant.plant_node import PlantNode
from ywagon_servo.servo_node import ServoNode


def test_air_supply_loss_at_full_speed_stops_the_wagon_before_the_pads_touch_down():
    """air_y: cut the supply at 1.5 m/s.  The pressure falls (time constant 1 s) below the
    servo's air_pressure_min (5.5 bar gauge) after ~0.09 s; the servo latches
    FAULT_AIR_PRESSURE, keeps its output on and brakes to rest, which it reaches while the
    pressure is still above the pads' lift pressure (4 bar gauge), and holds there."""
    rig = ['--ros-args', '--params-file', str(rig_file('air_y'))]
    with private_context() as (context, _domain):
        plant = PlantNode(context=context, cli_args=rig)
        servo = ServoNode(context=context, cli_args=rig)
        driver = rclpy.create_node('driver', namespace='ywagon', context=context)
        states: list[ServoState] = []
        statuses: list[ServoStatus] = []
        references: list[CurrentReference] = []
        pressures: list[FluidPressure] = []
        driver.create_subscription(ServoState, 'servo_state', states.append, LOG_QOS)
        driver.create_subscription(ServoStatus, 'servo_status', statuses.append, STATUS_QOS)
        driver.create_subscription(
            CurrentReference, 'current_reference', references.append, control_qos('best_effort')
        )
        driver.create_subscription(FluidPressure, 'air_pressure', pressures.append, STATUS_QOS)
        move_pub = driver.create_publisher(MoveCommand, 'move_command', COMMAND_QOS)
        fault_pub = driver.create_publisher(FaultCommand, 'fault_command', COMMAND_QOS)
        executor = SingleThreadedExecutor(context=context)
        for node in (plant, servo, driver):
            executor.add_node(node)
        try:
            assert spin_until(executor, lambda: len(states) > 20, timeout=30.0)
            assert move_pub.get_subscription_count() > 0
            move_pub.publish(MoveCommand(move_id=1, target_position=1.2))
            assert spin_until(executor, lambda: states[-1].reference_velocity > 1.5, timeout=30.0)
            assert fault_pub.get_subscription_count() > 0
            fault_pub.publish(
                FaultCommand(fault=FaultCommand.FAULT_AIR_PRESSURE_LOSS, inject=True)
            )
            assert spin_until(
                executor,
                lambda: any(s.fault == ServoStatus.FAULT_AIR_PRESSURE for s in statuses),
                timeout=30.0,
            )
            fault = next(s for s in statuses if s.fault == ServoStatus.FAULT_AIR_PRESSURE)
            assert 'air_pressure_min' in fault.fault_message

            def at_rest_for(steps: int) -> bool:
                tail = states[-steps:]
                return (
                    len(tail) == steps
                    and tail[0].step > fault.step
                    and all(s.reference_velocity == 0.0 for s in tail)
                )

            assert spin_until(executor, lambda: at_rest_for(500), timeout=60.0)
            after = [s for s in states if s.step >= fault.step]
            stopped = next(s for s in after if s.reference_velocity == 0.0)
            assert all(s.reference_velocity >= 0.0 for s in after)  # braked, no reversal
            assert 0.15 <= stopped.reference_position - after[0].reference_position <= 0.25
            lift = plant.get_parameter('air_lift_pressure').value
            before_rest = [
                p
                for p in pressures
                if time_to_ns(p.header.stamp) <= time_to_ns(stopped.header.stamp)
            ]
            assert before_rest[-1].fluid_pressure > lift  # at rest before the pads touch
            held = states[-1]
            assert abs(held.measured_position - held.reference_position) < 5e-6
            assert all(r.amplifier_enable for r in references if r.step >= fault.step)
            assert statuses[-1].fault == ServoStatus.FAULT_AIR_PRESSURE
            assert statuses[-1].state == ServoStatus.STATE_FAULT
        finally:
            executor.shutdown()
            for node in (plant, servo, driver):
                node.destroy_node()
