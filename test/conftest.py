"""Shared test settings: deterministic hypothesis runs, and no node left behind."""

import pytest
from hypothesis import settings

settings.register_profile('ywagon', derandomize=True, deadline=None, print_blob=True)
settings.load_profile('ywagon')


@pytest.fixture(scope='session', autouse=True)
def no_node_left_running():
    """After the whole session, no process started from the workspace may remain."""
    yield
    from ros_support import workspace_processes

    leftovers = workspace_processes()
    assert not leftovers, f'processes left running: {leftovers}'
