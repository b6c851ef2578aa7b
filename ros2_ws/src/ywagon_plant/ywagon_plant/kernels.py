"""The plant's numba kernels: the sub-steps of one sample period (see plant_model's docstring).

They are compiled with ``njit`` and no fastmath, so the results are the Python source's,
bit for bit (``.py_func`` is that source; test_plant_kernels compares them).  So that a
call costs little they work on three float arrays, each laid out by the Layout of its
name: the State (in and out), the Drive (one row per sub-step) and the Model (the rig's
constants, then its friction coefficients, then its tables).  One loop (``_integrate``)
holds the stick-slip logic; ``_rigid_step`` steps the wagon alone, ``_coupled_step`` the
wagon with payload and frame, ``_locked_step`` payload and frame while the wagon sticks.
Numba inlines those into the loop (``inline='always'``): called, with their many
arguments, they would cost ~0.2 us a period.

Where to change what:

=================================  =========================================================
to change                          edit
=================================  =========================================================
the friction law                   forces.py: ``Coefficient`` and ``friction_coefficients``
                                   (the rig's law), ``FrictionLaw`` and ``sliding_law`` (the
                                   period's), ``sliding_friction`` (the force)
cogging                            the rig's cogging_* lists (a harmonic more is data); the
                                   series itself: ``forces.harmonic_series``
a new force known for the period   ``WagonPlant._segment_drive``: add it to the drive, as
(a function of time, like F_dis)   F_dis is (the array ``segment_drive`` subtracts)
a new force of the wagon's state   ``_rigid_step`` and ``_rates`` (the sliding wagon) and
                                   ``_holding_force`` (the force that holds it at rest)
a new constant or state variable   a field of ``Model`` (set in ``model_array``) or of
                                   ``State`` (``initial_state``; ``advance_period`` returns
                                   what a sample reports)
=================================  =========================================================
"""

from __future__ import annotations

import math
from enum import auto
from typing import NamedTuple

import numpy as np
from numba import njit, typeof
from numba.core.dispatcher import Dispatcher

from ywagon_plant.config import PlantConfig
from ywagon_plant.forces import (
    CableChain,
    Coefficient,
    FrictionLaw,
    HarmonicSeries,
    Layout,
    chain_level,
    friction_coefficients,
    harmonic_series,
    motor_force,
    sliding_friction,
    sliding_law,
)


class State(Layout):
    """The kernel state: the wagon's, then the coupled bodies'."""

    X = auto()  # wagon position against the frame, m
    V = auto()  # wagon velocity, m/s
    DIRECTION = auto()  # of the motion, +1 / -1 (the friction's sign at v = 0)
    STUCK = auto()  # 1 while the wagon sticks, else 0
    FRICTION = auto()  # friction force, N
    Q = auto()  # payload against the wagon, m
    W = auto()  # q', m/s
    S = auto()  # frame against the floor, without a prescribed motion, m
    U = auto()  # s', m/s
    COGGING = auto()  # out: the cogging force at the new position, N
    ANCHOR = auto()  # where a stuck wagon's presliding spring is relaxed, m
    SLIP = auto()  # how far the payload has slipped on the wagon (q is the rest), m


class Drive(Layout):
    """A drive row: one sub-step's inputs."""

    FORCE_START = auto()  # drive force (all but friction and cogging) at its start, N
    FORCE_MID = auto()  # ... at its midpoint, N
    FORCE_END = auto()  # ... at its end, N
    DT = auto()  # the sub-step, s
    FRAME_START = auto()  # prescribed frame acceleration at its start, m/s^2
    FRAME_MID = auto()  # ... at its midpoint, m/s^2
    FRAME_END = auto()  # ... at its end, m/s^2


#: The drive's force columns and prescribed frame acceleration columns.
FORCE_COLUMNS = slice(Drive.FORCE_START, Drive.FORCE_END + 1)
FRAME_COLUMNS = slice(Drive.FRAME_START, Drive.FRAME_END + 1)


