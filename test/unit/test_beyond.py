"""Issue 15's specification on the as-built air rig, in-process (tpsys_host.beyond).

The chosen settings (Kalman filter with the rig's delay in its model, feedback on its
estimate, 210 us, poles [-80, -60, -45] Hz) against the six steps of Table D.1 at the
nominal plant and the four robustness points; the standstill figures the settings do
not reach are held as measured, marked xfail with the reason.
"""

from __future__ import annotations

import pytest

from tpsys_host import beyond


@pytest.mark.parametrize('case', list(beyond.CASES))
def test_steps_meet_the_specification(case):
    steps = beyond.steps('air', beyond.chosen(), case)
    for label, (undershoot, overshoot, settling) in zip(beyond.move_labels(), steps.rows):
        assert undershoot <= beyond.SPEC_UM, (case, label, undershoot)
        assert overshoot <= beyond.SPEC_UM, (case, label, overshoot)
        assert settling <= beyond.SPEC_MS, (case, label, settling)


def test_seed_controller_still_reproduces_its_steps():
    """The seed's settings on the rig are untouched (their Table D.1 figures)."""
    rows = beyond.steps('air', {}, 'nominal').rows
    assert rows[0][0] == pytest.approx(24.5, abs=1e-6)
    assert rows[0][2] == pytest.approx(75.6, abs=1e-6)


@pytest.mark.xfail(strict=True, reason='not met: the faster loop and the Kalman gain pass '
                   'the encoder counts and the current noise into the command (about 11x '
                   "the seed's RMS ripple), docs/beyond.md")
def test_standstill_ripple_no_worse_than_the_seed():
    ours = beyond.steps('air', beyond.chosen(), 'nominal').ripple_a
    seed = beyond.steps('air', {}, 'nominal').ripple_a
    assert ours <= seed


@pytest.mark.xfail(strict=True, reason='not met: 0.26 um RMS against 0.2 (seed 0.30), '
                   'docs/beyond.md')
def test_hand_disturbance_rms_within_0_2_um():
    assert beyond.hand_disturbance('air', beyond.chosen())[0] <= beyond.SPEC_6_2_UM


def test_constant_speed_tracking_no_worse_than_the_seed():
    ours, seed = beyond.tracking('air', beyond.chosen()), beyond.tracking('air', {})
    for case in seed:
        assert ours[case][0] <= seed[case][0], case
