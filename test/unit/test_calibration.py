"""The as-built rigs' unknowns, their mapping onto the plant, the overlays the fit writes,
and the band rule the report judges cells by (pure: no rclpy)."""

from __future__ import annotations

import math
import re
from dataclasses import asdict

import pytest
from hypothesis import given, strategies as st

from tpsys_host import calibration as cal
from tpsys_host.rigs import load_rig, rig_file
from tpsys_host.thesis import band, in_band, within_factor


@pytest.fixture(scope='module')
def ideal():
    return cal.ideal_rigs()


def overlay_values(rig: str) -> dict[str, float]:
    """The unknowns' values written in one as-built overlay's header."""
    values = {}
    text = rig_file(cal.AS_BUILT_RIGS[rig]).read_text(encoding='utf-8')
    for line in text.splitlines():
        parts = line.split()
        if len(parts) >= 4 and parts[0] == '#' and parts[2] == '=':
            values[parts[1]] = float(parts[3])
    return values


# ------------------------------------------------------------------ band rule
def test_band_is_the_looser_of_thirty_percent_and_the_absolute_slack():
    assert band(26, 'D.1 um') == pytest.approx(7.8)
    assert band(6, 'D.1 um') == 3.0
    assert band(100, 'D.1 ms') == pytest.approx(30.0)
    assert band(13, 'D.1 ms') == 10.0
    assert band(0.69, '5.x um') == 0.5
    assert in_band(26, 33.8, 'D.1 um') and not in_band(26, 33.9, 'D.1 um')
    assert not in_band(26, math.nan, 'D.1 um')
    # two encoder counts off a target that is not a whole count: on the band's edge
    assert in_band(1.5, 0.9999999999871223, '5.x um')
    assert not in_band(1.5, 0.999, '5.x um')


def test_held_out_figures_are_compared_within_a_factor_of_two():
    assert within_factor(0.44, 0.22) and within_factor(0.44, 0.88)
    assert not within_factor(0.44, 0.21) and not within_factor(0.44, 0.89)
    assert not within_factor(0.44, math.nan)
    # one encoder count off a target that is not a whole count: on the factor's edge
    assert within_factor(1.0, 0.4999999999871223) and within_factor(0.25, 0.5000000000129)
    assert not within_factor(1.0, 0.499)


# ------------------------------------------------------------------ unknowns
@given(st.sampled_from(cal.UNKNOWNS), st.floats(0.0, 1.0))
def test_value_at_stays_in_the_bound_and_inverts(unknown, fraction):
    value = unknown.value_at(fraction)
    assert unknown.low <= value <= unknown.high
    if unknown.integer:
        assert value == round(value)
    else:
        assert unknown.fraction_of(value) == pytest.approx(fraction, abs=1e-9)


def test_every_unknown_has_a_bound_a_reason_and_one_source_in_the_ablation():
    from tpsys_host.report import SOURCES

    for unknown in cal.UNKNOWNS:
        assert unknown.low < unknown.high and unknown.reason, unknown.name
        assert set(unknown.rigs) <= {'air', 'ball'} and unknown.rigs, unknown.name
        assert sum(unknown.name in names for names in SOURCES.values()) == 1, unknown.name


def test_force_factors_scale_the_motor_and_what_was_identified_through_it(ideal):
    air = ideal['air'].plant
    values = {'motor_force_factor': 0.9, 'flying_height_force_factor': 0.8}
    plant = cal.plant_values(values, 'air', air)
    assert plant['force_constant'] == pytest.approx(air.force_constant * 0.72)
    assert plant['peak_force'] == pytest.approx(air.peak_force * 0.72)
    # friction and cogging were identified as current x the data sheet's force constant
    # on the rig as it was: their true force scales with the true constant
    assert plant['friction_coulomb_positive'] == pytest.approx(
        air.friction_coulomb_positive * 0.72
    )
    assert plant['cogging_amplitudes'] == pytest.approx([a * 0.72 for a in air.cogging_amplitudes])
    # the magnetic attraction falls with the square of the field across the gap
    assert plant['magnetic_attraction'] == pytest.approx(air.magnetic_attraction * 0.64)


def test_unknowns_of_the_other_rig_leave_a_plant_alone(ideal):
    ball = ideal['ball'].plant
    plant = cal.plant_values(
        {'flying_height_force_factor': 0.7, 'bearing_mount_stiffness': 1e5}, 'ball', ball
    )
    assert plant == {}


def test_cmot_delay_maps_to_whole_periods_of_the_plant(ideal):
    plant = cal.plant_values({'cmot_delay_periods': 2.96}, 'air', ideal['air'].plant)
    assert plant['output_delay_periods'] == 3


def test_overlay_text_round_trips_its_values(tmp_path, ideal):
    values = {u.name: u.value_at(0.37) for u in cal.UNKNOWNS}
    for rig, name in cal.AS_BUILT_RIGS.items():
        (tmp_path / f'{name}.yaml').write_text(cal.overlay_text(rig, values, 0.5))
    read = cal.values_of_overlays(tmp_path)
    assert read.keys() == values.keys()
    for name, value in values.items():
        assert read[name] == pytest.approx(value, rel=1e-5), name


def test_missing_overlays_read_as_none(tmp_path):
    assert cal.values_of_overlays(tmp_path) is None


