"""Force laws of the wagon: motor, friction, cable chain, cogging (thesis Ch. 2.2, 4.3-4.4, 5.3).

All forces in N, positions in m, velocities in m/s, currents in A.  Friction and
cogging are returned with the sign they have in Eq. 4.9,
m x'' = Kf i - F_fric(x') - F_cog(x) - F_dis, so friction is positive for v > 0.

A friction law is prepared once per sample period (``sliding_law``): the slowly varying
parts, the cable chain's position dependence and the contact friction of touched-down
air pads, are folded into a ``FrictionLaw`` that ``sliding_friction(v, direction, law)``
evaluates at every sub-step.  The laws the integrator calls per sub-step are
numba-compiled (``njit``, no fastmath: the same IEEE results as the Python source, which
stays available as ``.py_func``).
"""

from __future__ import annotations

import math
from enum import IntEnum, auto
from typing import NamedTuple

import numpy as np
from numba import njit

from ywagon_plant.config import PlantConfig


class MotorForce:
    """Force of the Anorad linear motor for a phase current (Table 2.1).

    Kf i up to the continuous current i_c; above it the force constant falls off along
    F = Kf i - beta (|i| - i_c)^2, which joins the linear part with the same slope and
    reaches the peak force at the peak current (738 N at 25 A: F / i = 29.5 N/A, 77 %
    of Kf, the data sheet's "nonlinear, typically up to 75 %").
    """

    def __init__(self, config: PlantConfig) -> None:
        self.force_constant = config.force_constant
        self.continuous_current = config.continuous_current
        self.peak_current = config.peak_current
        span = config.peak_current - config.continuous_current
        self._fall_off = (
            (config.force_constant * config.peak_current - config.peak_force) / (span * span)
            if span > 0.0
            else 0.0
        )

        #: (Kf N/A, i_c A, beta N/A^2): motor_force's law, as the drive kernel reads it.
        self.law = np.array(
            (self.force_constant, self.continuous_current, self._fall_off), dtype=np.float64
        )

    def force(self, current: float) -> float:
        """Motor force for a current inside the amplifier limit (N)."""
        return motor_force(current, self.law)


@njit(cache=True)
def motor_force(current: float, law: np.ndarray) -> float:
    """Kf i, less beta (|i| - i_c)^2 above the continuous current (N), law = (Kf, i_c, beta)."""
    force_constant, continuous_current, fall_off = law[0], law[1], law[2]
    excess = abs(current) - continuous_current
    if excess <= 0.0:
        return force_constant * current
    loss = fall_off * excess * excess
    return force_constant * current - (loss if current > 0.0 else -loss)


class HarmonicSeries:
    """f(x) = sum_i A_i sin(2 pi n_i x / Ec + phi_i): cogging (Eq. 4.12, 4.14), ripple (3.7)."""

    def __init__(
        self, amplitudes: tuple, harmonics: tuple, phases: tuple, electrical_cycle: float
    ) -> None:
        two_pi_over_ec = 2.0 * math.pi / electrical_cycle
        #: (amplitude, wavenumber rad/m, phase rad) of each nonzero term, one row each.
        self.terms = np.array(
            [
                (amplitude, two_pi_over_ec * harmonic, phase)
                for amplitude, harmonic, phase in zip(amplitudes, harmonics, phases)
                if amplitude != 0.0
            ],
            dtype=np.float64,
        ).reshape(-1, 3)

    def __bool__(self) -> bool:
        return len(self.terms) > 0

    def value(self, position: float) -> float:
        """The series at position (unit of the amplitudes)."""
        return harmonic_series(position, self.terms)


@njit(cache=True)
def harmonic_series(position: float, terms: np.ndarray) -> float:
    """sum A sin(k x + phi) over the rows (A, k, phi) of terms, at x = position."""
    total = 0.0
    for index in range(terms.shape[0]):
        total += terms[index, 0] * math.sin(terms[index, 1] * position + terms[index, 2])
    return total


def cogging(config: PlantConfig) -> HarmonicSeries:
    """The cogging force F_cog(x) of the rig (N)."""
    return HarmonicSeries(
        config.cogging_amplitudes,
        config.cogging_harmonics,
        config.cogging_phases,
        config.electrical_cycle,
    )


def force_ripple(config: PlantConfig) -> HarmonicSeries:
    """The relative force-constant ripple Kf(x) / Kf - 1 (Eq. 3.7)."""
    return HarmonicSeries(
        config.force_ripple_amplitudes,
        config.force_ripple_harmonics,
        config.force_ripple_phases,
        config.electrical_cycle,
    )


