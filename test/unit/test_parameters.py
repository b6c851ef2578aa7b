"""Unit tests of parameter validation, parameter files, rig files and the time base (no rclpy)."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from tpsys_host.rigs import RIGS, load_rig, rig_file, share_directory
from ywagon_common.parameters import (
    ParameterError,
    build_config,
    coerce_value,
    load_parameters_file,
    parameter_fields,
)
from ywagon_common.timebase import TimeBase
from ywagon_plant.config import PlantConfig
from ywagon_servo.config import ServoConfig


def spec_of(config_cls: type, name: str):
    """(default, spec) of one field of a configuration class."""
    for field_name, default, spec in parameter_fields(config_cls):
        if field_name == name:
            return default, spec
    raise KeyError(name)


def coerce(config_cls: type, name: str, value):
    """coerce_value for a named field of a configuration class."""
    default, spec = spec_of(config_cls, name)
    return coerce_value(name, value, default, spec)


# --- coerce_value ------------------------------------------------------------------------


def test_out_of_range_float_names_parameter_value_and_range():
    """mass = -3.0 is rejected with the name, the value and '[0.1, 500]' in the message."""
    with pytest.raises(ParameterError) as caught:
        coerce(PlantConfig, 'mass', -3.0)
    message = str(caught.value)
    assert 'mass' in message and '-3.0' in message and '[0.1, 500]' in message
    assert caught.value.name == 'mass'
    assert caught.value.value == -3.0


@pytest.mark.parametrize('value', [0.1, 500.0, 30.0])
def test_float_range_is_inclusive(value):
    """The range limits themselves are allowed."""
    assert coerce(PlantConfig, 'mass', value) == value


def test_above_maximum_is_rejected():
    """mass = 500.5 exceeds the 500 kg maximum."""
    with pytest.raises(ParameterError, match='500'):
        coerce(PlantConfig, 'mass', 500.5)


def test_int_is_accepted_for_float():
    """An integer for a float parameter becomes a float."""
    value = coerce(PlantConfig, 'mass', 40)
    assert value == 40.0 and type(value) is float


@pytest.mark.parametrize('value', [True, False])
def test_bool_is_rejected_for_float(value):
    """true/false is not a number for a float parameter."""
    with pytest.raises(ParameterError, match='mass'):
        coerce(PlantConfig, 'mass', value)


@pytest.mark.parametrize('value', [True, 20.0, '20'])
def test_int_parameter_wants_an_integer(value):
    """substeps rejects bool, float and string values."""
    with pytest.raises(ParameterError, match='substeps'):
        coerce(PlantConfig, 'substeps', value)


def test_int_parameter_range():
    """substeps = 0 is below the minimum of 1; 1000 is allowed."""
    assert coerce(PlantConfig, 'substeps', 1000) == 1000
    with pytest.raises(ParameterError, match=r'\[1, 1000\]'):
        coerce(PlantConfig, 'substeps', 0)


def test_choice_outside_choices_lists_the_choices():
    """friction_model = 'coulomb' is rejected and the message lists both choices."""
    with pytest.raises(ParameterError) as caught:
        coerce(PlantConfig, 'friction_model', 'coulomb')
    message = str(caught.value)
    assert 'friction_model' in message and 'coulomb' in message
    assert "'smooth'" in message and "'stick_slip'" in message
    assert coerce(PlantConfig, 'friction_model', 'stick_slip') == 'stick_slip'


def test_string_parameter_rejects_a_number():
    """A number is not a string choice."""
    with pytest.raises(ParameterError, match='friction_model'):
        coerce(PlantConfig, 'friction_model', 1)


def test_array_is_converted_to_a_tuple_of_floats():
    """A list of ints for an array parameter becomes a tuple of floats."""
    value = coerce(PlantConfig, 'cogging_amplitudes', [5, 6.5])
    assert value == (5.0, 6.5)
    assert all(type(item) is float for item in value)


@pytest.mark.parametrize(
    'config_cls, name, value',
    [
        (PlantConfig, 'cogging_amplitudes', [1.0] * 17),  # max_length 16
        (ServoConfig, 'controller_poles_hz', [-70.0, -50.0]),  # exactly 3
        (ServoConfig, 'controller_poles_hz', [-70.0, -50.0, -40.0, -30.0]),
        (ServoConfig, 'observer_poles_hz', [-100.0]),  # exactly 2
    ],
)
def test_array_length_is_checked(config_cls, name, value):
    """Too short or too long arrays are rejected with the allowed length."""
    with pytest.raises(ParameterError, match='elements') as caught:
        coerce(config_cls, name, value)
    assert caught.value.name == name


@pytest.mark.parametrize(
    'config_cls, name, value',
    [
        (PlantConfig, 'cogging_amplitudes', [5.0, -1.0]),  # amplitudes >= 0
        (ServoConfig, 'controller_poles_hz', [-70.0, 50.0, -40.0]),  # poles must be negative
        (PlantConfig, 'cogging_harmonics', [1.0, True]),  # no bools
        (PlantConfig, 'cogging_harmonics', [1.0, 'two']),
        (PlantConfig, 'cogging_phases', [math.nan]),
        (PlantConfig, 'cogging_phases', 1.8),  # not a list
    ],
)
def test_array_elements_are_checked(config_cls, name, value):
    """Every element must be a finite number inside the range."""
    with pytest.raises(ParameterError) as caught:
        coerce(config_cls, name, value)
    assert name in str(caught.value)


@pytest.mark.parametrize('value', [math.nan, math.inf, -math.inf])
def test_non_finite_is_rejected(value):
    """NaN and infinities are rejected even where no range is violated by comparison."""
    with pytest.raises(ParameterError, match='finite'):
        coerce(PlantConfig, 'cogging_phases', [value])
    with pytest.raises(ParameterError, match='mass'):
        coerce(PlantConfig, 'mass', value)


def test_huge_integer_for_float_is_a_parameter_error():
    """An integer beyond the float range is rejected with ParameterError."""
    with pytest.raises(ParameterError, match='mass'):
        coerce(PlantConfig, 'mass', 10**400)


# --- build_config ------------------------------------------------------------------------


def test_build_config_uses_defaults_and_values():
    """Given values override the defaults; the rest keep their defaults."""
    config = build_config(PlantConfig, {'mass': 40, 'friction_model': 'stick_slip'})
    assert config.mass == 40.0
    assert config.friction_model == 'stick_slip'
    assert config.force_constant == PlantConfig().force_constant


def test_unknown_parameter_is_rejected():
    """A misspelled name is an error naming it (unless ignore_unknown)."""
    with pytest.raises(ParameterError) as caught:
        build_config(PlantConfig, {'mas': 40.0})
    assert caught.value.name == 'mas'
    assert "'mas'" in str(caught.value)
    assert build_config(PlantConfig, {'mas': 40.0}, ignore_unknown=True) == PlantConfig()


def test_build_config_reports_bad_value():
    """A bad value in build_config is reported with its name."""
    with pytest.raises(ParameterError, match='electrical_cycle'):
        build_config(PlantConfig, {'electrical_cycle': 0.0})


@pytest.mark.parametrize(
    'values',
    [
        {'cogging_amplitudes': [5.0, 6.0, 7.0]},
        {'cogging_harmonics': [1.0]},
        {'cogging_phases': []},
    ],
)
def test_cogging_arrays_must_have_equal_lengths(values):
    """cogging_amplitudes, _harmonics and _phases of different lengths are rejected."""
    with pytest.raises(ParameterError) as caught:
        build_config(PlantConfig, values)
    assert caught.value.name in {'cogging_amplitudes', 'cogging_harmonics', 'cogging_phases'}
    message = str(caught.value)
    for name in ('cogging_amplitudes', 'cogging_harmonics', 'cogging_phases'):
        assert name in message


def test_peak_current_below_continuous_is_rejected():
    """peak_current < continuous_current names peak_current."""
    with pytest.raises(ParameterError) as caught:
        build_config(PlantConfig, {'peak_current': 5.0})
    assert caught.value.name == 'peak_current'
    assert 'continuous_current' in str(caught.value)


def test_peak_force_below_knee_force_is_rejected():
    """A peak force below Kf * continuous current names peak_force."""
    with pytest.raises(ParameterError) as caught:
        build_config(PlantConfig, {'peak_force': 300.0})
    assert caught.value.name == 'peak_force'


@pytest.mark.parametrize('position', [-0.01, -0.5, 1.31, 2.0])
def test_initial_position_must_lie_between_end_stops(position):
    """initial_position on or outside the end stops names initial_position."""
    with pytest.raises(ParameterError) as caught:
        build_config(PlantConfig, {'initial_position': position})
    assert caught.value.name == 'initial_position'


def test_cross_field_rules_also_apply_to_replace():
    """dataclasses.replace re-runs the cross-field checks."""
    with pytest.raises(ParameterError, match='initial_position'):
        replace(PlantConfig(), end_stop_max=0.1)


# --- load_parameters_file ----------------------------------------------------------------


def write_yaml(path, document) -> str:
    """Write a YAML document; return the path as text."""
    path.write_text(yaml.safe_dump(document, sort_keys=False), encoding='utf-8')
    return str(path)


def test_parameter_file_sections_merge_from_general_to_specific(tmp_path):
    """'/**', then '/**/plant', then '/ywagon/plant'; other nodes' sections are ignored."""
    path = write_yaml(
        tmp_path / 'rig.yaml',
        {
            '/**': {'ros__parameters': {'sample_period': 1.0e-3, 'mass': 1.0, 'substeps': 5}},
            '/**/plant': {'ros__parameters': {'mass': 2.0, 'force_constant': 10.0}},
            '/ywagon/plant': {'ros__parameters': {'mass': 3.0}},
            '/**/servo': {'ros__parameters': {'mass': 99.0, 'current_limit': 1.0}},
            '/other/plant': {'ros__parameters': {'mass': 77.0}},
        },
    )
    assert load_parameters_file(path, '/ywagon/plant') == {
        'sample_period': 1.0e-3,
        'mass': 3.0,
        'substeps': 5,
        'force_constant': 10.0,
    }
    assert load_parameters_file(path, '/ywagon/servo') == {
        'sample_period': 1.0e-3,
        'mass': 99.0,
        'substeps': 5,
        'current_limit': 1.0,
    }


