"""The rig files: the X-axis rig, truth against belief, and the documented alternatives.

Pure Python: the files are read the way the nodes read them (tpsys_host.rigs.load_rig).
"""

from __future__ import annotations

import re

import pytest
import yaml

from tpsys_host.rigs import load_rig, rig_file

RIGS = ('air_y', 'ball_y', 'x_axis')
#: A commented-out parameter line in a rig file: "    # name: value   # note".
COMMENTED_PARAMETER = re.compile(r'^(\s+)# ([a-z_]+): (\S[^#]*?)\s*(#.*)?$')


def test_x_axis_rig_has_the_x_wagon_values():
    """Sec. 2.1, 2.5.1 req. 3: ~20 kg moving (10 kg load), 35 m/s^2, 4.5 m/s, ball guides."""
    rig = load_rig(rig_file('x_axis'))
    plant, servo = rig.plant, rig.servo
    assert plant.mass == servo.mass == 20.0
    assert plant.friction_model == 'stick_slip' and not plant.air_bearings
    assert (servo.max_velocity, servo.max_acceleration) == (4.5, 35.0)
    assert servo.max_jerk == pytest.approx(35.0 / 0.015)
    assert servo.controller_poles_hz == (-100.0, -30.0, -80.0)
    assert plant.end_stop_min < servo.travel_min < servo.travel_max < plant.end_stop_max


@pytest.mark.parametrize('name', RIGS)
def test_shipped_belief_equals_the_truth(name):
    """As shipped, the servo believes the rig's mass, Kf, limit, friction (mismatch: an edit)."""
    rig = load_rig(rig_file(name))
    plant, servo = rig.plant, rig.servo
    assert servo.mass == plant.mass
    assert servo.force_constant == plant.force_constant
    assert servo.current_limit == plant.peak_current
    assert servo.encoder_resolution == plant.encoder_resolution
    for field in (
        'friction_coulomb_positive',
        'friction_coulomb_negative',
        'friction_viscous_positive',
        'friction_viscous_negative',
    ):
        assert getattr(servo, field) == getattr(plant, field)


@pytest.mark.parametrize('name', RIGS)
def test_commented_alternatives_in_the_rig_files_are_valid(name, tmp_path):
    """Uncommenting every documented alternative ("# name: value") still gives a valid rig."""
    lines, uncommented = [], 0
    for line in rig_file(name).read_text(encoding='utf-8').splitlines():
        match = COMMENTED_PARAMETER.match(line)
        if match:
            indent, key, value, _ = match.groups()
            line = f'{indent}{key}: {value}'
            uncommented += 1
        lines.append(line)
    assert uncommented >= 2
    path = tmp_path / f'{name}.yaml'
    path.write_text('\n'.join(lines) + '\n', encoding='utf-8')
    yaml.safe_load(path.read_text(encoding='utf-8'))
    load_rig(path)