class Model(Layout):
    """The rig's constants at the head of the model array (flags: 1 true, 0 false)."""

    INVERSE_MASS = auto()  # 1 / m of wagon and payload, 1/kg
    STICK_VELOCITY = auto()  # half width of the stick band, m/s
    END_STOP_MIN = auto()  # m
    END_STOP_MAX = auto()  # m
    CONSTANT_DRIVE = auto()  # flag: one drive force for the period, the rows unread
    COUPLED = auto()  # flag: a payload, frame mass or frame motion is modelled
    HAS_PAYLOAD = auto()  # flag
    INVERSE_WAGON_MASS = auto()  # 1 / m_w, 1/kg
    INVERSE_PAYLOAD_MASS = auto()  # 1 / m_p, 1/kg (0: no payload)
    PAYLOAD_STIFFNESS = auto()  # k_p, N/m
    PAYLOAD_DAMPING = auto()  # c_p, N s/m
    INVERSE_FRAME_MASS = auto()  # 1 / M, 1/kg (0: no frame mass)
    FRAME_STIFFNESS = auto()  # k_f, N/m
    FRAME_DAMPING = auto()  # c_f, N s/m
    CHAIN_INVERSE_WIDTH = auto()  # 1 / width of the cable chain's bumps, 1/m
    COGGING_TERMS = auto()  # rows of the cogging table
    CHAIN_POSITIVE_BUMPS = auto()  # rows of the v > 0 cable-chain table
    CHAIN_NEGATIVE_BUMPS = auto()  # rows of the v < 0 cable-chain table
    PRESLIDING_STIFFNESS = auto()  # N/m (0: no presliding)
    PRESLIDING_DAMPING = auto()  # N s/m
    PAYLOAD_CLAMP_FORCE = auto()  # most force the payload's mount passes, N (0: no slip)


#: After the Model fields the model array holds the rig's friction coefficients
#: (forces.Coefficient), then from TABLES_START its tables, row after row: the cogging
#: terms (amplitude N, wavenumber rad/m, phase rad), the v > 0 and the v < 0 cable-chain
#: bumps (peak force N, centre m).
FRICTION_START = len(Model)
TABLES_START = FRICTION_START + len(Coefficient)
COGGING_COLUMNS, BUMP_COLUMNS = 3, 2


def model_array(
    config: PlantConfig, cogging: HarmonicSeries, constant_drive: bool, frame_motion: bool
) -> np.ndarray:
    """The model array of a rig with the given cogging; frame_motion: one is prescribed."""
    chain = CableChain(config)
    if not chain:
        chain.positive, chain.negative = chain.positive[:0], chain.negative[:0]
    has_payload = config.payload_mass > 0.0
    payload, wagon = config.payload_mass, config.mass - config.payload_mass
    reduced = wagon * payload / config.mass
    omega = 2.0 * math.pi * config.payload_frequency
    frame = config.frame_mass
    model = np.zeros(TABLES_START)
    model[Model.INVERSE_MASS] = 1.0 / config.mass
    model[Model.STICK_VELOCITY] = config.friction_stick_velocity
    model[Model.END_STOP_MIN] = config.end_stop_min
    model[Model.END_STOP_MAX] = config.end_stop_max
    model[Model.CONSTANT_DRIVE] = constant_drive
    model[Model.COUPLED] = has_payload or frame > 0.0 or frame_motion
    model[Model.HAS_PAYLOAD] = has_payload
    model[Model.INVERSE_WAGON_MASS] = 1.0 / wagon
    model[Model.INVERSE_PAYLOAD_MASS] = 1.0 / payload if payload > 0.0 else 0.0
    model[Model.PAYLOAD_STIFFNESS] = reduced * omega * omega
    model[Model.PAYLOAD_DAMPING] = 2.0 * config.payload_damping_ratio * reduced * omega
    model[Model.INVERSE_FRAME_MASS] = 1.0 / frame if frame > 0.0 else 0.0
    model[Model.FRAME_STIFFNESS] = config.frame_stiffness if frame > 0.0 else 0.0
    model[Model.FRAME_DAMPING] = (
        2.0 * config.frame_damping_ratio * math.sqrt(config.frame_stiffness * frame)
    )
    model[Model.CHAIN_INVERSE_WIDTH] = chain.inverse_width
    model[Model.COGGING_TERMS] = len(cogging.terms)
    model[Model.CHAIN_POSITIVE_BUMPS] = len(chain.positive)
    model[Model.CHAIN_NEGATIVE_BUMPS] = len(chain.negative)
    if config.friction_model == 'stick_slip' and config.friction_presliding_distance > 0.0:
        stiffness = config.friction_breakaway / config.friction_presliding_distance
        model[Model.PRESLIDING_STIFFNESS] = stiffness
        model[Model.PRESLIDING_DAMPING] = (
            2.0 * config.friction_presliding_damping_ratio * math.sqrt(stiffness * config.mass)
        )
    model[Model.PAYLOAD_CLAMP_FORCE] = config.payload_clamp_force if has_payload else 0.0
    model[FRICTION_START:TABLES_START] = friction_coefficients(config)
    return np.concatenate(
        (model, cogging.terms.ravel(), chain.positive.ravel(), chain.negative.ravel())
    )


