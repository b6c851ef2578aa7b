"""The emulated rig's parameters: its physical truth (thesis Ch. 2 and 4, SPEC Sec. 3).

Defaults are the air-bearing Y rig; the rig files ball_y.yaml and x_axis.yaml override
them.  Physical constants are read-only: they are set when the node starts.  Every
sub-model the thesis does not quantify (flexible payload, frame, delay, current loop,
disturbances, bearing geometry) has a documented default and is off unless a rig file
switches it on: a payload or frame mass of 0, an empty list, a zero offset.
"""

from __future__ import annotations

import math

from ywagon_common.parameters import ParameterError, parameter, parameter_config

#: Absolute pressure of the atmosphere, Pa.
ATMOSPHERIC_PRESSURE = 101_325.0
#: Standard gravity, m/s^2.
GRAVITY = 9.81


def squeeze_film_damping(
    width: float,
    length: float,
    fly_height: float,
    viscosity: float = 1.85e-5,
    mean_free_path: float = 0.1e-6,
) -> float:
    """Normal damping of one rectangular porous air pad, N s/m (thesis Eq. 3.2, 3.3).

    b = (0.991 - 0.578 w/L) mu_eff w^3 L / h^3 with w <= L and the rarefied-gas viscosity
    mu_eff = mu / (1 + 9.64 (lambda / h)^1.159); lengths in m, viscosity in Pa s.
    """
    narrow, wide = min(width, length), max(width, length)
    effective_viscosity = viscosity / (1.0 + 9.64 * (mean_free_path / fly_height) ** 1.159)
    return (0.991 - 0.578 * narrow / wide) * effective_viscosity * narrow**3 * wide / fly_height**3


#: Eq. 3.2 for the New Way S124002 pads (40 x 80 mm, 5 um fly height): about 480 kN s/m.
AIR_PAD_DAMPING = squeeze_film_damping(0.04, 0.08, 5e-6)

_SERIES = {
    'cogging': ('cogging_amplitudes', 'cogging_harmonics', 'cogging_phases'),
    'force_ripple': ('force_ripple_amplitudes', 'force_ripple_harmonics', 'force_ripple_phases'),
    'disturbance_force': (
        'disturbance_force_amplitudes',
        'disturbance_force_frequencies',
        'disturbance_force_phases',
    ),
    'frame_motion': ('frame_motion_amplitudes', 'frame_motion_frequencies', 'frame_motion_phases'),
    'disturbance_impulse': ('disturbance_impulse_times', 'disturbance_impulse_forces'),
    'cable_chain_positive': ('cable_chain_forces_positive', 'cable_chain_positions_positive'),
    'cable_chain_negative': ('cable_chain_forces_negative', 'cable_chain_positions_negative'),
}