def test_parameter_file_accepts_name_without_leading_slash(tmp_path):
    """A section 'ywagon/plant' applies to the node /ywagon/plant."""
    path = write_yaml(
        tmp_path / 'rig.yaml',
        {
            '/**': {'ros__parameters': {'mass': 1.0}},
            'ywagon/plant': {'ros__parameters': {'mass': 4.0}},
        },
    )
    assert load_parameters_file(path, '/ywagon/plant') == {'mass': 4.0}


def test_parameter_file_flattens_nested_keys(tmp_path):
    """Nested mappings become dotted names, as ROS does."""
    path = write_yaml(
        tmp_path / 'nested.yaml',
        {
            '/**/plant': {'ros__parameters': {'group': {'a': 1, 'b': {'c': 'x'}}, 'mass': 2.0}},
            '/ywagon/plant': {'ros__parameters': {'group': {'b': {'c': 'y'}}}},
        },
    )
    assert load_parameters_file(path, '/ywagon/plant') == {
        'group.a': 1,
        'group.b.c': 'y',
        'mass': 2.0,
    }


def test_empty_parameter_file_gives_no_values(tmp_path):
    """An empty file or a section without ros__parameters gives nothing."""
    empty = tmp_path / 'empty.yaml'
    empty.write_text('', encoding='utf-8')
    assert load_parameters_file(empty, '/ywagon/plant') == {}
    path = write_yaml(tmp_path / 'bare.yaml', {'/**': {'other': 1}})
    assert load_parameters_file(path, '/ywagon/plant') == {}