def initial_state(position: float, model: np.ndarray) -> np.ndarray:
    """The state at rest at position (m): stuck if the rig's friction law sticks."""
    state = np.zeros(len(State))
    state[State.X] = state[State.ANCHOR] = position
    state[State.DIRECTION] = 1.0
    state[State.STUCK] = (
        sliding_law(model[FRICTION_START:TABLES_START], 0.0, 0.0, 0.0).breakaway > 0.0
    )
    state[State.COGGING] = harmonic_series(position, _tables(model)[0])
    return state


def drive_array(sub_steps: list[float]) -> np.ndarray:
    """Drive rows for sub-steps of the given lengths (s), their forces and frame motion 0."""
    drive = np.zeros((len(sub_steps), len(Drive)))
    drive[:, Drive.DT] = sub_steps
    return drive


def entry_point(kernel, *args):
    """The kernel's machine code for the types of args, to be called past its dispatcher.

    The dispatcher resolves the argument types anew at every call (0.3 us of the
    period's ~8); a plain function (NUMBA_DISABLE_JIT, a test's stand-in) is returned
    as it is.
    """
    if not isinstance(kernel, Dispatcher):
        return kernel
    return kernel.compile(tuple(typeof(arg) for arg in args))


@njit(cache=True)
def advance_period(state, drive, model, contact, constant_force):
    """Integrate one sample period in place: friction law, sub-steps, end stops, cogging.

    contact: the pads' contact friction (N); constant_force: the drive force (N) of
    every sub-step when Model.CONSTANT_DRIVE is set (the force columns are then not read).
    Returns what a sample reports of the new state: (x, v, friction, cogging, q + slip, s,
    stuck) as Python floats and a bool (cheaper than reading them from the array).
    """
    cogging, positive_bumps, negative_bumps = _tables(model)
    inverse_width = model[Model.CHAIN_INVERSE_WIDTH]
    x = state[State.X]
    law = sliding_law(
        model[FRICTION_START:TABLES_START],
        chain_level(x, positive_bumps, inverse_width),
        chain_level(x, negative_bumps, inverse_width),
        contact,
    )
    _integrate(state, drive, model, constant_force, law, cogging)
    x, v = state[State.X], state[State.V]
    if x < model[Model.END_STOP_MIN]:
        state[State.X], state[State.V] = model[Model.END_STOP_MIN], v if v > 0.0 else 0.0
    elif x > model[Model.END_STOP_MAX]:
        state[State.X], state[State.V] = model[Model.END_STOP_MAX], v if v < 0.0 else 0.0
    state[State.COGGING] = harmonic_series(state[State.X], cogging)
    return (
        float(state[State.X]),
        float(state[State.V]),
        float(state[State.FRICTION]),
        float(state[State.COGGING]),
        float(state[State.Q] + state[State.SLIP]),
        float(state[State.S]),
        bool(state[State.STUCK] != 0.0),
    )