@parameter_config
class PlantConfig:
    """Validated plant parameters; one ROS parameter per field."""

    # --- integration -----------------------------------------------------------------
    sample_period: float = parameter(
        420e-6,
        'servo sample period: the plant publishes one encoder sample per period',
        unit='s',
        minimum=50e-6,
        maximum=10e-3,
    )
    substeps: int = parameter(
        10,
        'integration sub-steps per sample period (10: halving the sub-step changes no '
        'step metric by its reported resolution, see test_plant_convergence)',
        minimum=1,
        maximum=1000,
    )

    # --- motor and amplifier (Table 2.1, Sec. 2.1) -------------------------------------
    mass: float = parameter(
        30.0,
        'moving mass of the wagon with its load (including payload_mass)',
        unit='kg',
        minimum=0.1,
        maximum=500.0,
    )
    force_constant: float = parameter(
        38.3,
        'motor force constant Kf below the continuous current',
        unit='N/A',
        minimum=0.1,
        maximum=1000.0,
    )
    continuous_current: float = parameter(
        7.9, 'current up to which the force is Kf * i', unit='A', minimum=0.01, maximum=200.0
    )
    peak_current: float = parameter(
        25.0,
        'amplifier current limit (motor peak current); also the current of a +-10 V reference',
        unit='A',
        minimum=0.01,
        maximum=200.0,
    )
    peak_force: float = parameter(
        738.0,
        'motor force at the peak current; above the continuous current the force '
        'falls below Kf * i along a parabola that joins Kf * i smoothly',
        unit='N',
        minimum=0.01,
        maximum=10000.0,
    )
    dac_bits: int = parameter(
        0,
        'resolution of the +-10 V reference line (the CMOT DAC), full scale = '
        '+-peak_current; 0: ideal',
        minimum=0,
        maximum=24,
    )
    current_loop: str = parameter(
        'ideal',
        "'ideal': the amplifier is an ideal current source (Sec. 4.3); "
        "'first_order': i' = w_c (i_ref - i); 'rl_pi': R-L winding with back-EMF and a PI "
        "current controller (K_p = L w_c, K_i = R w_c), output limited by the bus voltage",
        choices=('ideal', 'first_order', 'rl_pi'),
    )
    current_loop_bandwidth: float = parameter(
        2000.0,
        "bandwidth w_c / 2 pi of the amplifier's current loop (not given by the "
        'thesis; typical of a digital servo amplifier)',
        unit='Hz',
        minimum=1.0,
        maximum=100_000.0,
    )
    winding_resistance: float = parameter(
        2.6,
        "winding resistance, phase to phase ('rl_pi'; the per-phase model uses half)",
        unit='ohm',
        minimum=1e-3,
        maximum=1000.0,
    )
    winding_inductance: float = parameter(
        20e-3,
        "winding inductance, phase to phase ('rl_pi'; the per-phase model uses half)",
        unit='H',
        minimum=1e-6,
        maximum=10.0,
    )
    back_emf_constant: float = parameter(
        45.3,
        "back-EMF constant Ke, line-to-line peak ('rl_pi'; per phase Ke / sqrt 3)",
        unit='V s/m',
        minimum=0.0,
        maximum=10_000.0,
    )
    bus_voltage: float = parameter(
        325.0,
        "amplifier DC bus voltage ('rl_pi'; phase amplitude limit = bus / sqrt 3)",
        unit='V',
        minimum=1.0,
        maximum=10_000.0,
    )
    output_delay_periods: int = parameter(
        0,
        'whole sample periods from the sample whose current the servo computes to the '
        'period that current drives: 1 is a CMOT that writes its DAC at the next sample '
        'interrupt (it also gives the wall clock a budget of two periods for the exchange)',
        minimum=0,
        maximum=10,
    )
    output_delay: float = parameter(
        0.0,
        'delay from the sample instant to the new current taking effect, on top of '
        "output_delay_periods: the CMOT's computation within a period and the amplifier's "
        'own sampling of the reference line.  In seconds, so it stays the same when the '
        'sample period changes; it may be longer than a period.  Not given by the thesis',
        unit='s',
        minimum=0.0,
        maximum=10e-3,
    )
    force_ripple_amplitudes: tuple = parameter(
        (),
        'force ripple (Eq. 3.7): relative amplitude r of each harmonic of '
        'Kf(x) = Kf (1 + sum r sin(2 pi n x / Ec + phase)); empty: none',
        minimum=0.0,
        maximum=1.0,
        max_length=16,
    )
    force_ripple_harmonics: tuple = parameter(
        (),
        'harmonic number n of each force-ripple term',
        minimum=0.0,
        maximum=100.0,
        max_length=16,
    )
    force_ripple_phases: tuple = parameter(
        (),
        'phase of each force-ripple term',
        unit='rad',
        minimum=-100.0,
        maximum=100.0,
        max_length=16,
    )

    # --- friction (Sec. 4.3.1, 4.4.1, 5.3) ---------------------------------------------
    friction_model: str = parameter(
        'smooth',
        "'smooth': force falls smoothly to zero at standstill, never sticks "
        "(air bearings with cable chain); 'stick_slip': Karnopp model with breakaway "
        "and Stribeck region (ball bearings)",
        choices=('smooth', 'stick_slip'),
    )
    friction_coulomb_positive: float = parameter(
        7.39,
        'Coulomb friction force for v > 0 (air rig Eq. 4.13)',
        unit='N',
        minimum=0.0,
        maximum=1000.0,
    )
    friction_coulomb_negative: float = parameter(
        9.74, 'Coulomb friction force magnitude for v < 0', unit='N', minimum=0.0, maximum=1000.0
    )
    friction_viscous_positive: float = parameter(
        2.56, 'viscous friction coefficient for v > 0', unit='N s/m', minimum=0.0, maximum=1000.0
    )
    friction_viscous_negative: float = parameter(
        4.54, 'viscous friction coefficient for v < 0', unit='N s/m', minimum=0.0, maximum=1000.0
    )
    friction_smoothing_velocity: float = parameter(
        0.005,
        "speed scale of the tanh fall-off to zero of the 'smooth' model and of the "
        'cable-chain term (not given by the thesis)',
        unit='m/s',
        minimum=1e-6,
        maximum=1.0,
    )
    friction_breakaway: float = parameter(
        40.0,
        "'stick_slip' model: static (breakaway) friction force",
        unit='N',
        minimum=0.0,
        maximum=1000.0,
    )
    friction_stribeck_velocity: float = parameter(
        0.01,
        "'stick_slip' model: speed scale of the Stribeck fall from breakaway to "
        "Coulomb friction (not given by the thesis)",
        unit='m/s',
        minimum=1e-6,
        maximum=1.0,
    )
    friction_stick_velocity: float = parameter(
        1e-5,
        'Karnopp band: below this speed the wagon sticks if the applied force is '
        "below breakaway ('stick_slip', and touched-down air pads)",
        unit='m/s',
        minimum=1e-9,
        maximum=1e-2,
    )
    friction_presliding_distance: float = parameter(
        0.0,
        "'stick_slip' model: elastic displacement of a stuck wagon at breakaway (the "
        "rolling elements' presliding, a spring of breakaway / distance with a damper "
        'to where the wagon stuck); 0: a stuck wagon stays exactly still (Karnopp).  '
        'Linear ball guides presslide some micrometres; not given by the thesis',
        unit='m',
        minimum=0.0,
        maximum=1e-3,
    )
    friction_presliding_damping_ratio: float = parameter(
        1.0,
        'damping ratio of the presliding spring with the moving mass (1: critical, '
        "the usual choice for a LuGre model's bristle damping)",
        minimum=0.0,
        maximum=10.0,
    )
    cable_chain_forces_positive: tuple = parameter(
        (1.5, 2.0),
        'cable chain (Sec. 5.3): peak of each Gaussian bump of extra friction '
        'for v > 0 (largest before the chain falls into its holder and at the end of the '
        'axis; amplitudes not given by the thesis)',
        unit='N',
        minimum=0.0,
        maximum=1000.0,
        max_length=16,
    )
    cable_chain_positions_positive: tuple = parameter(
        (0.8, 1.3),
        'centre of each v > 0 cable-chain bump',
        unit='m',
        minimum=-10.0,
        maximum=10.0,
        max_length=16,
    )
    cable_chain_forces_negative: tuple = parameter(
        (2.5,),
        'peak of each cable-chain bump for v < 0 (largest where the chain is lifted '
        'out of its holder)',
        unit='N',
        minimum=0.0,
        maximum=1000.0,
        max_length=16,
    )
    cable_chain_positions_negative: tuple = parameter(
        (0.5,),
        'centre of each v < 0 cable-chain bump',
        unit='m',
        minimum=-10.0,
        maximum=10.0,
        max_length=16,
    )
    cable_chain_width: float = parameter(
        0.1, 'standard deviation of every cable-chain bump', unit='m', minimum=1e-3, maximum=10.0
    )

    # --- cogging (Sec. 4.3.2, 4.4.2) ---------------------------------------------------
    cogging_amplitudes: tuple = parameter(
        (5.0, 6.0),
        'cogging force amplitude of each harmonic (air rig Eq. 4.14)',
        unit='N',
        minimum=0.0,
        maximum=1000.0,
        max_length=16,
    )
    cogging_harmonics: tuple = parameter(
        (1.0, 2.0),
        'harmonic number n of each cogging term: sin(2 pi n x / Ec + phase)',
        minimum=0.0,
        maximum=100.0,
        max_length=16,
    )
    cogging_phases: tuple = parameter(
        (1.8, 2.0),
        'phase of each cogging harmonic',
        unit='rad',
        minimum=-100.0,
        maximum=100.0,
        max_length=16,
    )
    electrical_cycle: float = parameter(
        0.06,
        'electrical cycle length Ec of the motor (magnet pitch period)',
        unit='m',
        minimum=1e-3,
        maximum=1.0,
    )

    # --- encoder (Sec. 2.1) ------------------------------------------------------------
    encoder_resolution: float = parameter(
        0.5e-6,
        'encoder distance per count (set it tiny to study the loop without quantisation)',
        unit='m',
        minimum=1e-12,
        maximum=1e-3,
    )
    initial_position: float = parameter(
        0.2, 'wagon position at start, at rest', unit='m', minimum=-10.0, maximum=10.0
    )
    end_stop_min: float = parameter(
        -0.01, 'lower mechanical end stop (inelastic)', unit='m', minimum=-10.0, maximum=10.0
    )
    end_stop_max: float = parameter(
        1.31, 'upper mechanical end stop (inelastic)', unit='m', minimum=-10.0, maximum=10.0
    )

    # --- flexible payload (Sec. 8.1: loose weights, lateral compliance) ---------------
    payload_mass: float = parameter(
        0.0,
        'part of mass that sits on a spring-damper on the wagon (0: rigid load; the '
        "air rig's loose weights were 20 kg)",
        unit='kg',
        minimum=0.0,
        maximum=500.0,
    )
    payload_frequency: float = parameter(
        40.0,
        'natural frequency of the wagon-payload mode, both bodies free (the resonance '
        'a current-to-encoder measurement shows; not given by the thesis)',
        unit='Hz',
        minimum=0.1,
        maximum=10_000.0,
    )
    payload_damping_ratio: float = parameter(
        0.03,
        'damping ratio of the wagon-payload mode (lightly damped; not given)',
        minimum=0.0,
        maximum=10.0,
    )
    payload_clamp_force: float = parameter(
        0.0,
        'force at which the payload slips on the wagon: the friction of its clamp (the '
        "air rig's plates held on a bolt by a nut's friction, Sec. 4.1); the mode's spring "
        'and damper pass at most this much (0: no slip)',
        unit='N',
        minimum=0.0,
        maximum=100_000.0,
    )

    # --- frame (Sec. 4.1: the rig moved at most 0.1 mm at full stroke) ----------------
    frame_mass: float = parameter(
        0.0,
        'mass of the frame that carries the magnets, rails and scale, on a '
        'spring-damper to the floor; the wagon pushes it back (0: immobile frame)',
        unit='kg',
        minimum=0.0,
        maximum=100_000.0,
    )
    frame_stiffness: float = parameter(
        6e6,
        'stiffness of the frame mounting: with frame_mass 100 kg and the default '
        'damping a full-stroke move of the ball rig (1.1 m at 10 m/s^2) moves the frame '
        '0.09 mm (Sec. 4.1: at most 0.1 mm)',
        unit='N/m',
        minimum=1.0,
        maximum=1e12,
    )
    frame_damping_ratio: float = parameter(
        0.2, 'damping ratio of the frame mode (not given by the thesis)', minimum=0.0, maximum=10.0
    )

    # --- external disturbances (Sec. 2.5.1 req. 4, 6.3, 8.1) ---------------------------
    disturbance_force_amplitudes: tuple = parameter(
        (),
        'sinusoidal disturbance force F_dis on the wagon (Eq. 4.9 sign: it pushes '
        'toward negative positions), e.g. vibration from other axes: amplitude of each '
        'component',
        unit='N',
        minimum=0.0,
        maximum=10_000.0,
        max_length=16,
    )
    disturbance_force_frequencies: tuple = parameter(
        (),
        'frequency of each disturbance force component',
        unit='Hz',
        minimum=0.0,
        maximum=100_000.0,
        max_length=16,
    )
    disturbance_force_phases: tuple = parameter(
        (),
        'phase of each disturbance force component at step 0',
        unit='rad',
        minimum=-100.0,
        maximum=100.0,
        max_length=16,
    )
    disturbance_impulse_times: tuple = parameter(
        (),
        'start of each half-sine force pulse F_dis on the wagon, after step 0',
        unit='s',
        minimum=0.0,
        maximum=1e6,
        max_length=64,
    )
    disturbance_impulse_forces: tuple = parameter(
        (),
        'peak force of each pulse (Eq. 4.9 sign)',
        unit='N',
        minimum=-10_000.0,
        maximum=10_000.0,
        max_length=64,
    )
    disturbance_impulse_duration: float = parameter(
        2e-3, 'duration of every force pulse', unit='s', minimum=1e-5, maximum=10.0
    )
    frame_motion_amplitudes: tuple = parameter(
        (),
        'prescribed displacement of the frame and scale (Table 6.2: the rig shaken by '
        'hand by about 100 um), amplitude of each sinusoidal component',
        unit='m',
        minimum=0.0,
        maximum=0.1,
        max_length=16,
    )
    frame_motion_frequencies: tuple = parameter(
        (),
        'frequency of each frame-motion component',
        unit='Hz',
        minimum=0.0,
        maximum=10_000.0,
        max_length=16,
    )
    frame_motion_phases: tuple = parameter(
        (),
        'phase of each frame-motion component at step 0 (pi/2: the frame starts at rest; '
        'with another phase it starts moving at amplitude * 2 pi f cos(phase), and so does '
        'the wagon standing on it)',
        unit='rad',
        minimum=-100.0,
        maximum=100.0,
        max_length=16,
    )

    # --- bearing dynamics and encoder offset (Sec. 4.2) --------------------------------
    motor_force_offset: float = parameter(
        0.0,
        'lateral offset r_F of the motor force from the centre of mass; it turns the '
        'wagon by dphi (Eq. 4.4) and the read head by r_enc sin(dphi) (Eq. 4.8); 0: off',
        unit='m',
        minimum=-1.0,
        maximum=1.0,
    )
    encoder_lever_arm: float = parameter(
        0.06,
        'distance r_enc from the centre of mass to the read head (not given by the thesis)',
        unit='m',
        minimum=0.0,
        maximum=2.0,
    )
    bearing_stiffness: float = parameter(
        58e6,
        'normal stiffness k of one bearing pad (New Way S124002: 58 N/um)',
        unit='N/m',
        minimum=1.0,
        maximum=1e12,
    )
    bearing_damping: float = parameter(
        AIR_PAD_DAMPING,
        'normal damping d of one bearing pad (Eq. 3.2: 4.8e5 for the '
        '40 x 80 mm pads at 5 um; 1.3e3 with the pad dimensions divided by 4.4, Sec. 3.1.1)',
        unit='N s/m',
        minimum=0.0,
        maximum=1e12,
    )
    bearing_pad_angle: float = parameter(
        math.radians(40.0),
        'inclination of the pads on the triangular rail (Fig. 4.4: 40 deg)',
        unit='rad',
        minimum=0.0,
        maximum=math.pi / 2,
    )
    bearing_lever_arm: float = parameter(
        0.13,
        'distance r_b along the axis from the centre of mass to the four lateral pads '
        '(not given; 0.13 m gives Fig. A.3a: 0.9e-3 deg for 400 N at 0.1 m)',
        unit='m',
        minimum=1e-3,
        maximum=2.0,
    )
    wagon_length: float = parameter(
        0.5,
        'wagon length L along the axis, for its yaw inertia J = m (L^2 + W^2) / 12 '
        '(Eq. 4.5; not given)',
        unit='m',
        minimum=1e-3,
        maximum=5.0,
    )
    wagon_width: float = parameter(
        0.4,
        'wagon width W across the axis (Eq. 4.5; not given)',
        unit='m',
        minimum=1e-3,
        maximum=5.0,
    )

    bearing_mount_stiffness: float = parameter(
        0.0,
        "lateral stiffness of each lateral pad's mounting on the wagon (the wagon body "
        "and the pad's attachment), in series with the pad's k sin(40 deg); it sets the "
        'lateral and yaw modes of Eq. 4.3-4.4.  Sec. 8.1: the air wagon was soft sideways, '
        'not for its air film but for the wagon and how the pads were attached.  0: rigid',
        unit='N/m',
        minimum=0.0,
        maximum=1e12,
    )
    bearing_mount_damping_ratio: float = parameter(
        0.05,
        'damping ratio of the lateral and yaw modes when bearing_mount_stiffness is '
        "set (the mounting's structural damping: the pads' squeeze film, in series with "
        'the far softer mounting, hardly moves; not given by the thesis)',
        minimum=0.0,
        maximum=10.0,
    )

    # --- noise (seeded: a run is reproducible) ------------------------------------------
    current_noise: float = parameter(
        0.0,
        "RMS of the amplifier's current noise: a new Gaussian value every sample period "
        'added to the current it drives; 0: none',
        unit='A',
        minimum=0.0,
        maximum=10.0,
    )
    encoder_noise: float = parameter(
        0.0,
        "RMS of the read head's position jitter against the scale (vibration, "
        'interpolation), a new Gaussian value at every latch, before the counter quantises '
        'it; 0: none',
        unit='m',
        minimum=0.0,
        maximum=1e-3,
    )
    noise_seed: int = parameter(
        1,
        'seed of the current, encoder and accelerometer noise (each its own stream: '
        'switching one on does not change the others)',
        minimum=0,
        maximum=2**31 - 1,
    )

    # --- accelerometer (beyond the thesis's rigs: Sec. 8.2's encoder + accelerometer) ---
    accelerometer: bool = parameter(
        False,
        'an accelerometer on the wagon, read with the counter: the mean inertial '
        'acceleration along the axis over the period just ended (the wagon against the '
        'frame plus the frame, shaken or compliant, against the floor) with its bias and '
        'noise (false: none, the sample carries NaN)',
    )
    accelerometer_bias: float = parameter(
        0.0,
        "the accelerometer's offset (its zero error and any tilt's share of gravity)",
        unit='m/s^2',
        minimum=-10.0,
        maximum=10.0,
    )
    accelerometer_noise: float = parameter(
        0.0,
        "RMS of the accelerometer's noise per sample: a new Gaussian value at every latch "
        '(a noise density times the root of the sample rate over 2); 0: none',
        unit='m/s^2',
        minimum=0.0,
        maximum=100.0,
    )
    accelerometer_bandwidth: float = parameter(
        0.0,
        "corner of the accelerometer's first-order output filter (its analog or digital "
        "low-pass), acting on the period's mean acceleration; 0: none, the mean alone",
        unit='Hz',
        minimum=0.0,
        maximum=1e5,
    )
    accelerometer_scale_error: float = parameter(
        0.0,
        "the accelerometer's sensitivity error: it reads (1 + this) times the acceleration "
        '(the servo is not told)',
        minimum=-0.2,
        maximum=0.2,
    )

    # --- air supply (Sec. 2.3, 4.1, 8.2) -----------------------------------------------
    air_bearings: bool = parameter(
        True,
        'the wagon flies on air pads fed from a supply whose pressure can be lost '
        '(false: ball bearings, no air supply)',
    )
    air_supply_pressure: float = parameter(
        ATMOSPHERIC_PRESSURE + 6e5,
        'absolute supply pressure (Sec. 4.1: 6 bar gauge)',
        unit='Pa',
        minimum=ATMOSPHERIC_PRESSURE,
        maximum=1e7,
    )
    air_lift_pressure: float = parameter(
        ATMOSPHERIC_PRESSURE + 4e5,
        'absolute pressure below which the film no longer '
        'carries the whole load: the pads touch down in proportion to the shortfall (pads '
        'rated 4-5.5 bar; not given by the thesis)',
        unit='Pa',
        minimum=ATMOSPHERIC_PRESSURE,
        maximum=1e7,
    )
    air_pressure_time_constant: float = parameter(
        1.0,
        'time constant of the pressure fall after a supply loss and of its recovery '
        '(hose volume over pad flow; not given by the thesis)',
        unit='s',
        minimum=1e-3,
        maximum=1000.0,
    )
    pad_friction_coefficient: float = parameter(
        0.15,
        'sliding friction coefficient mu of touched-down pads (porous carbon on the '
        'guide; static = sliding)',
        minimum=0.0,
        maximum=2.0,
    )
    magnetic_attraction: float = parameter(
        3416.0,
        'magnetic attraction of the motor (Table 2.1); with the weight it is the '
        'load the pads carry',
        unit='N',
        minimum=0.0,
        maximum=100_000.0,
    )

    def _check(self) -> None:
        for names in _SERIES.values():
            lengths = {len(getattr(self, name)) for name in names}
            if len(lengths) > 1:
                raise ParameterError(
                    names[-1],
                    list(getattr(self, names[-1])),
                    f"{', '.join(names)} must have the same length",
                )
        if self.peak_current < self.continuous_current:
            raise ParameterError(
                'peak_current',
                self.peak_current,
                f'must be at least continuous_current = {self.continuous_current}',
            )
        knee_force = self.force_constant * self.continuous_current
        if self.peak_force < knee_force:
            raise ParameterError(
                'peak_force',
                self.peak_force,
                'must be at least force_constant * continuous_current = '
                f'{knee_force:g} N (the force may not fall as the current rises)',
            )
        monotonic = 0.5 * self.force_constant * (self.peak_current + self.continuous_current)
        if self.peak_current > self.continuous_current and not (
            monotonic <= self.peak_force <= self.force_constant * self.peak_current
        ):
            raise ParameterError(
                'peak_force',
                self.peak_force,
                f'must lie in [{monotonic:g}, '
                f'{self.force_constant * self.peak_current:g}] N: the force '
                'constant falls above the continuous current, and the force '
                'still rises up to the peak current',
            )
        if not self.end_stop_min < self.initial_position < self.end_stop_max:
            raise ParameterError(
                'initial_position',
                self.initial_position,
                f'must lie between the end stops ({self.end_stop_min}, {self.end_stop_max})',
            )
        if self.payload_clamp_force > 0.0 and self.payload_mass == 0.0:
            raise ParameterError(
                'payload_clamp_force',
                self.payload_clamp_force,
                'needs a payload (payload_mass > 0) to hold',
            )
        if self.payload_mass >= self.mass:
            raise ParameterError(
                'payload_mass',
                self.payload_mass,
                f'must be less than mass = {self.mass} (it is part of it)',
            )
        if self.air_lift_pressure > self.air_supply_pressure:
            raise ParameterError(
                'air_lift_pressure',
                self.air_lift_pressure,
                f'must not exceed air_supply_pressure = {self.air_supply_pressure}',
            )


