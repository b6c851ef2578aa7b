"""The pure cores' enums carry exactly the message constants they stand for."""

from __future__ import annotations

import pytest
from ywagon_msgs.msg import MoveCommand, ServoStatus

from ywagon_servo.servo_core import CommandResult, Fault, MotionState, Profile, Reason


@pytest.mark.parametrize(
    'enum, message, prefix',
    [
        (MotionState, ServoStatus, 'STATE_'),
        (CommandResult, ServoStatus, 'COMMAND_'),
        (Reason, ServoStatus, 'REASON_'),
        (Fault, ServoStatus, 'FAULT_'),
        (Profile, MoveCommand, 'PROFILE_'),
    ],
)
def test_enum_matches_message_constants(enum, message, prefix):
    """Every enum member is a message constant with the same value, and vice versa."""
    constants = {
        name[len(prefix) :]: getattr(message, name)
        for name in dir(message)
        if name.startswith(prefix) and name.isupper()
    }
    assert constants == {member.name: member.value for member in enum}