@njit(cache=True)
def segment_drive(
    drive,
    first_row,
    currents,
    motor_law,
    ripple,
    x_start,
    v_start,
    half_acceleration,
    offsets,
    disturbance,
):
    """Fill the force columns of a segment's drive rows from first_row on, in place.

    currents: the actual current (A) at every half sub-step, at the times offsets (s)
    after the sample instant; the motor force of each (forces.motor_force, motor_law),
    with the force ripple (rows of the HarmonicSeries ripple; none: no rows) along the
    path predicted from the period's start (x_start m, v_start m/s, half_acceleration
    m/s^2), less F_dis there (disturbance, N; empty: none), gives each sub-step's
    (start, midpoint, end) drive.  Returns (the motor force's mean over the segment by
    Simpson's rule, the motor force at its end), N.
    """
    count = currents.shape[0]
    substeps = (count - 1) // 2
    motor = np.empty(count)
    for index in range(count):
        force = motor_force(currents[index], motor_law)
        if ripple.shape[0] > 0:
            t = offsets[index]
            force = force * (
                1.0 + harmonic_series(x_start + (v_start + half_acceleration * t) * t, ripple)
            )
        motor[index] = force
    # Simpson's sums, each added from its first term on
    starts, midpoints, ends = 0.0, 0.0, 0.0
    for index in range(0, count - 1, 2):
        starts += motor[index]
    for index in range(1, count, 2):
        midpoints += motor[index]
    for index in range(2, count, 2):
        ends += motor[index]
    mean = (starts + 4.0 * midpoints + ends) / (6.0 * substeps)
    has_disturbance = disturbance.shape[0] > 0
    for sub_step in range(substeps):
        row = first_row + sub_step
        for column in range(3):
            index = 2 * sub_step + column
            force = motor[index]
            if has_disturbance:
                force = force - disturbance[index]
            drive[row, Drive.FORCE_START + column] = force
    return mean, motor[count - 1]


@njit(cache=True, inline='always')
def _tables(model):
    """The model's tables: (cogging terms, v > 0 bumps, v < 0 bumps), one row each."""
    terms = int(model[Model.COGGING_TERMS])
    positive = int(model[Model.CHAIN_POSITIVE_BUMPS])
    negative = int(model[Model.CHAIN_NEGATIVE_BUMPS])
    start = TABLES_START
    cogging = model[start : start + COGGING_COLUMNS * terms].reshape((terms, COGGING_COLUMNS))
    start += COGGING_COLUMNS * terms
    positive_bumps = model[start : start + BUMP_COLUMNS * positive].reshape(
        (positive, BUMP_COLUMNS)
    )
    start += BUMP_COLUMNS * positive
    negative_bumps = model[start : start + BUMP_COLUMNS * negative].reshape(
        (negative, BUMP_COLUMNS)
    )
    return cogging, positive_bumps, negative_bumps


class _Slide(NamedTuple):
    """The friction over one sub-step of a wagon that slides (or presslides)."""

    law: FrictionLaw
    direction: float  # of the motion, +1 / -1
    no_reversal: bool  # the law sticks: no stage velocity may pass zero against the motion
    presliding: bool  # the stuck wagon hangs on the presliding spring and damper instead
    anchor: float  # where that spring is relaxed, m
    stiffness: float  # N/m
    damping: float  # N s/m


@njit(cache=True)
def _stage_friction(x, v, slide):
    """Friction at an RK4 stage at x (m), v (m/s): the law, or the presliding spring (N)."""
    if slide.presliding:
        return slide.stiffness * (x - slide.anchor) + slide.damping * v
    return sliding_friction(v, slide.direction, slide.law)


@njit(cache=True)
def _stage_velocity(velocity, slide):
    """An RK4 stage velocity (m/s), zero where it would reverse the motion (no_reversal)."""
    return 0.0 if slide.no_reversal and velocity * slide.direction < 0.0 else velocity


@njit(cache=True)
def _rk4(y, k1, k2, k3, k4, sixth_dt):
    """y at the end of an RK4 sub-step from its stage rates k1..k4 (sixth_dt: dt / 6)."""
    return y + (k1 + 2.0 * (k2 + k3) + k4) * sixth_dt


@njit(cache=True)
def _hold(force, breakaway, direction):
    """(stuck, direction) of a stuck wagon that force (N) pulls at: it slides, the way the
    force pulls, once the force leaves +-breakaway."""
    if -breakaway <= force <= breakaway:
        return True, direction
    return False, 1.0 if force > 0.0 else -1.0