class CableChain:
    """Slow position-dependent cable-chain force (Sec. 5.3), per direction of motion.

    Extra Coulomb-like friction C_dir(x) = sum_j F_j exp(-((x - x_j) / w)^2 / 2): the
    chain costs most force where it is lifted out of its holder (v < 0) and just before
    it falls back into it and at the end of the axis (v > 0).  Like Eq. 4.13 it falls
    smoothly to zero at standstill (the friction laws multiply it by tanh(v / v_s)).
    """

    def __init__(self, config: PlantConfig) -> None:
        #: (peak force N, centre m) of each bump, one row each, for v > 0 and for v < 0.
        self.positive = np.array(
            tuple(zip(config.cable_chain_forces_positive, config.cable_chain_positions_positive)),
            dtype=np.float64,
        ).reshape(-1, 2)
        self.negative = np.array(
            tuple(zip(config.cable_chain_forces_negative, config.cable_chain_positions_negative)),
            dtype=np.float64,
        ).reshape(-1, 2)
        self.inverse_width = 1.0 / config.cable_chain_width

    def __bool__(self) -> bool:
        return bool(np.any(self.positive[:, 0] != 0.0) or np.any(self.negative[:, 0] != 0.0))


@njit(cache=True)
def chain_level(position: float, bumps: np.ndarray, inverse_width: float) -> float:
    """Sum of the Gaussian bumps, rows (peak force, centre), at position (N)."""
    total = 0.0
    for index in range(bumps.shape[0]):
        distance = (position - bumps[index, 1]) * inverse_width
        total += bumps[index, 0] * math.exp(-0.5 * distance * distance)
    return total


class Layout(IntEnum):
    """Base of a packed float array's layout: the members index it from 0, as listed."""

    @staticmethod
    def _generate_next_value_(name, start, count, last_values):
        return count


# Friction laws.  A rig's law is a row of coefficients (``friction_coefficients``); the
# period's law (``sliding_law``) folds in the cable chain and the pad contact, and
# ``sliding_friction`` evaluates it at every sub-step.


class Coefficient(Layout):
    """The row of ``friction_coefficients``."""

    IS_STICK_SLIP = auto()  # 1 for the 'stick_slip' model, 0 for 'smooth'
    BREAKAWAY = auto()  # F_s, N (0: never sticks)
    COULOMB_POSITIVE = auto()  # C+, N
    COULOMB_NEGATIVE = auto()  # C-, N
    VISCOUS_POSITIVE = auto()  # D+, N s/m
    VISCOUS_NEGATIVE = auto()  # D-, N s/m
    INVERSE_SMOOTHING_VELOCITY = auto()  # 1 / v_s, s/m
    INVERSE_STRIBECK_VELOCITY = auto()  # 1 / v_str, s/m


class FrictionKind(IntEnum):
    """The form of a period's friction law (see sliding_friction)."""

    SMOOTH = 0
    SMOOTH_ON_PADS = 1
    STICK_SLIP = 2
    STICK_SLIP_WITH_CHAIN = 3


class FrictionLaw(NamedTuple):
    """One period's friction law (N, s/m); breakaway 0: the wagon never sticks."""

    kind: FrictionKind
    breakaway: float
    coulomb_positive: float
    coulomb_negative: float
    viscous_positive: float
    viscous_negative: float
    contact: float
    chain_positive: float
    chain_negative: float
    inverse_smoothing_velocity: float
    inverse_stribeck_velocity: float


def friction_coefficients(config: PlantConfig) -> np.ndarray:
    """The rig's friction law (config.friction_model) as a Coefficient row.

    'smooth': air bearings with cable chain (Eq. 4.13), no stiction, a smooth fall to
    zero.  'stick_slip': ball bearings (Sec. 4.3.1), breakaway, Stribeck fall to
    Coulomb, viscous part.
    """
    stick_slip = config.friction_model == 'stick_slip'
    coefficients = np.empty(len(Coefficient))
    coefficients[Coefficient.IS_STICK_SLIP] = 1.0 if stick_slip else 0.0
    coefficients[Coefficient.BREAKAWAY] = config.friction_breakaway if stick_slip else 0.0
    coefficients[Coefficient.COULOMB_POSITIVE] = config.friction_coulomb_positive
    coefficients[Coefficient.COULOMB_NEGATIVE] = config.friction_coulomb_negative
    coefficients[Coefficient.VISCOUS_POSITIVE] = config.friction_viscous_positive
    coefficients[Coefficient.VISCOUS_NEGATIVE] = config.friction_viscous_negative
    coefficients[Coefficient.INVERSE_SMOOTHING_VELOCITY] = 1.0 / config.friction_smoothing_velocity
    coefficients[Coefficient.INVERSE_STRIBECK_VELOCITY] = 1.0 / config.friction_stribeck_velocity
    return coefficients


