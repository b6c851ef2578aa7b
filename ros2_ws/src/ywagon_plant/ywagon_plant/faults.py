"""The faults the emulated rig can be given (no numpy, no numba: the host and the
orchestrator read scenarios' fault names without loading the plant's kernels)."""

from __future__ import annotations

from enum import IntEnum


class FaultKind(IntEnum):
    """Faults the rig can be given; values equal ywagon_msgs/FaultCommand FAULT_*."""

    ENCODER_SIGNAL_LOST = 1  # status SIGNAL_LOST; the counter stops (counts are lost)
    ENCODER_FROZEN = 2  # the counter stops but the status stays OK
    AIR_PRESSURE_LOSS = 3  # the air supply is cut: the pressure falls, the pads touch down
    AMPLIFIER_DISABLED = 4  # the output stage is off: no current
