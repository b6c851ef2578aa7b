"""Issue 15: the servo options beyond the seed, judged on the as-built rigs (no rclpy).

The figures of the specification, in-process: the six steps of Table D.1 (undershoot,
overshoot, settling to +-1 um), the standstill current ripple (RMS of the commanded
current's deviation from its mean over the hold after the last step, from
experiments.STANDSTILL_SETTLE on), the standstill error under Table 6.2's hand
disturbance, at the nominal plant and at the robustness points (plant mass +-20 %,
force constant +-10 %, away from the servo's belief), and the constant-speed tracking
of Tables 5.1-5.3.  The plant stays the as-built rig's; only the servo's settings
change.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import numpy as np

from tpsys_host import experiments as ex
from tpsys_host.rigs import Rig, load_rig, rig_file
from tpsys_host.thesis import CASES as SPEEDS
from tpsys_host.thesis import D1_MOVES
from ywagon_common.parameters import build_config

#: Specification: largest under- and overshoot (um) and settling to +-1 um (ms).
SPEC_UM, SPEC_MS = 8.0, 25.0
#: Table 6.2's standstill RMS error to reach, um.
SPEC_6_2_UM = 0.2
#: The robustness points: the plant's mass and force constant scaled.
CASES = {'nominal': {}, 'mass+20': {'mass': 1.2}, 'mass-20': {'mass': 0.8},
         'kf+10': {'force_constant': 1.1}, 'kf-10': {'force_constant': 0.9}}
AS_BUILT = {'air': 'air_y_as_built', 'ball': 'ball_y_as_built'}
#: The sample period of the beyond settings (Sec. 8.2: half the CMOT's).
BEYOND_PERIOD = 210e-6
#: The CMOT's whole periods and the amplifier as the servo's Kalman filter believes
#: them: two periods (the CMOT's bus and interrupt, Sec. 5.6.4) plus 215 us (the
#: amplifier's delay and current loop) -- a step response's dead time.
CMOT_PERIODS, AMPLIFIER_DELAY = 2, 215e-6
#: Start points of tpsys_host.tuning per sample period (its SPACE); none recorded yet.
SETTINGS_SEARCHED: dict = {}
#: The settings chosen (2026-12-18, by hand around the tuner's space, judged with this
#: module's figures: docs/beyond.md): Kalman noise and poles on top of settings().
CHOSEN = {'kalman_force_noise': 0.5, 'kalman_disturbance_noise': 5.0,
          'controller_poles_hz': [-80.0, -60.0, -45.0]}

_RIGS: dict[str, Rig] = {}


def settings(period: float = BEYOND_PERIOD) -> dict:
    """The beyond servo settings at a sample period (before tuning)."""
    return {'velocity_estimator': 'kalman', 'sample_period': period,
            'kalman_input_delay': CMOT_PERIODS * period + AMPLIFIER_DELAY,
            'position_feedback': 'estimated'}


def chosen(period: float = BEYOND_PERIOD) -> dict:
    """The beyond servo settings as chosen (settings() with CHOSEN)."""
    return {**settings(period), **CHOSEN}


def rig(name: str, servo: dict | None = None, case: str = 'nominal') -> Rig:
    """The as-built rig ('air' or 'ball') with servo settings and a robustness point."""
    if name not in _RIGS:
        _RIGS[name] = load_rig(rig_file(AS_BUILT[name]))
    loaded = _RIGS[name]
    plant_changes = {key: getattr(loaded.plant, key) * factor
                     for key, factor in CASES[case].items()}
    if 'force_constant' in plant_changes:
        plant_changes['peak_force'] = loaded.plant.peak_force * CASES[case]['force_constant']
    servo = {key: value for key, value in (servo or {}).items() if key != 'sample_period'}
    if plant_changes:
        loaded = replace(loaded, plant=build_config(type(loaded.plant), {
            **asdict(loaded.plant), **plant_changes}))
    if servo:
        loaded = replace(loaded, servo=build_config(type(loaded.servo), {
            **asdict(loaded.servo), **servo}))
    return loaded


def _document(document: dict, servo: dict | None) -> dict:
    """The scenario with the sample period of the servo settings for plant and servo."""
    period = (servo or {}).get('sample_period')
    if period is None:
        return document
    return dict(document, plant={**document.get('plant', {}), 'sample_period': period},
                servo={**document.get('servo', {}), 'sample_period': period})


@dataclass
class Steps:
    """Table D.1's six steps (undershoot um, overshoot um, settling ms) and the ripple (A)."""

    rows: list[tuple[float, float, float]]
    ripple_a: float

    def meets(self) -> bool:
        """Every step within the specification."""
        return all(u <= SPEC_UM and o <= SPEC_UM and s <= SPEC_MS for u, o, s in self.rows)


def steps(name: str, servo: dict | None = None, case: str = 'nominal') -> Steps:
    """The six steps on a rig, and the current ripple in the hold after the last."""
    document = _document(dict(ex._steps_document(), name='beyond_steps'), servo)
    outcome = ex.run_in_process(ex.Experiment('beyond_steps', name, document),
                                rig(name, servo, case))
    index = ex.standstill_indices(outcome, ex.last_move_id(outcome))
    current = outcome.servo['current_command'][index]
    ripple = float(np.std(current)) if current.size else math.nan
    return Steps(ex.step_metrics(outcome), ripple)


def hand_disturbance(name: str, servo: dict | None = None) -> tuple[float, float]:
    """Table 6.2: (RMS, peak) standstill error (um) with the rig shaken by hand."""
    document = _document({'name': 'beyond_hand', 'start_time': 0.05,
                          'moves': [{'by': 0.0001, 'hold': ex.STANDSTILL_SETTLE + 0.8}],
                          'plant': ex.HAND_DISTURBANCE}, servo)
    outcome = ex.run_in_process(ex.Experiment('beyond_hand', name, document), rig(name, servo))
    index = ex.standstill_indices(outcome, ex.last_move_id(outcome))
    rms, peak = ex.rms_peak(ex.position_error(outcome, index))
    return rms * 1e6, peak * 1e6


def tracking(servo: dict | None = None) -> dict[str, tuple[float, float]]:
    """Tables 5.1-5.3 on the as-built air rig: (RMS, peak) um per constant speed."""
    experiment = next(e for e in ex.experiments({'air': 'air', 'ball': 'ball'})
                      if e.name == 'tables5_benchmark')
    document = _document(dict(experiment.document, servo={}), servo)
    outcome = ex.run_in_process(ex.Experiment('beyond_tracking', 'air', document),
                                rig('air', servo))
    found = {}
    for case, speed in SPEEDS:
        if speed > 0.0:
            index = ex.cruise_indices(outcome, speed, ex.CRUISE_TRANSIENT)
            found[case] = tuple(v * 1e6 for v in ex.rms_peak(ex.position_error(outcome,
                                                                               index)))
    return found


def move_labels() -> list[str]:
    """Table D.1's move labels, in order."""
    return [label for label, _ in D1_MOVES]
