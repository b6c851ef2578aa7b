"""Identification (thesis Sec. 4.3) recovers the ideal rigs' truth, in-process; fewer
friction speeds than the tool's 20 keep it fast."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tpsys_host import experiments as ex
from tpsys_host import identification as idf
from tpsys_host import identify_tool
from tpsys_host.rigs import load_rig, rig_file, scenario_file
from tpsys_host.scenario import load_scenario
from tpsys_host.simulation import simulate

#: A subset of the friction speeds: two slow enough for the cogging fit, the fastest.
SPEEDS = (0.2, 0.5, 1.0, 2.0)


@pytest.fixture(scope='module', params=['air_y', 'ball_y'])
def identified(request):
    rig = load_rig(rig_file(request.param))
    runs = {
        e.name: ex.run_in_process(e, rig) for e in idf.experiments_for(request.param, rig, SPEEDS)
    }
    friction, cogging = idf.identify_friction_and_cogging(runs['friction'], rig, SPEEDS)
    stiction = idf.identify_stiction(runs['stribeck'], runs['static'], rig, friction, cogging)
    return request.param, rig, friction, cogging, stiction


def test_friction_lines_recover_the_truth_within_5_percent(identified):
    _, rig, friction, _, _ = identified
    truth = identify_tool.truth(rig)
    for name in ('coulomb_positive', 'coulomb_negative', 'viscous_positive', 'viscous_negative'):
        estimate = getattr(friction, name)
        assert estimate.value == pytest.approx(truth[f'friction_{name}'], rel=0.05), name
        assert estimate.half_width > 0.0


def test_cogging_recovers_amplitudes_within_10_percent_and_phases_within_0_1_rad(identified):
    _, rig, _, cogging, _ = identified
    truth = identify_tool.truth(rig)
    for index, true_amplitude in enumerate(truth['cogging_amplitudes']):
        amplitude = cogging.amplitudes[index].value
        if true_amplitude == 0.0:  # a harmonic the rig has not: found small
            assert amplitude < 0.05 * max(truth['cogging_amplitudes'])
            continue
        assert amplitude == pytest.approx(true_amplitude, rel=0.10)
        phase_error = math.remainder(
            cogging.phases[index].value - truth['cogging_phases'][index], 2.0 * math.pi
        )
        assert abs(phase_error) < 0.1


def test_static_friction_within_10_percent_where_the_guides_stick(identified):
    _, rig, _, _, stiction = identified
    if rig.plant.friction_model != 'stick_slip':
        assert stiction.static_friction is None  # air bearings: nothing to break away
        return
    assert stiction.static_friction.value == pytest.approx(rig.plant.friction_breakaway, rel=0.10)
    # the Stribeck sweep shows the force above the Coulomb line at the slowest speeds
    slowest = [f for v, f in stiction.stribeck_points if abs(v) == min(idf.STRIBECK_SPEEDS)]
    assert all(abs(f) > 5.0 for f in slowest)


def test_cogging_force_model_matches_the_plant_shape():
    """The basis and the amplitude/phase conversion agree: a cogging model made from
    known coefficients gives A sin(2 pi n x / Ec + phi)."""
    amplitude, phase, cycle = 4.0, 1.2, 0.06
    coefficients = np.array([amplitude * math.cos(phase), amplitude * math.sin(phase), 0.0, 0.0])
    cogging = idf._cogging_from(coefficients, np.eye(4) * 1e-6, cycle)
    x = np.linspace(0.0, 0.2, 50)
    np.testing.assert_allclose(
        cogging.force(x), amplitude * np.sin(2 * math.pi * x / cycle + phase), atol=1e-12
    )
    assert cogging.amplitudes[0].value == pytest.approx(amplitude)
    assert cogging.phases[0].value == pytest.approx(phase)


def test_the_written_belief_loads_and_runs(tmp_path):
    document = identify_tool.identify('ball_y', tmp_path, graph=False)
    written = tmp_path / 'identified.yaml'
    rig = load_rig(rig_file('ball_y'), extra=(written,))
    values = document['values']
    assert rig.servo.friction_coulomb_positive == pytest.approx(
        values['friction_coulomb_positive']['identified']['value'], rel=1e-6
    )
    assert rig.servo.static_friction == pytest.approx(
        values['static_friction']['identified']['value'], rel=1e-6
    )
    assert rig.plant == load_rig(rig_file('ball_y')).plant  # the belief only
    run = simulate(rig, load_scenario(scenario_file('smoke')))
    assert run.result.ok
    assert document['identified_at_least_as_good']
    assert (tmp_path / 'friction.png').stat().st_size > 0
    assert (tmp_path / 'cogging.png').stat().st_size > 0
