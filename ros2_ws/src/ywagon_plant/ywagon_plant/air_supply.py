"""The air supply of the air-bearing pads and what its loss does (thesis Sec. 2.3, 4.1, 8.2).

The supply pressure (absolute, Pa) follows the supply with one time constant: it
falls toward the atmosphere when the supply is cut and recovers when it returns.
Above air_lift_pressure the film carries the whole load, the magnetic attraction
plus the weight.  Below it the pads touch down in proportion to the shortfall (the
film's load capacity grows with the gauge pressure), and the part of the load they
carry in contact gives dry friction mu * F_contact.
"""

from __future__ import annotations

import math

from ywagon_plant.config import ATMOSPHERIC_PRESSURE, GRAVITY, PlantConfig

#: Below this distance from its target the pressure is taken as settled, Pa.
SETTLED = 1e-3


class AirSupply:
    """Pressure state of the pads' supply; ``pressure`` in Pa (absolute)."""

    def __init__(self, config: PlantConfig) -> None:
        self._supply = config.air_supply_pressure
        self._lift = config.air_lift_pressure
        self._decay = math.exp(-config.sample_period / config.air_pressure_time_constant)
        self._full_contact_friction = config.pad_friction_coefficient * (
            config.magnetic_attraction + config.mass * GRAVITY
        )
        self.pressure = self._supply
        self.supply_on = True

    def advance(self) -> float:
        """Advance the pressure by one sample period; return the period's contact friction.

        That is the dry friction of the pads in contact at the pressure the period starts
        with (N; 0 when flying).
        """
        pressure = self.pressure
        target = self._supply if self.supply_on else ATMOSPHERIC_PRESSURE
        if pressure != target:
            self.pressure = target + (pressure - target) * self._decay
            if abs(self.pressure - target) < SETTLED:
                self.pressure = target
        if pressure >= self._lift:
            return 0.0
        shortfall = (self._lift - pressure) / (self._lift - ATMOSPHERIC_PRESSURE)
        return self._full_contact_friction * shortfall
