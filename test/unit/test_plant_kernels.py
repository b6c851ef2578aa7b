"""The plant's numba kernels give the results of their Python source (``.py_func``), bit for bit.

The compiled kernels (ywagon_plant.kernels, ywagon_plant.forces, the amplifier's
first-order loop) are run next to their pure-Python source, with every compiled function
they call swapped for its source too, on the inputs of closed- and open-loop runs of each
rig and sub-model and on hypothesis-generated arguments of the force laws, the drive and
the current loop.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tpsys_host.rigs import RIGS, load_rig, rig_file
from ywagon_plant import forces, kernels, plant_model
from ywagon_plant.amplifier import first_order_response
from ywagon_plant.config import PlantConfig
from ywagon_plant.forces import (
    HarmonicSeries,
    chain_level,
    friction_coefficients,
    harmonic_series,
    sliding_friction,
    sliding_law,
)
from ywagon_plant.plant_model import FaultKind, WagonPlant

#: The compiled functions of each module, by name.
COMPILED = {
    module: [
        name
        for name, value in vars(module).items()
        if hasattr(value, 'py_func') and value.__module__ == module.__name__
    ]
    for module in (forces, kernels)
}

SUB_MODELS = {
    'payload': {'payload_mass': 10.0},
    'payload_clamp': {
        'payload_mass': 10.0,
        'payload_frequency': 800.0,
        'payload_clamp_force': 5.0,
    },
    'frame': {'frame_mass': 100.0},
    'frame_motion': {
        'frame_motion_amplitudes': (100e-6,),
        'frame_motion_frequencies': (3.0,),
        'frame_motion_phases': (1.0,),
    },
    'delay_rl_pi': {'output_delay': 100e-6, 'dac_bits': 16, 'current_loop': 'rl_pi'},
    'ripple_disturbance': {
        'force_ripple_amplitudes': (0.02,),
        'force_ripple_harmonics': (1.0,),
        'force_ripple_phases': (0.0,),
        'disturbance_force_amplitudes': (2.0,),
        'disturbance_force_frequencies': (35.0,),
        'disturbance_force_phases': (0.0,),
    },
    'three_cogging_terms': {
        'cogging_amplitudes': (5.0, 6.0, 1.0),
        'cogging_harmonics': (1.0, 2.0, 3.0),
        'cogging_phases': (0.5, 1.8, 2.0),
    },
}


def bits(value) -> bytes:
    """The IEEE bytes of a float, or of each float of a tuple or array."""
    return np.asarray(value, dtype=np.float64).tobytes()


def recorded_kernel_calls(config: PlantConfig, monkeypatch, steps: int = 1500) -> list[tuple]:
    """The arguments of every advance_period call of an open-loop run with stops and faults."""
    calls, kernel = [], kernels.advance_period

    def recording(state, drive, model, contact, force):
        calls.append((state.copy(), drive.copy(), model.copy(), contact, force))
        return kernel(state, drive, model, contact, force)

    with monkeypatch.context() as patch:
        patch.setattr(plant_model, 'advance_period', recording)
        plant = WagonPlant(config)
        if config.air_bearings:
            plant.schedule_fault(300, FaultKind.AIR_PRESSURE_LOSS)
        plant.schedule_fault(1200, FaultKind.AMPLIFIER_DISABLED)
        rng = np.random.default_rng(5)
        levels = rng.choice([0.0, 0.3, -0.5, 1.2, -3.0, 8.0, -12.0, 25.0], size=steps // 40 + 1)
        for step in range(steps):
            plant.update(float(levels[step // 40]))
    return calls


@pytest.mark.parametrize('rig', RIGS)
@pytest.mark.parametrize('sub_model', [None, *SUB_MODELS])
def test_period_kernel_equals_its_python_source(rig, sub_model, monkeypatch):
    """advance_period: compiled and Python give the same state bytes and the same sample
    values on a run's inputs."""
    config = load_rig(rig_file(rig)).plant
    if sub_model is not None:
        config = replace(config, **SUB_MODELS[sub_model])
    calls = recorded_kernel_calls(config, monkeypatch)
    compiled, returned = [], []
    for state, drive, model, contact, force in calls:
        state = state.copy()
        returned.append(kernels.advance_period(state, drive, model, contact, force))
        compiled.append(state)
    for name in COMPILED[forces]:
        monkeypatch.setattr(kernels, name, getattr(forces, name).py_func)
    for name in COMPILED[kernels]:
        monkeypatch.setattr(kernels, name, getattr(kernels, name).py_func)
    for index in range(0, len(calls), 3):  # every third period: the source is slow
        state, drive, model, contact, force = calls[index]
        values = kernels.advance_period(state, drive, model, contact, force)
        assert state.tobytes() == compiled[index].tobytes(), index
        assert repr(values) == repr(returned[index]), index


velocities = st.one_of(st.floats(-5.0, 5.0), st.floats(-1e-4, 1e-4), st.sampled_from([0.0, -0.0]))
levels = st.one_of(st.just(0.0), st.floats(0.0, 5.0))


