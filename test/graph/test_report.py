"""The report's and the identification's experiments give the same numbers through the
ROS graph (orchestrator, three node processes, sim clock, figures from the bag) as
in-process."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ros_support import INSTALL
from tpsys_host import calibration as cal
from tpsys_host import experiments as ex
from tpsys_host import identification as idf
from tpsys_host.comparison import table_d1, table_6_2
from tpsys_host.rigs import load_rig, rig_file

ORCHESTRATE = INSTALL / 'tpsys_host' / 'lib' / 'tpsys_host' / 'orchestrate'
#: The experiments compared: both rigs' steps (Table D.1) and the ball rig's hand
#: disturbance (noise, presliding friction and a force disturbance at standstill).
COMPARED = ('steps_air', 'steps_ball', 'hand_disturbance_air', 'hand_disturbance_ball')

pytestmark = pytest.mark.graph


@pytest.fixture(scope='module')
def outcomes(tmp_path_factory):
    """The compared experiments on the as-built rigs, through the graph and in-process."""
    workdir = tmp_path_factory.mktemp('report')
    graph, in_process = {}, {}
    for experiment in ex.experiments(cal.AS_BUILT_RIGS):
        if experiment.name in COMPARED:
            graph[experiment.name] = ex.run_graph(experiment, experiment.rig, workdir, ORCHESTRATE)
            in_process[experiment.name] = ex.run_in_process(
                experiment, load_rig(rig_file(experiment.rig))
            )
    return graph, in_process


def test_graph_and_in_process_runs_are_identical(outcomes):
    graph, in_process = outcomes
    for name in COMPARED:
        # NaN (a move that never settled) compares equal in JSON text
        assert json.dumps(graph[name].moves, sort_keys=True) == json.dumps(
            in_process[name].moves, sort_keys=True
        ), name
        for field, column in in_process[name].servo.items():
            np.testing.assert_array_equal(graph[name].servo[field], column, err_msg=field)
        for field, column in in_process[name].truth.items():
            np.testing.assert_array_equal(graph[name].truth[field], column, err_msg=field)


def test_graph_and_in_process_report_cells_agree(outcomes):
    graph, in_process = outcomes
    for table in (table_d1, table_6_2):
        assert [c.as_dict() for c in table(graph)] == [
            c.as_dict() for c in table(in_process)
        ], table.__name__
    assert len(table_d1(graph)) == 36


def test_identification_runs_agree_through_the_graph(tmp_path):
    """The static-friction runs (breakaway forces) and a short friction sweep."""
    rig = load_rig(rig_file('ball_y'))
    for experiment in idf.experiments_for('ball_y', rig, (2.0,)):
        if experiment.name == 'stribeck':
            continue  # the slowest runs: the longest, and nothing the others do not use
        graph = ex.run_graph(experiment, 'ball_y', tmp_path, ORCHESTRATE)
        in_process = ex.run_in_process(experiment, rig)
        for field, column in in_process.servo.items():
            np.testing.assert_array_equal(graph.servo[field], column, err_msg=field)