@njit(cache=True)
def _integrate(state, drive, model, constant_force, law, cogging):
    """RK4 sub-steps of the wagon, alone or with payload and frame, sticking after Karnopp.

    A stuck wagon stays put while the force that holds it is within breakaway (payload
    and frame move on), a presliding one until its spring's force leaves breakaway.  A
    sliding one that comes to rest (into the stick band or past v = 0) sticks if the
    holding force is within breakaway, where a constant deceleration over the sub-step
    brings v to zero (so that the rest position does not depend on the sub-step), and
    else turns if v changed sign.
    """
    coupled = model[Model.COUPLED] != 0.0
    constant = model[Model.CONSTANT_DRIVE] != 0.0
    inverse_mass, stick_velocity = model[Model.INVERSE_MASS], model[Model.STICK_VELOCITY]
    breakaway = law.breakaway
    sticky = breakaway > 0.0
    stiffness = model[Model.PRESLIDING_STIFFNESS]
    damping = model[Model.PRESLIDING_DAMPING]
    x, v, anchor = state[State.X], state[State.V], state[State.ANCHOR]
    q, w, s, u = state[State.Q], state[State.W], state[State.S], state[State.U]
    slip = state[State.SLIP]
    direction, stuck = state[State.DIRECTION], state[State.STUCK] != 0.0
    friction_force = state[State.FRICTION]
    drive_start = drive_mid = drive_end = constant_force
    frame_start = frame_mid = frame_end = 0.0
    for row in range(drive.shape[0]):
        dt = drive[row, Drive.DT]
        if not constant:
            drive_start, drive_mid, drive_end = (
                drive[row, Drive.FORCE_START],
                drive[row, Drive.FORCE_MID],
                drive[row, Drive.FORCE_END],
            )
        if coupled:
            frame_start, frame_mid, frame_end = (
                drive[row, Drive.FRAME_START],
                drive[row, Drive.FRAME_MID],
                drive[row, Drive.FRAME_END],
            )
        presliding = stuck and stiffness > 0.0
        if stuck and not presliding:
            applied = _holding_force(drive_start, frame_start, x, q, w, s, u, model, cogging)
            stuck, direction = _hold(applied, breakaway, direction)
            if stuck:
                if coupled:
                    q, w, s, u = _locked_step(
                        x,
                        q,
                        w,
                        s,
                        u,
                        dt,
                        drive_start,
                        drive_mid,
                        drive_end,
                        frame_start,
                        frame_mid,
                        frame_end,
                        model,
                        cogging,
                    )
                    q, slip = _payload_slip(q, slip, model)
                friction_force = applied
                continue
        slide = _Slide(
            law, direction, sticky and not presliding, presliding, anchor, stiffness, damping
        )
        if coupled:
            x_new, v_new, q, w, s, u, friction_force = _coupled_step(
                x,
                v,
                q,
                w,
                s,
                u,
                dt,
                drive_start,
                drive_mid,
                drive_end,
                frame_start,
                frame_mid,
                frame_end,
                slide,
                model,
                cogging,
            )
            q, slip = _payload_slip(q, slip, model)
        else:
            x_new, v_new, friction_force = _rigid_step(
                x, v, dt, drive_start, drive_mid, drive_end, slide, inverse_mass, cogging
            )
        if presliding:
            stuck, direction = _hold(
                stiffness * (x_new - anchor) + damping * v_new, breakaway, direction
            )
        elif sticky and (v_new * direction <= 0.0 or -stick_velocity < v_new < stick_velocity):
            applied = _holding_force(drive_end, frame_end, x_new, q, w, s, u, model, cogging)
            if -breakaway <= applied <= breakaway:
                if (v - v_new) * direction > 0.0:
                    x_new = x + 0.5 * dt * v * v / (v - v_new)
                v_new, stuck, friction_force = 0.0, True, applied
                if stiffness > 0.0:
                    anchor = x_new - applied / stiffness
            elif v_new * direction < 0.0:
                direction = -direction
        elif v_new != 0.0:
            direction = 1.0 if v_new > 0.0 else -1.0
        x, v = x_new, v_new
    state[State.X], state[State.V], state[State.ANCHOR] = x, v, anchor
    state[State.Q], state[State.W], state[State.S], state[State.U] = q, w, s, u
    state[State.SLIP] = slip
    state[State.DIRECTION], state[State.STUCK] = direction, 1.0 if stuck else 0.0
    state[State.FRICTION] = friction_force