@njit(cache=True)
def sliding_law(
    coefficients: np.ndarray, chain_positive: float, chain_negative: float, contact: float
) -> FrictionLaw:
    """The sliding friction law for one period.

    chain_*: extra Coulomb level of the cable chain per direction (N); contact: dry
    friction of touched-down air pads (N), with Karnopp sticking at breakaway F_c;
    ignored by ball bearings, which are always in contact and stick at F_s.
    """
    c_pos = coefficients[Coefficient.COULOMB_POSITIVE]
    c_neg = coefficients[Coefficient.COULOMB_NEGATIVE]
    d_pos = coefficients[Coefficient.VISCOUS_POSITIVE]
    d_neg = coefficients[Coefficient.VISCOUS_NEGATIVE]
    inverse_v_s = coefficients[Coefficient.INVERSE_SMOOTHING_VELOCITY]
    inverse_v_str = coefficients[Coefficient.INVERSE_STRIBECK_VELOCITY]
    if coefficients[Coefficient.IS_STICK_SLIP] == 0.0:
        kind = FrictionKind.SMOOTH if contact == 0.0 else FrictionKind.SMOOTH_ON_PADS
        return FrictionLaw(
            kind,
            contact,
            c_pos + chain_positive,
            c_neg + chain_negative,
            d_pos,
            d_neg,
            contact,
            0.0,
            0.0,
            inverse_v_s,
            inverse_v_str,
        )
    kind = (
        FrictionKind.STICK_SLIP
        if chain_positive == 0.0 and chain_negative == 0.0
        else FrictionKind.STICK_SLIP_WITH_CHAIN
    )
    return FrictionLaw(
        kind,
        coefficients[Coefficient.BREAKAWAY],
        c_pos,
        c_neg,
        d_pos,
        d_neg,
        0.0,
        chain_positive,
        chain_negative,
        inverse_v_s,
        inverse_v_str,
    )


@njit(cache=True)
def sliding_friction(velocity: float, direction: float, law: FrictionLaw) -> float:
    """Friction of the sliding wagon (N); direction (+1/-1) decides at velocity 0.

    SMOOTH: F = C_dir tanh(v / v_s) + D_dir v (C with the chain's level), plus
    F_c sign(v) on touched-down pads (SMOOTH_ON_PADS).  STICK_SLIP:
    F = dir (C_dir + (F_s - C_dir) exp(-(v / v_str)^2)) + D_dir v, plus the chain's
    C_chain,dir tanh(v / v_s) when modelled (STICK_SLIP_WITH_CHAIN).
    """
    (
        kind,
        breakaway,
        c_pos,
        c_neg,
        d_pos,
        d_neg,
        contact,
        chain_positive,
        chain_negative,
        inverse_v_s,
        inverse_v_str,
    ) = law
    if kind == FrictionKind.SMOOTH:
        if velocity >= 0.0:
            return c_pos * math.tanh(velocity * inverse_v_s) + d_pos * velocity
        return c_neg * math.tanh(velocity * inverse_v_s) + d_neg * velocity
    positive = velocity > 0.0 or (velocity == 0.0 and direction > 0.0)
    if kind == FrictionKind.SMOOTH_ON_PADS:
        if positive:
            return contact + c_pos * math.tanh(velocity * inverse_v_s) + d_pos * velocity
        return -contact + c_neg * math.tanh(velocity * inverse_v_s) + d_neg * velocity
    ratio = velocity * inverse_v_str
    stribeck = math.exp(-ratio * ratio)
    if positive:
        force = c_pos + (breakaway - c_pos) * stribeck + d_pos * velocity
    else:
        force = -(c_neg + (breakaway - c_neg) * stribeck) + d_neg * velocity
    if kind == FrictionKind.STICK_SLIP:
        return force
    chain = chain_positive if velocity >= 0.0 else chain_negative
    return force + chain * math.tanh(velocity * inverse_v_s)
