"""Issue 15's specification on the as-built rigs, in-process (tpsys_host.beyond).

Our settings (tpsys_host.beyond.ours: the Kalman filter with the rig's delay in its
model at 210 us, each rig's moving set, and the standstill settings it blends to once in
position, the wagon's accelerometer fused there and, on the ball rig, while moving too)
against the six steps of Table D.1 at the nominal plant and the four robustness points
on the five noise realisations tuned on and five held out, the standstill current
ripple and Table 6.2's hand disturbance against the seed's on five noise realisations,
and the constant-speed tracking.  What is not met is stated in
docs/beyond.md, not held here.
"""

from __future__ import annotations

import pytest

from tpsys_host import beyond
from tpsys_host.rigs import scenario_file
from ywagon_common.parameters import load_yaml


@pytest.fixture(scope='module')
def seed_air():
    return beyond.steps('air', {}, 'nominal')


@pytest.mark.parametrize('noise_seed', beyond.NOISE_SEEDS + beyond.HELD_OUT_NOISE_SEEDS)
@pytest.mark.parametrize('case', list(beyond.CASES))
def test_steps_meet_the_specification(case, noise_seed):
    """At every point, on the noise realisations tuned on and on five held out:
    settling to +-1 um is the last passage of a noisy error, so one realisation could
    pass by luck."""
    steps = beyond.steps('air', beyond.ours('air'), case, noise_seed)
    for label, (undershoot, overshoot, settling) in zip(beyond.move_labels(), steps.rows):
        assert undershoot <= beyond.SPEC_UM, (case, label, undershoot)
        assert overshoot <= beyond.SPEC_UM, (case, label, overshoot)
        assert settling <= beyond.SPEC_MS, (case, label, settling)


@pytest.mark.parametrize('scale_error', [-0.02, 0.0])
def test_steps_meet_the_specification_with_another_sensitivity_error(scale_error):
    """The filter is not told the sensor's 2 % sensitivity error: the other sign and
    none hold the steps at the points where the margin is least."""
    sensor = dict(beyond.ACCELEROMETER, accelerometer_scale_error=scale_error)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(beyond, 'ACCELEROMETER', sensor)
        for case in ('mass+20', 'kf-10'):
            steps = beyond.steps('air', beyond.ours('air'), case)
            assert steps.meets(), (case, steps.rows)


SCENARIOS = {'air': 'beyond_steps', 'ball': 'beyond_steps_ball'}


@pytest.mark.parametrize('name', sorted(beyond.AS_BUILT))
def test_the_beyond_steps_scenario_is_ours_with_the_specification(name):
    """scenarios/beyond_steps.yaml (air) and beyond_steps_ball.yaml, for a user's run
    through the graph: the document the rig's figures come from, each step expecting the
    specification."""
    document = load_yaml(scenario_file(SCENARIOS[name]))
    moves = [{k: v for k, v in move.items() if k != 'expect'} for move in document['moves']]
    assert dict(document, moves=moves) == beyond.steps_experiment(name, beyond.ours(name)).document
    spec = {
        'undershoot_um': beyond.SPEC_UM,
        'overshoot_um': beyond.SPEC_UM,
        'settling_ms': beyond.SPEC_MS,
    }
    assert [move.get('expect') for move in document['moves']] == [None] + [spec] * 6


def test_seed_controller_still_reproduces_its_steps(seed_air):
    """The seed's settings on the rig are untouched (their Table D.1 figures)."""
    assert seed_air.rows[0][0] == pytest.approx(22.5, abs=1e-6)
    assert seed_air.rows[0][2] == pytest.approx(73.92, abs=1e-6)


@pytest.mark.parametrize('noise_seed', beyond.NOISE_SEEDS + beyond.HELD_OUT_NOISE_SEEDS)
def test_standstill_ripple_no_worse_than_the_seed(noise_seed):
    """On the noise realisations tuned on and on five held out (a set that holds the
    ripple only where it was tuned is overfitted: docs/beyond.md)."""
    ours = beyond.steps('air', beyond.ours('air'), 'nominal', noise_seed)
    assert ours.ripple_a <= beyond.steps('air', {}, 'nominal', noise_seed).ripple_a


@pytest.mark.parametrize('noise_seed', beyond.NOISE_SEEDS)
def test_hand_disturbance_rms_within_0_2_um(noise_seed):
    rms, _ = beyond.hand_disturbance('air', beyond.ours('air'), noise_seed)
    assert rms <= beyond.SPEC_6_2_UM