@given(
    velocity=velocities,
    direction=st.sampled_from([1.0, -1.0]),
    chain_positive=levels,
    chain_negative=levels,
    contact=levels,
    model=st.sampled_from(['smooth', 'stick_slip']),
)
def test_friction_laws_equal_their_python_source(
    velocity, direction, chain_positive, chain_negative, contact, model
):
    """sliding_law and sliding_friction: compiled == Python, to the bit."""
    coefficients = friction_coefficients(replace(PlantConfig(), friction_model=model))
    law = sliding_law(coefficients, chain_positive, chain_negative, contact)
    assert bits(law) == bits(
        sliding_law.py_func(coefficients, chain_positive, chain_negative, contact)
    )
    assert bits(sliding_friction(velocity, direction, law)) == bits(
        sliding_friction.py_func(velocity, direction, law)
    )


@given(position=st.floats(-2.0, 2.0), terms=st.integers(0, 4))
def test_series_and_chain_equal_their_python_source(position, terms):
    """harmonic_series and chain_level: compiled == Python, to the bit."""
    series = HarmonicSeries(
        (5.0, 6.0, 1.0, 0.5)[:terms],
        (1.0, 2.0, 3.0, 7.0)[:terms],
        (1.8, 2.0, -0.3, 0.0)[:terms],
        0.06,
    )
    assert bits(harmonic_series(position, series.terms)) == bits(
        harmonic_series.py_func(position, series.terms)
    )
    bumps = np.array([(1.5, 0.8), (2.0, 1.3), (2.5, 0.5)])[:terms]
    assert bits(chain_level(position, bumps, 10.0)) == bits(
        chain_level.py_func(position, bumps, 10.0)
    )


def test_series_is_the_sum_of_its_terms():
    """HarmonicSeries.value: sum A sin(2 pi n x / Ec + phi) in term order."""
    series = HarmonicSeries((5.0, 6.0), (1.0, 2.0), (1.8, 2.0), 0.06)
    x = 0.123
    expected = 0.0 + 5.0 * math.sin(2 * math.pi / 0.06 * 1.0 * x + 1.8)
    expected += 6.0 * math.sin(2 * math.pi / 0.06 * 2.0 * x + 2.0)
    assert bits(series.value(x)) == bits(expected)


@given(
    currents=st.lists(st.floats(-25.0, 25.0), min_size=2, max_size=8).map(
        lambda values: np.array(values + values[-1:] * (len(values) % 2 == 0))
    ),
    ripple_terms=st.integers(0, 2),
    with_disturbance=st.booleans(),
    first_row=st.integers(0, 3),
)
def test_segment_drive_equals_its_python_source(
    currents, ripple_terms, with_disturbance, first_row
):
    """segment_drive: compiled == Python (the force laws' source too), to the bit, in the
    motor law's linear and fall-off ranges."""
    count = len(currents)  # 2 substeps + 1
    offsets = np.linspace(0.0, 420e-6, count)
    motor_law = forces.MotorForce(PlantConfig()).law
    ripple = HarmonicSeries((0.02, 0.01)[:ripple_terms], (1.0, 2.0), (0.0, 0.4), 0.06).terms
    disturbance = np.linspace(-2.0, 3.0, count) if with_disturbance else np.zeros(0)
    args = (currents, motor_law, ripple, 0.3, 1.5, -4.0, offsets, disturbance)
    compiled = np.full((first_row + count // 2, len(kernels.Drive)), np.nan)
    returned = kernels.segment_drive(compiled, first_row, *args)
    source = np.full_like(compiled, np.nan)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(kernels, 'motor_force', forces.motor_force.py_func)
        patch.setattr(kernels, 'harmonic_series', harmonic_series.py_func)
        assert bits(kernels.segment_drive.py_func(source, first_row, *args)) == bits(returned)
    assert source.tobytes() == compiled.tobytes()


def test_segment_drive_is_the_motor_force_at_each_sub_step_and_simpsons_mean():
    """Without ripple and F_dis: each row's (start, mid, end) is Kf i there (below i_c),
    the mean (i_0 + 4 i_1 + 2 i_2 + 4 i_3 + i_4) Kf / 12 and the last force Kf i_4."""
    config = PlantConfig()
    currents = np.array([0.0, 1.0, 2.0, 1.5, 0.5])
    drive = np.zeros((2, len(kernels.Drive)))
    mean, last = kernels.segment_drive(
        drive,
        0,
        currents,
        forces.MotorForce(config).law,
        HarmonicSeries((), (), (), 0.06).terms,
        0.0,
        0.0,
        0.0,
        np.linspace(0.0, 1e-4, 5),
        np.zeros(0),
    )
    kf = config.force_constant
    assert drive[:, kernels.FORCE_COLUMNS].tolist() == [
        [0.0, kf * 1.0, kf * 2.0],
        [kf * 2.0, kf * 1.5, kf * 0.5],
    ]
    assert mean == pytest.approx(kf * (0.0 + 4.0 + 4.0 + 6.0 + 0.5) / 12.0, rel=1e-15)
    assert last == kf * 0.5


@given(
    current=st.floats(-25.0, 25.0),
    reference=st.floats(-25.0, 25.0),
    decay=st.floats(0.0, 1.0),
    substeps=st.integers(0, 40),
)
def test_first_order_response_equals_its_python_source(current, reference, decay, substeps):
    """amplifier.first_order_response: compiled == Python, to the bit."""
    assert bits(first_order_response(current, reference, decay, substeps)) == bits(
        first_order_response.py_func(current, reference, decay, substeps)
    )