def test_cell_loss_is_zero_on_the_thesis_and_bounded_for_a_run_that_never_settled():
    assert cal.cell_loss(26, 26, 'D.1 um') == 0.0
    assert cal.cell_loss(26, 26 + 7.8, 'D.1 um') == pytest.approx(math.log(2.0))
    assert cal.cell_loss(100, math.nan, 'D.1 ms') == pytest.approx(math.log(10.0))


def test_robustness_draws_run_on_the_one_realisation_or_on_fresh_ones():
    assert [cal.draw_noise_seed(i, (1,)) for i in range(3)] == [1, 1, 1]
    assert [cal.draw_noise_seed(i, (1, 2, 3, 4)) for i in range(3)] == [5, 6, 7]


# ------------------------------------------------------------------ the installed overlays
def test_installed_overlays_give_the_objective_they_were_written_with(ideal):
    """The installed values give the objective their header states, judged with the
    settings it names (the fit judges what it writes); the rigs' own noise realisation
    is the one the default objective judges."""
    header = rig_file(cal.AS_BUILT_RIGS['air']).read_text(encoding='utf-8')
    match = re.search(r'objective (\S+) \(--noise-seeds (\S+) --robust-draws (\d+)\)', header)
    assert match, header[:400]
    written, seeds, draws = float(match[1]), match[2], int(match[3])
    noise_seeds = tuple(int(seed) for seed in seeds.split(','))
    values = cal.values_of_overlays(rig_file(cal.AS_BUILT_RIGS['air']).parent)
    loss = cal.objective(values, ideal, draws=draws, noise_seeds=noise_seeds)
    assert round(loss, 4) == written
    assert ideal['air'].plant.noise_seed == ideal['ball'].plant.noise_seed == cal.NOISE_SEEDS[0]


def test_fit_refuses_noise_seeds_it_cannot_run():
    for text in ('1,1', '-1', '1,x'):
        with pytest.raises(SystemExit):
            cal.main(['--output-dir', '/nonexistent', '--noise-seeds', text])


@pytest.mark.parametrize('rig', ['air', 'ball'])
def test_as_built_rig_keeps_the_seeds_servo_and_changes_only_the_plant(rig, ideal):
    built = load_rig(rig_file(cal.AS_BUILT_RIGS[rig]))
    assert built.servo == ideal[rig].servo
    assert built.servo_loop == ideal[rig].servo_loop
    assert built.plant != ideal[rig].plant


@pytest.mark.parametrize('rig', ['air', 'ball'])
def test_as_built_plant_is_what_its_written_values_give(rig, ideal):
    built = load_rig(rig_file(cal.AS_BUILT_RIGS[rig]))
    expected = cal.as_built_rig(ideal[rig], rig, overlay_values(rig)).plant
    for name, value in asdict(expected).items():
        if isinstance(value, (str, bool)):
            assert getattr(built.plant, name) == value, name
        else:
            assert getattr(built.plant, name) == pytest.approx(value, rel=1e-5), name


def test_another_noise_realisation_changes_only_the_noise_seed(ideal):
    values = overlay_values('air')
    own = cal.as_built_rig(ideal['air'], 'air', values)
    other = cal.as_built_rig(ideal['air'], 'air', values, noise_seed=7)
    assert own.plant.noise_seed != 7
    assert other.plant.noise_seed == 7
    assert asdict(other.plant) == {**asdict(own.plant), 'noise_seed': 7}
    assert other.servo == own.servo


def test_hardware_both_rigs_share_takes_one_value():
    air, ball = overlay_values('air'), overlay_values('ball')
    shared = [u.name for u in cal.UNKNOWNS if set(u.rigs) == {'air', 'ball'}]
    assert shared
    for name in shared:
        assert air[name] == ball[name], name
    for unknown in cal.UNKNOWNS:
        for rig, values in (('air', air), ('ball', ball)):
            assert (unknown.name in values) == (rig in unknown.rigs), unknown.name
            if unknown.name in values:
                assert unknown.low <= values[unknown.name] <= unknown.high, unknown.name


# ------------------------------------------------------------------ the Kf mix-up (Sec. 6)
def _ball_steps_with_believed_force_constant(factor: float) -> list[dict]:
    from dataclasses import replace

    from tpsys_host import experiments as ex

    rig = load_rig(rig_file('ball_y'))
    servo = replace(rig.servo, force_constant=rig.servo.force_constant * factor)
    steps = next(e for e in ex.experiments(cal.IDEAL_RIGS) if e.name == 'steps_ball')
    return ex.run_in_process(steps, replace(rig, servo=servo)).moves[1:7]


def test_kf_mix_up_read_as_peak_to_peak_would_have_left_the_rig_unusable():
    """believed/true = 1/(2 sqrt 2) (a p-p current, which Table 2.1 does not give): the
    loop is 2.8x too stiff, the current saturates and no step settles -- not a rig the
    thesis could compare with the MY100 (Sec. 4.1).  1/sqrt 2 (N/A_pk where the drive
    takes A_rms) overshoots by about 13 um and settles (docs/calibration.md)."""
    literal = _ball_steps_with_believed_force_constant(1.0 / (2.0 * math.sqrt(2.0)))
    assert all(math.isnan(move['settling_time']) for move in literal)
    coherent = _ball_steps_with_believed_force_constant(1.0 / math.sqrt(2.0))
    assert all(move['settling_time'] < 0.05 for move in coherent)
    assert all(move['overshoot'] > 10e-6 for move in coherent[:4])