def test_without_the_accelerometer_table_6_2_misses_on_some_noise_realisation():
    """The ablation's point: the encoder-only settings miss Table 6.2's 0.2 um on some
    noise realisation (with the retuned moving set of 2026-12-22 on all five, by 0.5-10 %);
    fusing the accelerometer at standstill is what holds it on all
    (test_hand_disturbance_rms_within_0_2_um)."""
    encoder_only = beyond.encoder_only(beyond.ours('air'))
    found = [beyond.hand_disturbance('air', encoder_only, n)[0] for n in beyond.NOISE_SEEDS]
    assert beyond.SPEC_6_2_UM < max(found), found


def test_constant_speed_tracking_no_worse_than_the_seed():
    ours, seed = beyond.tracking('air', beyond.ours('air')), beyond.tracking('air', {})
    for case in seed:
        assert ours[case][0] <= seed[case][0], case


def test_without_the_standstill_settings_the_ripple_is_the_moving_sets(seed_air):
    """The ablation's point: the moving set alone holds the wagon with several times the
    seed's ripple; the standstill settings are what brings it below."""
    moving = {
        key: value for key, value in beyond.ours('air').items() if not key.startswith('standstill')
    }
    assert beyond.steps('air', moving, 'nominal').ripple_a > 3.0 * seed_air.ripple_a


@pytest.mark.parametrize('noise_seed', beyond.NOISE_SEEDS)
@pytest.mark.parametrize('case', list(beyond.CASES))
def test_ball_steps_meet_the_specification(case, noise_seed):
    steps = beyond.steps('ball', beyond.ours('ball'), case, noise_seed)
    assert steps.meets(), (case, noise_seed, steps.rows)


def test_ball_accelerometer_trusted_while_moving_is_what_holds_mass_minus_20():
    """The ball rig's own tuning: with the air rig's trust (the accelerometer hardly
    trusted while moving) a step at mass -20 % settles in over 25 ms on some noise
    realisation."""
    airs_trust = dict(
        beyond.ours('ball'), kalman_acceleration_noise=beyond.CHOSEN['kalman_acceleration_noise']
    )
    assert not all(
        beyond.steps('ball', airs_trust, 'mass-20', seed).meets() for seed in beyond.NOISE_SEEDS
    )


def test_the_air_rigs_settings_do_not_hold_the_ball_at_mass_minus_20():
    """With the air rig's settings as a whole (its moving set and its trust in the
    accelerometer) the lighter ball wagon's loop hunts: no step settles within the
    specification's time (NaN: never)."""
    rows = beyond.steps('ball', beyond.chosen(), 'mass-20').rows
    assert all(not settling <= beyond.SPEC_MS for _, _, settling in rows), rows


def test_the_balls_own_moving_set_tracks_it_better_than_the_air_rigs():
    """Why the ball keeps its own moving set (beyond.BALL_MOVING): with the air rig's (and
    the ball's trust in the accelerometer) it tracks worse at every speed, though still
    better than its seed."""
    airs_moving = dict(
        beyond.ours('ball'), **{key: beyond.CHOSEN[key] for key in beyond.BALL_MOVING}
    )
    seed, airs = beyond.tracking('ball', {}), beyond.tracking('ball', airs_moving)
    ours = beyond.tracking('ball', beyond.ours('ball'))
    for case in seed:
        assert ours[case][0] < airs[case][0] < seed[case][0], case


def test_ball_rig_no_worse_than_its_seed_but_for_the_overshoot():
    """The ball rig with the same options: undershoot, settling, ripple, Table 6.2 and
    tracking no worse than its seed's at the nominal point.  The overshoot is 1 um (two
    counts) where the seed's is 0-0.5 um (docs/beyond.md says why)."""
    ours = beyond.figures('ball', beyond.ours('ball'), ('nominal',))
    seed = beyond.figures('ball', {}, ('nominal',))
    verdict = beyond.no_worse(ours, seed)
    assert {key for key, good in verdict.items() if not good} == {'overshoot'}


def test_ball_seed_parks_short_where_ours_parks_on_the_target():
    """Where the ball's seed controller overshoots less, it sticks short: over the holds
    its reading is off by most of a count (0.5 um) after four of the six steps, where
    ours is within a tenth of one after each."""
    seed = beyond.steps('ball', {}, 'nominal')
    ours = beyond.steps('ball', beyond.ours('ball'), 'nominal')
    assert sum(parked > 0.3 for parked in seed.parked_um) >= 4, seed.parked_um
    assert max(ours.parked_um) < 0.05, ours.parked_um