def test_parameter_file_precedence_matches_ros_file_order(tmp_path):
    """Sections that match the node are applied in file order, as rclpy does."""
    path = write_yaml(
        tmp_path / 'reversed.yaml',
        {
            '/ywagon/plant': {'ros__parameters': {'mass': 3.0}},
            '/**/plant': {'ros__parameters': {'mass': 2.0, 'force_constant': 10.0}},
            '/**': {'ros__parameters': {'mass': 1.0, 'substeps': 5}},
        },
    )
    assert load_parameters_file(path, '/ywagon/plant')['mass'] == 1.0


# --- rig files ---------------------------------------------------------------------------

INSTALLED_RIGS = sorted(p.stem for p in (share_directory() / 'rigs').glob('*.yaml'))


def test_air_and_ball_rigs_are_installed():
    """The installed share directory holds the air_y and ball_y rig files."""
    assert {'air_y', 'ball_y'} <= set(INSTALLED_RIGS)
    assert rig_file('ball_y').name == 'ball_y.yaml'


@pytest.mark.parametrize('name', INSTALLED_RIGS)
def test_every_installed_rig_loads(name):
    """Each installed rig file builds valid plant and servo configurations."""
    rig = load_rig(rig_file(name))
    assert rig.plant.sample_period == pytest.approx(420e-6, rel=1e-12)
    assert rig.servo.sample_period == rig.plant.sample_period
    assert rig.plant.encoder_resolution == rig.servo.encoder_resolution == 0.5e-6


