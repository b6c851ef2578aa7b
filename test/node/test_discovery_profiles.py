"""The nodes' Fast DDS profiles: the sim-clock one is the loopback one with more initial
discovery announcements, and use_loopback_transport picks it only when asked to."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest

from tpsys_host import orchestrator
from ywagon_common.ros_runtime import (
    FAST_DISCOVERY_PROFILE,
    LOOPBACK_PROFILE,
    use_loopback_transport,
)

NAMESPACE = '{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}'


def test_fast_discovery_profile_is_the_loopback_profile_with_its_announcements():
    """Transport and participant alike (comments aside), but for the fast profile's
    discovery_config: 30 initial announcements 0.1 s apart."""
    fast, loopback = (
        ET.parse(path).getroot() for path in (FAST_DISCOVERY_PROFILE, LOOPBACK_PROFILE)
    )
    builtin = fast.find(f'.//{NAMESPACE}builtin')
    discovery = builtin.find(f'{NAMESPACE}discovery_config')
    announcements = discovery.find(f'{NAMESPACE}initialAnnouncements')
    assert announcements.findtext(f'{NAMESPACE}count') == '30'
    assert announcements.findtext(f'{NAMESPACE}period/{NAMESPACE}nanosec') == '100000000'
    assert loopback.find(f'.//{NAMESPACE}discovery_config') is None
    builtin.remove(discovery)
    assert ET.tostring(fast) == ET.tostring(loopback)


@pytest.mark.parametrize(
    ('fast', 'profile'),
    [('1', FAST_DISCOVERY_PROFILE), ('0', LOOPBACK_PROFILE), (None, LOOPBACK_PROFILE)],
)
def test_use_loopback_transport_takes_the_fast_profile_only_when_asked(fast, profile):
    environment = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    if fast is not None:
        environment['YWAGON_FAST_DISCOVERY'] = fast
    assert use_loopback_transport(environment)
    assert environment['FASTRTPS_DEFAULT_PROFILES_FILE'] == str(profile)
    assert environment['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SYSTEM_DEFAULT'


def test_use_loopback_transport_leaves_a_multi_host_graph_alone():
    environment = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET', 'YWAGON_FAST_DISCOVERY': '1'}
    assert not use_loopback_transport(environment)
    assert 'FASTRTPS_DEFAULT_PROFILES_FILE' not in environment


@pytest.mark.parametrize(('clock', 'fast'), [('sim', '1'), ('wall', '0')])
def test_the_orchestrator_asks_for_fast_discovery_on_the_sim_clock_only(clock, fast):
    environment = orchestrator.node_environment(150, False, clock)
    assert environment['YWAGON_FAST_DISCOVERY'] == fast
    assert environment['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