def test_report_section_markdown_and_entries():
    """The report's section from report_section()'s document: one table row per point
    and controller, the standstill and tracking rows, the ablation."""
    rows = [(1.0, 2.0, 3.0)] * 6
    entries = [
        {
            'rig': 'air',
            'controller': controller,
            'case': case,
            'move': label,
            'undershoot_um': u,
            'overshoot_um': o,
            'settling_ms': s,
            'parked_um': 0.25 if controller == 'seed' else 0.0,
        }
        for controller in ('seed', 'ours')
        for case in beyond.CASES
        for label, (u, o, s) in zip(beyond.move_labels(), rows)
    ]
    section = {
        'beyond': entries,
        'beyond_wall_time_s': 1.0,
        'beyond_standstill': [
            {
                'rig': 'air',
                'controller': c,
                'ripple_a': 0.05,
                'hand_rms_um': 0.2,
                'hand_peak_um': 0.5,
                'noise_seeds': [1, 2],
                'ripple_a_per_noise_seed': [0.05, 0.07],
                'hand_rms_um_per_noise_seed': [0.2, 0.3],
            }
            for c in ('seed', 'ours')
        ],
        'beyond_tracking': [
            {'rig': 'air', 'controller': c, 'case': '2 m/s', 'rms_um': 1.0, 'peak_um': 2.0}
            for c in ('seed', 'ours')
        ],
        'beyond_verdicts': {
            'air': {'meets': {'steps': True}, 'no_worse_than_seed': {'ripple': False}}
        },
        'beyond_ablation': {
            'air': [
                {
                    'step': 'seed controller',
                    'undershoot_um': 1.0,
                    'overshoot_um': 2.0,
                    'settling_ms': 3.0,
                    'ripple_a': 0.05,
                    'hand_rms_um': 0.2,
                    'tracking_rms_um': 1.0,
                },
                {'step': 'broken', 'error': 'unstable'},
            ]
        },
    }
    text = '\n'.join(beyond.markdown(section))
    assert text.count('1.0/2.0/3.0') == 60  # ten rows (five points, two controllers)
    assert '| mass+20 | seed |' in text and 'ripple **no**' in text
    assert '| broken | refused: unstable |' in text
    assert '[um] | 0.25 0.25 0.25 0.25 0.25 0.25 | 0.00 0.00 0.00 0.00 0.00 0.00 |' in text
    assert '| Table 6.2 RMS [um], noise seeds 1, 2: mean (min-max) | 0.250 (0.200-0.300) |' in text


def _stand_in(run: beyond.Run):
    """A result of run's kind (no simulation), for the section's bookkeeping."""
    if run.figure == 'steps':
        return beyond.Steps([(1.0, 2.0, 3.0)] * len(beyond.move_labels()), 0.05, [0.0] * 6)
    if run.figure == 'hand':
        return (0.1, 0.5)
    return {'2 m/s': (1.0, 2.0), '0.5 m/s': (1.0, 2.0), '0.1 m/s': (1.0, 2.0)}


@pytest.mark.parametrize('name', list(beyond.AS_BUILT))
def test_section_runs_are_the_runs_the_section_reads(name):
    """The report runs section_runs() on its pool before _rig_section reads them: the
    two must name the same runs, each once."""
    read = []

    def outcome(run):
        read.append(run)
        return _stand_in(run)

    beyond._rig_section(name, outcome)
    planned = beyond.section_runs(name)
    assert len(planned) == len(set(planned))
    assert set(read) == set(planned)
    # the seed's nominal steps are the ablation's first row, ours' its last: run once
    assert len(planned) < len(read)


def test_a_run_that_fails_is_an_ablation_row_and_an_error_elsewhere():
    def outcome(run):
        failing = run.figure == 'hand' and dict(run.servo).get('sample_period') is not None
        return RuntimeError('unstable') if failing else _stand_in(run)

    rows = beyond.ablation('air', outcome)
    assert rows[0]['step'] == 'seed controller' and 'error' not in rows[0]
    assert [row['error'] for row in rows[1:]] == ['unstable'] * (len(rows) - 1)
    with pytest.raises(RuntimeError, match='unstable'):
        beyond._rig_section('air', outcome)


def test_run_keeps_the_settings_it_is_given():
    servo = beyond.ours('ball')
    run = beyond.Run.of('steps', 'ball', servo, 'kf-10', 3)
    assert run.settings() == servo
    assert hash(run) == hash(
        beyond.Run.of('steps', 'ball', dict(reversed(servo.items())), 'kf-10', 3)
    )