def test_every_named_rig_is_installed():
    """Every rig named in RIGS has an installed rig file."""
    assert [name for name in RIGS if name not in INSTALLED_RIGS] == []


def test_ball_rig_has_thesis_values():
    """Ball rig (Sec. 4.3, 6): 40 kg, stick-slip, 40 N breakaway, MY100 poles."""
    rig = load_rig(rig_file('ball_y'))
    plant, servo = rig.plant, rig.servo
    assert plant.mass == 40.0
    assert plant.friction_model == 'stick_slip'
    assert plant.friction_breakaway == 40.0
    assert (plant.friction_coulomb_positive, plant.friction_coulomb_negative) == (27.92, 26.34)
    assert (plant.friction_viscous_positive, plant.friction_viscous_negative) == (10.91, 9.87)
    assert plant.cogging_amplitudes == (10.0,)
    assert plant.cogging_phases == (0.5,)
    assert (plant.force_constant, plant.continuous_current) == (38.3, 7.9)
    assert (plant.peak_current, plant.peak_force) == (25.0, 738.0)
    assert servo.mass == 40.0
    assert servo.controller_poles_hz == (-100.0, -30.0, -80.0)
    assert servo.observer_poles_hz == (-100.0, -100.1)


def test_air_rig_has_thesis_values():
    """Air rig (Sec. 2.3, 4.4, 5.6.5): 30 kg, smooth friction Eq. 4.13, poles -70/-50/-40 Hz."""
    rig = load_rig(rig_file('air_y'))
    plant, servo = rig.plant, rig.servo
    assert plant.mass == 30.0
    assert plant.friction_model == 'smooth'
    assert (plant.friction_coulomb_positive, plant.friction_coulomb_negative) == (7.39, 9.74)
    assert (plant.friction_viscous_positive, plant.friction_viscous_negative) == (2.56, 4.54)
    assert plant.cogging_amplitudes == (5.0, 6.0)
    assert plant.cogging_harmonics == (1.0, 2.0)
    assert plant.cogging_phases == (1.8, 2.0)
    assert servo.controller_poles_hz == (-70.0, -50.0, -40.0)


def test_rig_file_with_misspelled_key_is_rejected(tmp_path):
    """'mas: 40' under /**/plant is rejected naming 'mas' (ROS would silently ignore it)."""
    document = yaml.safe_load(rig_file('ball_y').read_text(encoding='utf-8'))
    document['/**/plant']['ros__parameters']['mas'] = 40.0
    path = write_yaml(tmp_path / 'typo.yaml', document)
    with pytest.raises(ParameterError) as caught:
        load_rig(path)
    assert caught.value.name == 'mas'
    assert "'mas'" in str(caught.value)


