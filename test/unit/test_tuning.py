"""The tuning script's maps between search points and servo settings, and its penalty
(tpsys_host.tuning; the searches themselves run minutes and are not run here)."""

from __future__ import annotations

import argparse
import ast
import math

import pytest

from tpsys_host import beyond, tuning

MOVING_KEYS = (
    'kalman_force_noise',
    'kalman_disturbance_noise',
    'kalman_measurement_noise',
    'kalman_acceleration_noise',
    'controller_poles_hz',
)


def test_the_chosen_moving_set_is_its_own_point():
    """point_of() and settings_of() invert each other on the chosen settings (to
    the four digits settings_of() keeps), and the point is inside SPACE_MOVING."""
    chosen = beyond.chosen()
    point = tuning.point_of(chosen, tuning.SPACE_MOVING)
    assert set(point) == set(tuning.SPACE_MOVING)
    for name, (low, high) in tuning.SPACE_MOVING.items():
        assert low - 1e-9 <= point[name] <= high + 1e-9, name
    again = tuning.settings_of(point, chosen)
    for key in MOVING_KEYS:
        assert again[key] == pytest.approx(chosen[key], rel=1e-3), key


def test_the_chosen_standstill_set_is_its_own_point():
    chosen = beyond.chosen()
    point = tuning.point_of(chosen, tuning.SPACE_STANDSTILL, 'standstill_poles_hz')
    again = tuning.standstill_settings_of(point, chosen)
    for key in (
        'standstill_poles_hz',
        'standstill_kalman_force_noise',
        'standstill_kalman_disturbance_noise',
        'standstill_kalman_measurement_noise',
        'standstill_blend_time',
    ):
        assert again[key] == pytest.approx(chosen[key], rel=1e-3), key


def test_a_point_without_the_measurement_noise_takes_the_servos_default():
    settings = dict(beyond.chosen())
    del settings['kalman_measurement_noise']
    point = tuning.point_of(settings, tuning.SPACE_MOVING)
    assert 10.0 ** point['kalman_measurement_noise'] == pytest.approx(0.5e-6 / math.sqrt(12.0))


def test_penalty_is_zero_within_the_specification_and_grows_past_it():
    within = [(beyond.SPEC_UM, beyond.SPEC_UM, beyond.SPEC_MS)] * 6
    assert tuning.penalty(within, 0.05, 0.05) == 0.0
    late = [(1.0, 1.0, 2.0 * beyond.SPEC_MS)] + within[1:]
    assert tuning.penalty(late, 0.05, 0.05) == pytest.approx(1.0)
    never = [(1.0, 1.0, math.nan)] + within[1:]
    assert tuning.penalty(never, 0.05, 0.05) == pytest.approx(4.0)
    assert tuning.penalty(within, 0.1, 0.05) == pytest.approx(4.0)  # twice the ripple
    assert tuning.penalty([(math.nan, 1.0, 1.0)] + within[1:], 0.05, 0.05) == 100.0


def test_the_search_improves_a_seeded_bowl(capsys):
    """The (1+1) evolution strategy on a bowl with its minimum inside the space: from
    the space's middle it ends much nearer the minimum (printed as the best point)."""
    space = {'a': (0.0, 1.0), 'b': (0.0, 1.0)}
    bottom = {'a': 0.8, 'b': 0.3}

    def score_of(settings: dict, _: object) -> float:
        return sum((settings[name] - bottom[name]) ** 2 for name in space)

    args = argparse.Namespace(seed=1, evaluations=60)
    tuning._search(args, space, None, dict, score_of, None)
    lines = capsys.readouterr().out.splitlines()
    start = float(lines[0].split()[1])
    best = ast.literal_eval(lines[-1].split(':', 1)[1].strip())
    assert start == pytest.approx(0.09 + 0.04)
    assert score_of(best, None) < 0.01 * start


def test_the_modes_exclude_each_other():
    with pytest.raises(SystemExit):
        tuning.main(['--moving', '--standstill', '--evaluations', '0'])
