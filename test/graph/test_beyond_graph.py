"""The beyond settings (issue 15: the Kalman filter with the rig's delay at 210 us, the
standstill schedule, position feedback on the estimate) through the ROS graph: the nodes
declare and run every option, and Table D.1's six steps give the in-process figures of
the report's "Beyond the seed" section, within the specification."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tpsys_host import beyond
from tpsys_host import experiments as ex

pytestmark = pytest.mark.graph


@pytest.mark.parametrize('name', sorted(beyond.AS_BUILT))
def test_beyond_steps_through_the_graph_are_the_in_process_ones(name, tmp_path):
    servo = beyond.ours(name)
    experiment = beyond.steps_experiment(name, servo)
    graph = ex.run_graph(experiment, beyond.AS_BUILT[name], tmp_path, ex.orchestrator())
    in_process = ex.run_in_process(experiment, beyond.rig(name))
    # NaN (a move that never settled) compares equal in JSON text
    assert json.dumps(graph.moves, sort_keys=True) == json.dumps(in_process.moves, sort_keys=True)
    for field, column in in_process.servo.items():
        np.testing.assert_array_equal(graph.servo[field], column, err_msg=field)
    for field, column in in_process.truth.items():
        np.testing.assert_array_equal(graph.truth[field], column, err_msg=field)
    found = beyond.Steps(ex.step_metrics(graph), ripple_a=float('nan'), parked_um=[])
    assert found.rows == beyond.steps(name, servo).rows
    assert found.meets(), found.rows