def test_rig_file_with_servo_only_key_under_plant_is_rejected(tmp_path):
    """A servo parameter (controller_poles_hz) in the plant section is not a plant parameter."""
    document = yaml.safe_load(rig_file('air_y').read_text(encoding='utf-8'))
    document['/**/plant']['ros__parameters']['controller_poles_hz'] = [-1.0, -2.0, -3.0]
    with pytest.raises(ParameterError, match='controller_poles_hz'):
        load_rig(write_yaml(tmp_path / 'mixed.yaml', document))


def test_rig_file_with_bad_value_is_rejected(tmp_path):
    """An out-of-range value in a rig file is rejected naming the parameter."""
    document = yaml.safe_load(rig_file('air_y').read_text(encoding='utf-8'))
    document['/**/plant']['ros__parameters']['mass'] = -3.0
    with pytest.raises(ParameterError, match='mass'):
        load_rig(write_yaml(tmp_path / 'bad.yaml', document))


# --- TimeBase ----------------------------------------------------------------------------


def test_time_base_from_seconds_rounds_to_whole_ns():
    """420e-6 s is 420000 ns; periods are rounded, not truncated, to whole ns."""
    base = TimeBase.from_seconds(420e-6)
    assert base.period_ns == 420_000
    assert base.epoch_ns == 0
    assert TimeBase.from_seconds(420e-6, 1.0).epoch_ns == 1_000_000_000
    # 65e-6 * 1e9 == 64999.99999999999 in floats: rounding, not truncation
    assert TimeBase.from_seconds(65e-6).period_ns == 65_000


def test_time_base_rejects_non_positive_period():
    """A zero or negative period is an error."""
    with pytest.raises(ValueError):
        TimeBase(0)
    with pytest.raises(ValueError):
        TimeBase(-420_000)


@given(
    step=st.integers(min_value=-(10**9), max_value=10**12),
    period_ns=st.integers(min_value=1, max_value=10**7),
    epoch_ns=st.integers(min_value=0, max_value=10**15),
)
def test_time_base_round_trips_exactly(step, period_ns, epoch_ns):
    """step -> time_ns -> step is exact, for the last-at-or-before and first-at-or-after."""
    base = TimeBase(period_ns, epoch_ns)
    t = base.time_ns(step)
    assert t == epoch_ns + step * period_ns
    assert base.step_at(t) == step
    assert base.first_step_at_or_after(t) == step


@given(
    step=st.integers(min_value=-(10**6), max_value=10**9),
    offset=st.integers(min_value=1, max_value=419_999),
)
def test_time_base_between_samples(step, offset):
    """Between two sample instants step_at floors and first_step_at_or_after ceils."""
    base = TimeBase(420_000, 1_000_000_000)
    t = base.time_ns(step) + offset
    assert base.step_at(t) == step
    assert base.first_step_at_or_after(t) == step + 1


@given(
    step=st.integers(min_value=0, max_value=10**9),
    ahead=st.integers(min_value=-(10**9), max_value=10**9),
)
def test_start_step_in_sim_time_is_the_first_instant_at_or_after(step, ahead):
    """In sim time a command's start stamp is on the time base, whatever the step now."""
    base = TimeBase(420_000, 1_000_000_000)
    start_ns = base.time_ns(step) + ahead
    assert base.start_step(start_ns, 7, None) == base.first_step_at_or_after(start_ns)


@pytest.mark.parametrize(
    'ahead_ns, periods',
    [(-5_000_000, 0), (0, 0), (1, 1), (420_000, 1), (420_001, 2), (4_200_000, 10)],
)
def test_start_step_on_the_wall_clock_counts_whole_periods_from_now(ahead_ns, periods):
    """On the wall clock: the current step plus the periods (rounded up) until the stamp,
    none for a stamp already passed."""
    base = TimeBase(420_000, 0)
    now_ns = 123_456_789_000
    assert base.start_step(now_ns + ahead_ns, 500, now_ns) == 500 + periods


def test_time_base_seconds():
    """time(step) is epoch + step * period in seconds."""
    base = TimeBase(420_000, 1_000_000_000)
    assert base.period == 420e-6
    assert base.time(1000) == pytest.approx(1.42, abs=1e-12)
