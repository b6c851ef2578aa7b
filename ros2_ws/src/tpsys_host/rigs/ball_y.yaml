# Ball-bearing Y-axis test rig, as in the MY100 (thesis Sec. 4.3, 6).
# /**/plant is the rig's truth, /**/servo the controller's belief about it: a mismatch
# is an edit of one side (see "Truth vs belief" below).
/**:
  ros__parameters:
    sample_period: 420.0e-6        # s, CMOT sample period

/**/plant:
  ros__parameters:
    substeps: 10                   # RK4 sub-steps per period (test_plant_convergence)
    output_delay_periods: 1        # the CMOT writes the current at the next sample interrupt
    mass: 40.0                     # kg: 400 N at 10 m/s^2 with the 30 kg T4 conveyor
    force_constant: 38.3
    continuous_current: 7.9
    peak_current: 25.0
    peak_force: 738.0
    current_loop: ideal
    friction_model: stick_slip     # Karnopp with breakaway and Stribeck region
    friction_breakaway: 40.0           # N, Sec. 4.3.1
    friction_coulomb_positive: 27.92   # N, Eq. 4.11
    friction_coulomb_negative: 26.34   # N
    friction_viscous_positive: 10.91   # N s/m
    friction_viscous_negative: 9.87    # N s/m
    friction_stribeck_velocity: 0.01   # m/s, not given by the thesis
    friction_stick_velocity: 1.0e-5    # m/s, Karnopp band
    # The cable chain is part of the measured friction of Eq. 4.11: no extra term.
    cable_chain_forces_positive: [0.0, 0.0]
    cable_chain_forces_negative: [0.0]
    cogging_amplitudes: [10.0]         # N, Eq. 4.12
    cogging_harmonics: [1.0]
    cogging_phases: [0.5]              # rad
    electrical_cycle: 0.06
    encoder_resolution: 0.5e-6
    initial_position: 0.2
    air_bearings: false                # caged ball guides: no air supply
    # Bearing dynamics (Sec. 3.1.2, 4.2) if motor_force_offset is set: preloaded ball
    # guides are a little stiffer and far less damped than the air pads.
    bearing_stiffness: 117.0e+6         # N/m: 42 N/um without preload, x 2.8 preloaded
    bearing_damping: 1.0e+4             # N s/m, the ball bearing of [14]
    # Error sources of Sec. 5.5 and 8.1, off here; uncomment to study one
    # (values are documented guesses, see ywagon_plant/config.py):
    # frame_mass: 100.0                # kg; with frame_stiffness 6e6 N/m the frame moves
    # frame_stiffness: 6.0e+6          # N/m  0.09 mm on a full-stroke move (Sec. 4.1)
    # output_delay: 100.0e-6           # s
    # frame_motion_amplitudes: [100.0e-6]     # m, Table 6.2: the rig shaken by hand
    # frame_motion_frequencies: [3.0]         # Hz
    # frame_motion_phases: [1.5708]           # rad: starts at rest

/**/servo:
  ros__parameters:
    mass: 40.0
    force_constant: 38.3
    current_limit: 25.0
    output_delay_periods: 1        # knows it: estimator and feedforward one period on
    encoder_resolution: 0.5e-6
    controller_poles_hz: [-100.0, -30.0, -80.0]  # Sec. 6: the MY100's poles
    observer_poles_hz: [-100.0, -100.1]
    velocity_estimator: luenberger
    feedforward_cogging: false       # Sec. 6: no cogging feedforward on the ball rig;
    cogging_amplitudes: [10.0]       #   its belief, Eq. 4.12, for when it is switched on
    cogging_harmonics: [1.0]
    cogging_phases: [0.5]            # rad
    max_velocity: 2.0
    max_acceleration: 10.0
    max_jerk: 666.6666666666666
    friction_coulomb_positive: 27.92   # the values measured in Sec. 4.3.1
    friction_coulomb_negative: 26.34
    friction_viscous_positive: 10.91
    friction_viscous_negative: 9.87
    static_friction: 40.0              # N, breakaway measured in Sec. 4.3.1 (supervision only)
    # Truth vs belief: the seed's mismatches, one servo line each (the plant keeps the truth)
    # force_constant: 27.08            # Sec. 6 / Fig. 4.3: Kf mix-up, the N/A_pk figure
    #                                  #   where the drive takes A_rms: believed/true =
    #                                  #   1/sqrt 2 (docs/calibration.md says why)
    # friction_coulomb_positive: 40.0  # Fig. 5.6: static friction set too high (the
    # friction_coulomb_negative: 40.0  #   breakaway force used as the sliding friction)
