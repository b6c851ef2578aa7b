"""Shared figures and configurations of the plant's unit tests."""

from __future__ import annotations

from dataclasses import replace

from ywagon_plant.config import PlantConfig

KF = 38.3  # N/A, the rig's force constant
PERIOD = 420e-6  # s, the sample period


def without_friction_and_cogging(config: PlantConfig) -> PlantConfig:
    """config with no friction of any kind, no cable chain and no cogging."""
    return replace(
        config,
        friction_coulomb_positive=0.0,
        friction_coulomb_negative=0.0,
        friction_viscous_positive=0.0,
        friction_viscous_negative=0.0,
        cable_chain_forces_positive=(0.0, 0.0),
        cable_chain_forces_negative=(0.0,),
        cogging_amplitudes=(),
        cogging_harmonics=(),
        cogging_phases=(),
    )


#: The default wagon, free of friction and cogging.
FREE = without_friction_and_cogging(PlantConfig())