@njit(cache=True, inline='always')
def _rigid_step(x, v, dt, drive_start, drive_mid, drive_end, slide, inverse_mass, cogging):
    """RK4 over dt (s) of the wagon alone, m x'' = drive - F_fric(x') - F_cog(x): the new
    (x m, v m/s) and the friction at the start (N)."""
    half_dt, sixth_dt = 0.5 * dt, dt / 6.0
    friction_force = _stage_friction(x, v, slide)
    a1 = (drive_start - friction_force - harmonic_series(x, cogging)) * inverse_mass
    v2 = _stage_velocity(v + a1 * half_dt, slide)
    x2 = x + v * half_dt
    a2 = (drive_mid - _stage_friction(x2, v2, slide) - harmonic_series(x2, cogging)) * inverse_mass
    v3 = _stage_velocity(v + a2 * half_dt, slide)
    x3 = x + v2 * half_dt
    a3 = (drive_mid - _stage_friction(x3, v3, slide) - harmonic_series(x3, cogging)) * inverse_mass
    v4 = _stage_velocity(v + a3 * dt, slide)
    x4 = x + v3 * dt
    a4 = (drive_end - _stage_friction(x4, v4, slide) - harmonic_series(x4, cogging)) * inverse_mass
    return _rk4(x, v, v2, v3, v4, sixth_dt), _rk4(v, a1, a2, a3, a4, sixth_dt), friction_force


@njit(cache=True)
def _payload_force(q, w, model):
    """The payload mount's force on the wagon (N): its spring and damper, at most the
    clamp's friction when one is set."""
    force = model[Model.PAYLOAD_STIFFNESS] * q + model[Model.PAYLOAD_DAMPING] * w
    clamp = model[Model.PAYLOAD_CLAMP_FORCE]
    if clamp > 0.0:
        return min(clamp, max(-clamp, force))
    return force


@njit(cache=True)
def _payload_slip(q, slip, model):
    """(q, slip) after a sub-step: what of the spring's deflection q (m) lies past the
    clamp's friction has slipped (an elastoplastic mount)."""
    clamp = model[Model.PAYLOAD_CLAMP_FORCE]
    if clamp > 0.0:
        limit = clamp / model[Model.PAYLOAD_STIFFNESS]
        if q > limit:
            return limit, slip + q - limit
        if q < -limit:
            return -limit, slip + q + limit
    return q, slip


@njit(cache=True, inline='always')
def _holding_force(drive_force, frame_acceleration, x, q, w, s, u, model, cogging):
    """Friction that keeps the wagon at rest on the frame (N)."""
    free = drive_force - harmonic_series(x, cogging)
    if model[Model.COUPLED] == 0.0:
        return free
    inverse_wagon = model[Model.INVERSE_WAGON_MASS]
    inverse_frame = model[Model.INVERSE_FRAME_MASS]
    if model[Model.PAYLOAD_CLAMP_FORCE] > 0.0:
        on_wagon = free + _payload_force(q, w, model)
    else:  # summed in this order since before the clamp: the runs stay bit for bit
        on_wagon = free + model[Model.PAYLOAD_STIFFNESS] * q + model[Model.PAYLOAD_DAMPING] * w
    return (
        on_wagon * inverse_wagon
        + (free + model[Model.FRAME_STIFFNESS] * s + model[Model.FRAME_DAMPING] * u)
        * inverse_frame
        - frame_acceleration
    ) * (1.0 / (inverse_wagon + inverse_frame))


@njit(cache=True)
def _rates(drive_force, frame_acceleration, friction, x, q, w, s, u, model, cogging):
    """(x'', q'', s'') of the coupled bodies for the given friction force (m/s^2)."""
    internal = drive_force - friction - harmonic_series(x, cogging)
    spring = _payload_force(q, w, model)
    wagon = (internal + spring) * model[Model.INVERSE_WAGON_MASS]
    frame = (
        -(internal + model[Model.FRAME_STIFFNESS] * s + model[Model.FRAME_DAMPING] * u)
        * model[Model.INVERSE_FRAME_MASS]
    )
    payload = (
        -spring * model[Model.INVERSE_PAYLOAD_MASS] - wagon
        if model[Model.HAS_PAYLOAD] != 0.0
        else 0.0
    )
    return wagon - frame - frame_acceleration, payload, frame


@njit(cache=True)
def _locked(drive_force, frame_acceleration, x, q, w, s, u, model, cogging):
    """(q'', s'') while the wagon is held at rest on the frame (m/s^2)."""
    held = _holding_force(drive_force, frame_acceleration, x, q, w, s, u, model, cogging)
    _, payload, frame = _rates(
        drive_force, frame_acceleration, held, x, q, w, s, u, model, cogging
    )
    return payload, frame


