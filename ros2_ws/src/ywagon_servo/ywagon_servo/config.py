"""The servo's parameters: what the CMOT believes about the rig, and how it controls it.

The plant's parameters are the rig's truth; these are the controller's belief.  The
two may differ on purpose (thesis Sec. 5.5, 6: Kf per A_pk where the drive takes A_rms,
friction set too high, cogging amplitudes of Eq. 5.5 vs Eq. 4.14).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from ywagon_common.parameters import ParameterError, parameter, parameter_config

#: Default jerk limit: the thesis's nominal smoothing time of 0.015 s applied to the
#: 10 m/s^2 acceleration limit, 10 / 0.015 m/s^3.  (The thesis prints 32e3 m/s^3,
#: which does not follow from its own numbers.)
DEFAULT_Y_JERK = 10.0 / 0.015

#: The velocity_estimator choices.
ESTIMATORS = (
    'luenberger',
    'dual_observer',
    'integral_observer',
    'raw_difference',
    'filtered_difference',
    'kalman',
)
#: Points of the designed family of gains from the moving to the standstill settings
#: (standstill_poles_hz): the poles, and the Kalman noise, geometric in between.
BLEND_POINTS = 16


def default_integral_gains(period: float) -> tuple[float, float]:
    """Default integral-observer gains [K_i1, K_i2] for sample period h (s).

    Along the disturbance direction Gamma_D = [h^2/2, h] / m, so a constant force error
    leaves no velocity bias: K_i = c [h/2, 1] with c = 3 (h / 420 us)^2 per period,
    scaled so the error modes stay near -131, -58 and -12 Hz as h changes (at 420 us;
    -127, -63 and -10 Hz at 210 us).  The thesis's printed value is garbled; read as
    [1, 100] it is unstable.
    """
    c = 3.0 * (period / 420e-6) ** 2
    return c * period / 2.0, c


@parameter_config
class ServoConfig:
    """Validated servo parameters; one ROS parameter per field."""

    sample_period: float = parameter(
        420e-6, 'servo sample period h (CMOT: 420 us)', unit='s', minimum=50e-6, maximum=10e-3
    )
    mass: float = parameter(
        30.0, 'moving mass the controller assumes', unit='kg', minimum=0.1, maximum=500.0
    )
    force_constant: float = parameter(
        38.3,
        'motor force constant Kf the controller assumes',
        unit='N/A',
        minimum=0.1,
        maximum=1000.0,
    )
    output_delay_periods: int = parameter(
        0,
        'the sample periods the servo believes pass before its current drives the motor '
        '(0: at once, as the thesis\'s design assumes; 1: from the next period, and the '
        'servo feeds its estimator the current that drives each period and its '
        'feedforward the reference of the period its current will drive)',
        minimum=0,
        maximum=1,
    )
    current_limit: float = parameter(
        25.0,
        'largest current the servo commands (amplifier peak current)',
        unit='A',
        minimum=0.1,
        maximum=200.0,
    )
    encoder_resolution: float = parameter(
        0.5e-6,
        'encoder distance per count (set it tiny to study the loop without quantisation)',
        unit='m',
        minimum=1e-12,
        maximum=1e-3,
    )
    controller_poles_hz: tuple = parameter(
        (-70.0, -50.0, -40.0),
        'continuous closed-loop poles p of the state feedback with integral action; s = 2*pi*p',
        unit='Hz',
        minimum=-5000.0,
        maximum=-0.01,
        min_length=3,
        max_length=3,
    )
    observer_poles_hz: tuple = parameter(
        (-100.0, -100.0),
        'continuous poles p of the velocity observer; s = 2*pi*p',
        unit='Hz',
        minimum=-20000.0,
        maximum=-0.01,
        min_length=2,
        max_length=2,
    )
    velocity_estimator: str = parameter(
        'luenberger',
        "velocity estimator of the feedback (thesis Sec. 5.4-5.6): "
        "'luenberger' state observer; 'dual_observer' state plus perturbation observer "
        "(Eqs. 3.18-3.21); 'integral_observer' (Eq. 5.8); 'raw_difference' (y(k) - "
        "y(k-1)) / h; 'filtered_difference' over a speed-dependent window (Liu 2002)",
        choices=ESTIMATORS,
    )
    disturbance_observer_cutoff: float = parameter(
        10.0,
        "dual_observer: corner frequency of the perturbation filter Q = w_c / (s + "
        "w_c), w_c = 2 pi f (the thesis gives no value; at 10 Hz and 420 us the error "
        "modes are real, at about -135, -52 and -14 Hz; above about 150 Hz the observer is "
        "unstable and the servo refuses to start)",
        unit='Hz',
        minimum=0.01,
        maximum=10000.0,
    )
    disturbance_compensation: bool = parameter(
        True,
        'dual_observer, kalman: add the estimated disturbance force / Kf to the current '
        '(thesis Fig. 5.5); off: the estimate only corrects the estimator',
        read_only=False,
    )
    integral_observer_gains: tuple = parameter(
        (),
        'integral_observer: gains K_i = [K_i1, K_i2] of the innovation integral, per '
        'sample period (the thesis prints a garbled value); empty: the default design, '
        'c [h/2, 1] with c = 3 (h / 420 us)^2, error modes near -131, -58 and -12 Hz',
        unit='1, 1/s',
        minimum=-1e6,
        maximum=1e6,
        max_length=2,
    )
    kalman_input_delay: float = parameter(
        0.0,
        "kalman: delay from the sample instant to when the current computed from it "
        "drives the motor (the CMOT's whole periods plus the amplifier's delay and current "
        "loop), which the filter's model holds; 0: the servo's belief, output_delay_periods "
        "sample periods",
        unit='s',
        minimum=0.0,
        maximum=10e-3,
    )
    kalman_force_noise: float = parameter(
        2.0,
        'kalman: RMS of the force noise per sample period the model allows (the '
        "amplifier's current noise times Kf, and what the model lacks)",
        unit='N',
        minimum=1e-6,
        maximum=1e4,
    )
    kalman_disturbance_noise: float = parameter(
        1.0,
        "kalman: RMS per sample period of the disturbance's random walk: of d (N) "
        "with kalman_disturbance_order 1, of d' (N/s) with order 2",
        unit='N or N/s',
        minimum=1e-9,
        maximum=1e9,
    )
    kalman_measurement_noise: float = parameter(
        0.5e-6 / math.sqrt(12.0),
        "kalman: RMS of the encoder's error (default: the 0.5 um count over sqrt 12)",
        unit='m',
        minimum=1e-12,
        maximum=1e-3,
    )
    kalman_disturbance_order: int = parameter(
        1,
        'kalman: disturbance model, 1: d a random walk; 2: its rate a random walk '
        '(ramps followed without lag)',
        minimum=1,
        maximum=2,
    )
    kalman_acceleration_noise: float = parameter(
        0.0,
        "kalman: fuse the wagon's accelerometer (the sample's acceleration) with the "
        "counts, assuming this RMS error of its reading (its noise and what the model "
        "lacks: the wagon's modes); a large value, the accelerometer hardly trusted; 0: "
        'not fused',
        unit='m/s^2',
        minimum=0.0,
        maximum=1e4,
    )
    kalman_acceleration_bias_noise: float = parameter(
        0.03,
        "kalman_acceleration_noise: RMS per sample period of the random walk of the "
        "accelerometer's offset, which also takes up the frame's acceleration (the counts "
        'are against the frame, the sensor is inertial): the accelerometer informs the '
        "filter above the offset's bandwidth",
        unit='m/s^2',
        minimum=1e-9,
        maximum=1e3,
    )
    standstill_poles_hz: tuple = parameter(
        (),
        'continuous closed-loop poles of the state feedback once the servo has stood in '
        'position (state STANDSTILL: in_position_window held for in_position_time after a '
        'move) for standstill_delay and then standstill_blend_time; the integral state is '
        'rescaled at each change (bumpless); a new move switches back to '
        'controller_poles_hz at once.  Empty: one set of poles',
        unit='Hz',
        minimum=-5000.0,
        maximum=-0.01,
        max_length=3,
    )
    standstill_delay: float = parameter(
        0.1,
        'standstill_poles_hz: how long the servo stands in position (state STANDSTILL) '
        "before the standstill set takes over (the end of a move's transient: friction "
        'coming to rest, the mounts ringing, is left to the moving set)',
        unit='s',
        minimum=0.0,
        maximum=10.0,
    )
    standstill_blend_time: float = parameter(
        0.05,
        'standstill_poles_hz: time over which the servo walks from the moving to the '
        'standstill settings through a family of designed ones (poles placed, Kalman gains '
        'from the Riccati equation; each pole and noise value geometric in between), so '
        'that the estimates settle to each step of it',
        unit='s',
        minimum=0.0,
        maximum=10.0,
    )
    standstill_kalman_force_noise: float = parameter(
        0.0,
        'kalman: kalman_force_noise of the filter gain used with standstill_poles_hz '
        '(standing in position); 0: kalman_force_noise',
        unit='N',
        minimum=0.0,
        maximum=1e4,
    )
    standstill_kalman_disturbance_noise: float = parameter(
        0.0,
        'kalman: kalman_disturbance_noise while the servo stands in position; 0: '
        'kalman_disturbance_noise',
        unit='N or N/s',
        minimum=0.0,
        maximum=1e9,
    )
    standstill_kalman_measurement_noise: float = parameter(
        0.0,
        'kalman: kalman_measurement_noise while the servo stands in position; 0: '
        'kalman_measurement_noise',
        unit='m',
        minimum=0.0,
        maximum=1e-3,
    )
    standstill_kalman_acceleration_noise: float = parameter(
        0.0,
        'kalman: kalman_acceleration_noise while the servo stands in position; 0: '
        'kalman_acceleration_noise',
        unit='m/s^2',
        minimum=0.0,
        maximum=1e4,
    )
    position_feedback: str = parameter(
        'measured',
        "position the state feedback acts on: 'measured', the encoder's "
        "(the thesis's law); 'estimated', the estimator's (with 'kalman' its filtered or "
        "predicted position, which smooths the 0.5 um counts and, predicted, the delay)",
        choices=('measured', 'estimated'),
    )
    velocity_window_min: int = parameter(
        1,
        'filtered_difference: fewest sample periods of the difference window (at speed)',
        minimum=1,
        maximum=1000,
    )
    velocity_window_max: int = parameter(
        4,
        'filtered_difference: most sample periods of the difference window (near '
        'standstill; on the air rig 8 or more sets up a standstill limit cycle from the '
        'delay, as the thesis saw)',
        minimum=1,
        maximum=1000,
    )
    velocity_window_counts: float = parameter(
        2.0,
        'filtered_difference: encoder counts the window should span (the velocity '
        'quantisation is at most 1 / counts of the velocity)',
        minimum=0.01,
        maximum=1e6,
    )
    max_velocity: float = parameter(
        2.0,
        'rig velocity limit; moves asking for more are capped',
        unit='m/s',
        minimum=1e-4,
        maximum=10.0,
    )
    max_acceleration: float = parameter(
        10.0, 'rig acceleration limit', unit='m/s^2', minimum=1e-3, maximum=100.0
    )
    max_jerk: float = parameter(
        DEFAULT_Y_JERK,
        'rig jerk limit (default: 10 m/s^2 over the 0.015 s smoothing time)',
        unit='m/s^3',
        minimum=1e-2,
        maximum=1e6,
    )
    travel_min: float = parameter(
        0.0, 'lowest target position accepted', unit='m', minimum=-10.0, maximum=10.0
    )
    travel_max: float = parameter(
        1.3, 'highest target position accepted', unit='m', minimum=-10.0, maximum=10.0
    )
    max_move_duration: float = parameter(
        60.0,
        'longest reference trajectory a command may ask for (limits that would make a '
        'move last longer are refused)',
        unit='s',
        minimum=0.01,
        maximum=1e5,
        read_only=False,
    )
    feedforward_acceleration: bool = parameter(
        True, 'add the current m/Kf * a_ref', read_only=False
    )
    feedforward_friction: bool = parameter(
        True, 'add the friction current (Coulomb + viscous, per direction)', read_only=False
    )
    feedforward_cogging: bool = parameter(
        False,
        'add the cogging current F_cog(p_ref) / Kf from a lookup table (thesis '
        'Sec. 5.3, Eq. 5.5)',
        read_only=False,
    )
    cogging_amplitudes: tuple = parameter(
        (2.0, 4.0),
        'cogging amplitude of each harmonic the feedforward assumes (air rig '
        'Eq. 5.5; the plant truth of Eq. 4.14 is 5 and 6 N)',
        unit='N',
        minimum=0.0,
        maximum=1000.0,
        max_length=16,
        read_only=False,
    )
    cogging_harmonics: tuple = parameter(
        (1.0, 2.0),
        'harmonic number n of each cogging term: sin(2 pi n x / Ec + phase)',
        minimum=0.0,
        maximum=100.0,
        max_length=16,
        read_only=False,
    )
    cogging_phases: tuple = parameter(
        (1.8, 2.0),
        'phase of each cogging harmonic the feedforward assumes',
        unit='rad',
        minimum=-100.0,
        maximum=100.0,
        max_length=16,
        read_only=False,
    )
    electrical_cycle: float = parameter(
        0.06,
        'electrical cycle length Ec of the motor (period of the cogging table)',
        unit='m',
        minimum=1e-3,
        maximum=1.0,
    )
    cogging_table_size: int = parameter(
        1024,
        'entries of the cogging lookup table over one electrical cycle (linear '
        'interpolation between them)',
        minimum=4,
        maximum=1 << 20,
    )
    friction_coulomb_positive: float = parameter(
        7.39,
        'Coulomb friction force the feedforward assumes for v > 0',
        unit='N',
        minimum=0.0,
        maximum=1000.0,
        read_only=False,
    )
    friction_coulomb_negative: float = parameter(
        9.74,
        'Coulomb friction force magnitude the feedforward assumes for v < 0',
        unit='N',
        minimum=0.0,
        maximum=1000.0,
        read_only=False,
    )
    friction_viscous_positive: float = parameter(
        2.56,
        'viscous friction coefficient the feedforward assumes for v > 0',
        unit='N s/m',
        minimum=0.0,
        maximum=1000.0,
        read_only=False,
    )
    friction_viscous_negative: float = parameter(
        4.54,
        'viscous friction coefficient the feedforward assumes for v < 0',
        unit='N s/m',
        minimum=0.0,
        maximum=1000.0,
        read_only=False,
    )
    in_position_window: float = parameter(
        1e-6,
        'in position when |target - measured| stays within this',
        unit='m',
        minimum=0.0,
        maximum=1e-2,
        read_only=False,
    )
    in_position_time: float = parameter(
        0.005,
        'how long the error must stay inside the window',
        unit='s',
        minimum=0.0,
        maximum=10.0,
        read_only=False,
    )
    following_error_limit: float = parameter(
        2e-3,
        'fault when |reference - measured| exceeds this',
        unit='m',
        minimum=1e-6,
        maximum=1.0,
        read_only=False,
    )
    air_pressure_min: float = parameter(
        0.0,
        'air-bearing supply pressure (absolute) below which the servo stops the wagon '
        'and latches an air-pressure fault (thesis Sec. 8.2); 0: no check (ball rigs)',
        unit='Pa',
        minimum=0.0,
        maximum=2e6,
        read_only=False,
    )
    static_friction: float = parameter(
        10.0,
        'breakaway force the servo believes in (ball rig: 40 N, Sec. 4.3.1): with the '
        'cogging amplitudes it bounds the force a resting wagon can hold against, for the '
        'frozen-counter check',
        unit='N',
        minimum=0.0,
        maximum=1000.0,
        read_only=False,
    )
    encoder_frozen_distance: float = parameter(
        20e-6,
        'frozen counter: the reference has moved this far since the count last '
        'changed (the motion needs counts; 40 counts of 0.5 um: at 2 m/s within one '
        'period, more than a stuck ball wagon lags before it breaks away)',
        unit='m',
        minimum=1e-9,
        maximum=1.0,
        read_only=False,
    )
    encoder_frozen_time: float = parameter(
        0.02,
        'frozen counter at standstill: the count has not changed for this long while '
        'the current asks for 1.5 times more force than static friction and cogging hold',
        unit='s',
        minimum=1e-3,
        maximum=10.0,
        read_only=False,
    )
    encoder_timeout: float = parameter(
        0.1,
        'wall clock: no encoder sample for this long is an encoder fault (output off); '
        'a stalled plant process pauses the rig, so this sits well above its stalls on a '
        'loaded machine (tens of ms)',
        unit='s',
        minimum=1e-3,
        maximum=10.0,
        read_only=False,
    )
    amplifier_current_tolerance: float = parameter(
        1.0,
        "amplifier fault: the current monitor is more than this outside the range of the "
        "currents commanded for the last three periods (a current loop's lag after a fast "
        "change stays within it), or the ready line is low, for amplifier_fault_periods",
        unit='A',
        minimum=1e-3,
        maximum=100.0,
        read_only=False,
    )
    amplifier_fault_periods: int = parameter(
        2,
        'consecutive periods the amplifier may be not ready or off its current before '
        'the fault latches',
        minimum=1,
        maximum=1000,
        read_only=False,
    )

    def _check(self) -> None:
        if self.travel_min >= self.travel_max:
            raise ParameterError(
                'travel_max',
                self.travel_max,
                f'must be greater than travel_min = {self.travel_min}',
            )
        if not (
            len(self.cogging_amplitudes) == len(self.cogging_harmonics) == len(self.cogging_phases)
        ):
            raise ParameterError(
                'cogging_phases',
                list(self.cogging_phases),
                'cogging_amplitudes, cogging_harmonics and cogging_phases '
                'must have the same length',
            )
        if any(n != math.floor(n) for n in self.cogging_harmonics):
            raise ParameterError(
                'cogging_harmonics',
                list(self.cogging_harmonics),
                'must be whole numbers (the table spans one electrical cycle)',
            )
        if len(self.integral_observer_gains) == 1:
            raise ParameterError(
                'integral_observer_gains',
                list(self.integral_observer_gains),
                'needs two gains [K_i1, K_i2], or none for the default',
            )
        if len(self.standstill_poles_hz) not in (0, 3):
            raise ParameterError(
                'standstill_poles_hz',
                list(self.standstill_poles_hz),
                'needs three poles, or none for one set',
            )
        standstill_noise = (
            self.standstill_kalman_force_noise,
            self.standstill_kalman_disturbance_noise,
            self.standstill_kalman_measurement_noise,
            self.standstill_kalman_acceleration_noise,
        )
        if any(standstill_noise) and not self.standstill_poles_hz:
            raise ParameterError(
                'standstill_poles_hz',
                [],
                'the standstill Kalman noise '
                'settings act with the standstill poles: set them too',
            )
        if any(standstill_noise) and self.velocity_estimator != 'kalman':
            names = ('force', 'disturbance', 'measurement', 'acceleration')
            name, value = next(
                (f'standstill_kalman_{n}_noise', v) for n, v in zip(names, standstill_noise) if v
            )
            raise ParameterError(name, value, "set only with velocity_estimator 'kalman'")
        if self.kalman_acceleration_noise and self.velocity_estimator != 'kalman':
            raise ParameterError(
                'kalman_acceleration_noise',
                self.kalman_acceleration_noise,
                "set only with velocity_estimator 'kalman'",
            )
        if self.standstill_kalman_acceleration_noise and not self.kalman_acceleration_noise:
            raise ParameterError(
                'standstill_kalman_acceleration_noise',
                self.standstill_kalman_acceleration_noise,
                'needs kalman_acceleration_noise (the accelerometer fused while moving too)',
            )
        servo_delay = self.output_delay_periods * self.sample_period
        if 0.0 < self.kalman_input_delay < servo_delay * (1.0 - 1e-12):
            raise ParameterError(
                'kalman_input_delay',
                self.kalman_input_delay,
                f'must be 0 (the servo\'s belief) or at least output_delay_periods x '
                f'sample_period = {servo_delay:g} s',
            )
        if self.velocity_window_min > self.velocity_window_max:
            raise ParameterError(
                'velocity_window_max',
                self.velocity_window_max,
                f'must be at least velocity_window_min = {self.velocity_window_min}',
            )


@contextmanager
def naming_parameter(name: str, value: Any) -> Iterator[None]:
    """Turn a ValueError of a design step into a ParameterError naming the parameter.

    The node reports it as a configuration error at start-up (one line, exit code 2).
    """
    try:
        yield
    except ParameterError:
        raise
    except ValueError as err:
        raise ParameterError(name, value, str(err)) from err


@parameter_config
class ServoLoopConfig:
    """Settings of the servo node's loop (not of the controller)."""

    wait_for_host: bool = parameter(
        False,
        "sim mode: run the control step of sample k only once the host's "
        "command_horizon covers k (last_step >= k, every command it sent received), so "
        "the lockstep waits for a host that falls behind.  The orchestrator sets it; a "
        "servo without a host (ros2 run) leaves it off",
    )
    air_pressure_timeout: float = parameter(
        0.1,
        'once air_pressure readings have come, a control step whose newest reading is '
        'older than this treats the supply as lost (air_pressure_min applies)',
        unit='s',
        minimum=1e-3,
        maximum=60.0,
    )