@parameter_config
class PlantLoopConfig:
    """Settings of the plant's own loop (not of the rig)."""

    sim_epoch: float = parameter(
        1.0,
        'sim mode: ROS time of step 0 (never 0: zero means "unset" to ROS tools)',
        unit='s',
        minimum=1e-3,
        maximum=1e9,
    )
    lockstep_timeout: float = parameter(
        0.05,
        'sim mode: wall time after which an unanswered encoder sample is sent again',
        unit='s',
        minimum=1e-3,
        maximum=60.0,
    )
    reference_timeout: float = parameter(
        0.05,
        'wall mode: once the servo has answered, no current reference for this long '
        'trips the amplifier\'s watchdog -- the output stage off, its ready line low -- '
        'until references come again (a servo that died must not leave the motor driven).  '
        '119 periods: with a ros2 topic echo of a per-cycle topic taking a core of a '
        '2-core machine the answers were seen to stop for up to 40 periods',
        unit='s',
        minimum=1e-4,
        maximum=10.0,
    )
    air_pressure_period: float = parameter(
        0.01,
        'air_pressure is published every this much ROS time (rounded to whole sample '
        'periods), stamped with its sample instant; the servo uses a reading from the next '
        'step on, so sim runs stay reproducible',
        unit='s',
        minimum=1e-4,
        maximum=60.0,
    )
