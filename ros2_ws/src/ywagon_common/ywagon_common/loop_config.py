"""Loop settings shared by the plant and servo nodes (no rclpy)."""

from __future__ import annotations

from ywagon_common.parameters import parameter, parameter_config

CLOCK_MODES = ('sim', 'wall')


@parameter_config
class LoopConfig:
    """How a node's fast loop is clocked and how its control topics are delivered."""

    clock_mode: str = parameter(
        'sim',
        "'sim': deterministic lockstep on /clock published by the plant; "
        "'wall': free-running real time",
        choices=CLOCK_MODES,
    )
    control_reliability: str = parameter(
        'best_effort',
        'QoS reliability of the encoder and current-reference topics',
        choices=('best_effort', 'reliable'),
    )
    wait_for_subscribers: int = parameter(
        0,
        "hold the start until the control output of this node (plant: encoder; servo: "
        "current_reference) has this many matched subscribers and, for the servo in sim "
        "mode, a move_command publisher is known: sim mode holds step 0, wall mode the "
        "plant's clock.  The orchestrator sets it so that no node misses the first "
        "samples",
        minimum=0,
        maximum=100,
    )
    wait_for_log_subscribers: int = parameter(
        0,
        'like wait_for_subscribers, for the per-cycle log of this node (plant: '
        'plant_truth and plant_truth_batch; servo: servo_state and servo_state_batch; '
        'the subscribers of both topics are counted together)',
        minimum=0,
        maximum=100,
    )
    log_batch_size: int = parameter(
        24,
        'records per message on the batch log topics (servo_state_batch, '
        'plant_truth_batch); 24 periods of 420 us are 10 ms.  At least 10, so that the '
        'topics\' 100 batches of history span as many records as the per-cycle logs',
        minimum=10,
        maximum=100,
    )
    diagnostics_period: float = parameter(
        1.0,
        'period of the /diagnostics report (wall clock)',
        unit='s',
        minimum=0.05,
        maximum=3600.0,
    )
