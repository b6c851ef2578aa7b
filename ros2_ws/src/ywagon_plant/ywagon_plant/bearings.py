"""Bearing dynamics of the wagon and the read-head offset they cause (thesis Sec. 4.2).

Each pad is a spring k and damper d along its normal.  Two pads fly on the flat rail
(vertical only), four on the triangular rail at pad_angle (40 deg) from the vertical,
and Eq. 4.1-4.2 scale their stiffness and damping to the wagon's axes:

    k_z = k cos(40 deg),  k_x = k sin(40 deg),  k_z,tot = 2 k + 4 k_z,  k_x,tot = 4 k_x

(the same for d).  Eq. 4.3 is a mass-spring-damper in z and in x; Eq. 4.4 turns the
wagon about the vertical axis when the motor force acts r_F off the centre of mass,
J phi'' = F r_F - 4 d_x r_b^2 phi' - 4 k_x r_b^2 phi with J = m (L^2 + W^2) / 12
(Eq. 4.5), and the read head at r_enc from the centre of mass then reads
dy = r_enc sin(phi) too far (Eq. 4.8).  In the seed's model z and x do not reach the
Y reading, so the plant integrates only the yaw mode.

The seed's model takes the wagon as stiff; Sec. 8.1 says the air wagon was not, for its
body and the pads' mounting.  A mounting stiffness k_m per lateral pad in series with the
pad gives k_x = 1 / (1 / (k sin 40 deg) + 1 / k_m) for the lateral and yaw modes, damped
then by the mounting (bearing_mount_damping_ratio), since the squeeze film in series with
a far softer spring hardly moves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ywagon_plant.config import PlantConfig
from ywagon_plant.linear_modes import SecondOrderMode


@dataclass(frozen=True)
class BearingModes:
    """The wagon on its bearings: vertical z and lateral x (N, m) and yaw phi (N m, rad)."""

    vertical: SecondOrderMode
    lateral: SecondOrderMode
    yaw: SecondOrderMode


def bearing_modes(config: PlantConfig) -> BearingModes:
    """Eq. 4.1-4.5 for the configured pads, geometry, mounting and moving mass."""
    k, d, angle = config.bearing_stiffness, config.bearing_damping, config.bearing_pad_angle
    k_z, k_x = k * math.cos(angle), k * math.sin(angle)
    d_z, d_x = d * math.cos(angle), d * math.sin(angle)
    arm_squared = config.bearing_lever_arm**2
    inertia = config.mass * (config.wagon_length**2 + config.wagon_width**2) / 12.0
    vertical = SecondOrderMode(config.mass, 2.0 * d + 4.0 * d_z, 2.0 * k + 4.0 * k_z)
    mount = config.bearing_mount_stiffness
    if mount == 0.0:
        return BearingModes(
            vertical=vertical,
            lateral=SecondOrderMode(config.mass, 4.0 * d_x, 4.0 * k_x),
            yaw=SecondOrderMode(inertia, 4.0 * d_x * arm_squared, 4.0 * k_x * arm_squared),
        )
    k_x = 1.0 / (1.0 / k_x + 1.0 / mount)
    ratio = config.bearing_mount_damping_ratio
    lateral_stiffness, yaw_stiffness = 4.0 * k_x, 4.0 * k_x * arm_squared
    return BearingModes(
        vertical=vertical,
        lateral=SecondOrderMode(
            config.mass,
            2.0 * ratio * math.sqrt(lateral_stiffness * config.mass),
            lateral_stiffness,
        ),
        yaw=SecondOrderMode(
            inertia, 2.0 * ratio * math.sqrt(yaw_stiffness * inertia), yaw_stiffness
        ),
    )


def encoder_offset(yaw_angle: float, lever_arm: float) -> float:
    """Read-head displacement along the axis for a yaw angle (Eq. 4.8), m."""
    return lever_arm * math.sin(yaw_angle)


class WagonYaw:
    """The yaw mode driven by the motor force's moment F r_F, stepped segment by segment."""

    def __init__(self, config: PlantConfig, durations: tuple[float, ...]) -> None:
        mode = bearing_modes(config).yaw
        self._maps = {duration: mode.discrete(duration) for duration in set(durations)}
        self._force_offset = config.motor_force_offset
        self._lever_arm = config.encoder_lever_arm
        self.angle = 0.0
        self._rate = 0.0

    def advance(self, motor_force: float, duration: float) -> None:
        """Advance by duration (one of those given at construction) under a held force (N)."""
        self.angle, self._rate = self._maps[duration].advance(
            self.angle, self._rate, motor_force * self._force_offset
        )

    @property
    def encoder_offset(self) -> float:
        """The read head's current offset along the axis, m."""
        return encoder_offset(self.angle, self._lever_arm)