@njit(cache=True, inline='always')
def _locked_step(
    x,
    q,
    w,
    s,
    u,
    dt,
    drive_start,
    drive_mid,
    drive_end,
    frame_start,
    frame_mid,
    frame_end,
    model,
    cogging,
):
    """RK4 over dt (s) of payload and frame, the wagon held at x: the new (q, w, s, u)."""
    half_dt, sixth_dt = 0.5 * dt, dt / 6.0
    aq1, as1 = _locked(drive_start, frame_start, x, q, w, s, u, model, cogging)
    q2, w2, s2, u2 = q + w * half_dt, w + aq1 * half_dt, s + u * half_dt, u + as1 * half_dt
    aq2, as2 = _locked(drive_mid, frame_mid, x, q2, w2, s2, u2, model, cogging)
    q3, w3, s3, u3 = q + w2 * half_dt, w + aq2 * half_dt, s + u2 * half_dt, u + as2 * half_dt
    aq3, as3 = _locked(drive_mid, frame_mid, x, q3, w3, s3, u3, model, cogging)
    q4, w4, s4, u4 = q + w3 * dt, w + aq3 * dt, s + u3 * dt, u + as3 * dt
    aq4, as4 = _locked(drive_end, frame_end, x, q4, w4, s4, u4, model, cogging)
    return (
        _rk4(q, w, w2, w3, w4, sixth_dt),
        _rk4(w, aq1, aq2, aq3, aq4, sixth_dt),
        _rk4(s, u, u2, u3, u4, sixth_dt),
        _rk4(u, as1, as2, as3, as4, sixth_dt),
    )


@njit(cache=True, inline='always')
def _coupled_step(
    x,
    v,
    q,
    w,
    s,
    u,
    dt,
    drive_start,
    drive_mid,
    drive_end,
    frame_start,
    frame_mid,
    frame_end,
    slide,
    model,
    cogging,
):
    """RK4 over dt (s) of the sliding wagon with payload and frame: the new
    (x, v, q, w, s, u) and the friction at the start (N)."""
    half_dt, sixth_dt = 0.5 * dt, dt / 6.0
    friction_force = _stage_friction(x, v, slide)
    ax1, aq1, as1 = _rates(drive_start, frame_start, friction_force, x, q, w, s, u, model, cogging)
    v2 = _stage_velocity(v + ax1 * half_dt, slide)
    x2, q2, w2, s2, u2 = (
        x + v * half_dt,
        q + w * half_dt,
        w + aq1 * half_dt,
        s + u * half_dt,
        u + as1 * half_dt,
    )
    ax2, aq2, as2 = _rates(
        drive_mid, frame_mid, _stage_friction(x2, v2, slide), x2, q2, w2, s2, u2, model, cogging
    )
    v3 = _stage_velocity(v + ax2 * half_dt, slide)
    x3, q3, w3, s3, u3 = (
        x + v2 * half_dt,
        q + w2 * half_dt,
        w + aq2 * half_dt,
        s + u2 * half_dt,
        u + as2 * half_dt,
    )
    ax3, aq3, as3 = _rates(
        drive_mid, frame_mid, _stage_friction(x3, v3, slide), x3, q3, w3, s3, u3, model, cogging
    )
    v4 = _stage_velocity(v + ax3 * dt, slide)
    x4, q4, w4, s4, u4 = x + v3 * dt, q + w3 * dt, w + aq3 * dt, s + u3 * dt, u + as3 * dt
    ax4, aq4, as4 = _rates(
        drive_end, frame_end, _stage_friction(x4, v4, slide), x4, q4, w4, s4, u4, model, cogging
    )
    return (
        _rk4(x, v, v2, v3, v4, sixth_dt),
        _rk4(v, ax1, ax2, ax3, ax4, sixth_dt),
        _rk4(q, w, w2, w3, w4, sixth_dt),
        _rk4(w, aq1, aq2, aq3, aq4, sixth_dt),
        _rk4(s, u, u2, u3, u4, sixth_dt),
        _rk4(u, as1, as2, as3, as4, sixth_dt),
        friction_force,
    )
