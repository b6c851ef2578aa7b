# Air-bearing Y-axis test rig (thesis Sec. 2.3, 4.4, 5.6.5).
# /**/plant is the rig's truth, /**/servo the controller's belief about it: a mismatch
# is an edit of one side (see "Truth vs belief" below).
/**:
  ros__parameters:
    sample_period: 420.0e-6        # s, CMOT sample period

/**/plant:
  ros__parameters:
    substeps: 10                   # RK4 sub-steps per period (test_plant_convergence)
    output_delay_periods: 1        # the CMOT writes the current at the next sample interrupt
    mass: 30.0                     # kg: wagon ~10 kg (incl. 4 kg coil) + 20 kg of weights
    force_constant: 38.3           # N/A, Anorad LCK-S-3-P-NC
    continuous_current: 7.9        # A
    peak_current: 25.0             # A, amplifier limit = +-10 V on the reference line
    peak_force: 738.0              # N at the peak current (Kf falls off above 7.9 A)
    current_loop: ideal            # Sec. 4.3: the amplifier as an ideal current source
    friction_model: smooth         # no stick-slip; force falls smoothly to zero (Sec. 4.4.1)
    friction_coulomb_positive: 7.39    # N, Eq. 4.13 (cable chain)
    friction_coulomb_negative: 9.74    # N
    friction_viscous_positive: 2.56    # N s/m
    friction_viscous_negative: 4.54    # N s/m
    friction_smoothing_velocity: 0.005 # m/s, not given by the thesis
    # Sec. 5.3: slow cable-chain force on top of Eq. 4.13 (amplitudes and places not given)
    cable_chain_forces_positive: [1.5, 2.0]     # N, v > 0: before the chain falls into
    cable_chain_positions_positive: [0.8, 1.3]  # m   its holder, and at the end of the axis
    cable_chain_forces_negative: [2.5]          # N, v < 0: where the chain is lifted out
    cable_chain_positions_negative: [0.5]       # m
    cable_chain_width: 0.1                      # m
    cogging_amplitudes: [5.0, 6.0]     # N, Eq. 4.14 with a true second harmonic
    cogging_harmonics: [1.0, 2.0]
    cogging_phases: [1.8, 2.0]         # rad
    electrical_cycle: 0.06             # m
    encoder_resolution: 0.5e-6         # m per count
    initial_position: 0.2              # m
    air_bearings: true
    air_supply_pressure: 701325.0      # Pa absolute: 6 bar gauge (Sec. 4.1)
    air_lift_pressure: 501325.0        # Pa absolute: 4 bar gauge, pads rated 4-5.5 bar
    air_pressure_time_constant: 1.0    # s, not given by the thesis
    pad_friction_coefficient: 0.15     # touched-down porous carbon pads, not given
    # Error sources of Sec. 5.5 and 8.1, off here; uncomment to study one
    # (values are documented guesses, see ywagon_plant/config.py):
    # payload_mass: 20.0               # kg of the 30: the loose weights on their bolt
    # payload_frequency: 40.0          # Hz, wagon-payload mode
    # payload_damping_ratio: 0.03
    # frame_mass: 100.0                # kg; with frame_stiffness 6e6 N/m the frame moves
    # frame_stiffness: 6.0e+6          # N/m  0.09 mm on a full-stroke move (Sec. 4.1)
    # frame_damping_ratio: 0.2
    # output_delay: 100.0e-6           # s from the sample instant to the new current
    # dac_bits: 16                     # +-10 V reference line
    # current_loop: rl_pi              # R-L winding, back-EMF, PI current loop ...
    # current_loop_bandwidth: 2000.0   # Hz
    # disturbance_force_amplitudes: [2.0]     # N, vibration from the other axes
    # disturbance_force_frequencies: [35.0]   # Hz
    # disturbance_force_phases: [0.0]         # rad
    # frame_motion_amplitudes: [100.0e-6]     # m, Table 6.2: the rig shaken by hand
    # frame_motion_frequencies: [3.0]         # Hz
    # frame_motion_phases: [1.5708]           # rad: starts at rest
    # motor_force_offset: 0.1          # m, Sec. 4.2: r_F; the read head then reads
    # bearing_damping: 1300.0          # N s/m  r_enc sin(dphi) off (Eq. 4.8)
    # force_ripple_amplitudes: [0.02]  # Eq. 3.7, Kf(x) = Kf (1 + 0.02 sin(...))
    # force_ripple_harmonics: [1.0]
    # force_ripple_phases: [0.0]

/**/servo:
  ros__parameters:
    mass: 30.0
    force_constant: 38.3
    current_limit: 25.0
    output_delay_periods: 1        # knows it: estimator and feedforward one period on
    encoder_resolution: 0.5e-6
    # Sec. 5.6.5, the seed's final air-rig controller (used for Table D.1): state
    # feedback, dual observer, friction and cogging feedforward.
    controller_poles_hz: [-70.0, -50.0, -40.0]
    observer_poles_hz: [-100.0, -100.0]
    velocity_estimator: dual_observer
    feedforward_cogging: true        # Sec. 5.3: the feedforward tuned on the rig, Eq. 5.5's
    cogging_amplitudes: [2.0, 4.0]   #   belief (N) about the plant's Eq. 4.14 truth
    cogging_harmonics: [1.0, 2.0]    #   (5 and 6 N) above
    cogging_phases: [1.8, 2.0]       # rad
    max_velocity: 2.0
    max_acceleration: 10.0
    max_jerk: 666.6666666666666    # m/s^3: 10 m/s^2 over the 0.015 s smoothing time
    friction_coulomb_positive: 7.39
    friction_coulomb_negative: 9.74
    friction_viscous_positive: 2.56
    friction_viscous_negative: 4.54
    air_pressure_min: 651325.0       # Pa absolute: 5.5 bar gauge, the top of the pads'
                                     #   rating (Sec. 8.2: detect a supply loss and stop):
                                     #   reached 0.09 s after a cut, 0.32 s before the pads
                                     #   touch down (plant: 4 bar lift, 1 s time constant),
                                     #   room for the 0.215 s stop from 2 m/s
    # Truth vs belief: the seed's mismatches, one servo line each (the plant keeps the truth)
    # force_constant: 27.08          # Sec. 6: Kf mix-up, the N/A_pk figure where the drive
    #                                #   takes A_rms: believed/true = 1/sqrt 2 (the loop 1.41x
    #                                #   too stiff; docs/calibration.md says why)
    # friction_coulomb_positive: 12.0  # Fig. 5.6: static friction set too high
    # velocity_estimator: luenberger   # Sec. 5.4-5.5: the first controller (benchmark of
    # feedforward_cogging: false       #   Tables 5.1-5.4), without the later additions
    # The cable-chain terms above have no counterpart here: the feedforward never knows
    # them (Sec. 5.3).
