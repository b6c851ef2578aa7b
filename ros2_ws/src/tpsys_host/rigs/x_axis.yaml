# X-axis emulated on the ball-bearing Y rig (thesis Sec. 2.1, 2.5.1 req. 3): the same
# Anorad motor and caged ball guides, the load cut to about 10 kg, the X-wagon's
# limits (35 m/s^2, 4.5 m/s) within the rig's 1.3 m of travel.
# /**/plant is the rig's truth, /**/servo the controller's belief about it.
/**:
  ros__parameters:
    sample_period: 420.0e-6        # s, CMOT sample period

/**/plant:
  ros__parameters:
    substeps: 10                   # RK4 sub-steps per period (test_plant_convergence)
    output_delay_periods: 1        # the CMOT writes the current at the next sample interrupt
    mass: 20.0                     # kg: wagon ~10 kg (incl. 4 kg coil) + ~10 kg load
    force_constant: 38.3
    continuous_current: 7.9
    peak_current: 25.0
    peak_force: 738.0              # N: 35 m/s^2 on 20 kg (700 N) plus friction at speed
                                   # needs more at the end of a long acceleration
    current_loop: ideal
    friction_model: stick_slip     # ball guides as on the ball rig (Sec. 4.3.1); the
    friction_breakaway: 40.0           # lighter load changes mu * P by < 1 N (Eq. 3.4)
    friction_coulomb_positive: 27.92   # N, Eq. 4.11
    friction_coulomb_negative: 26.34   # N
    friction_viscous_positive: 10.91   # N s/m
    friction_viscous_negative: 9.87    # N s/m
    friction_stribeck_velocity: 0.01   # m/s, not given by the thesis
    friction_stick_velocity: 1.0e-5    # m/s, Karnopp band
    cable_chain_forces_positive: [0.0, 0.0]   # inside the measured friction
    cable_chain_forces_negative: [0.0]
    cogging_amplitudes: [10.0]         # N, Eq. 4.12: same motor and magnets
    cogging_harmonics: [1.0]
    cogging_phases: [0.5]              # rad
    electrical_cycle: 0.06
    encoder_resolution: 0.5e-6
    initial_position: 0.1
    end_stop_min: -0.01
    end_stop_max: 1.31
    air_bearings: false
    bearing_stiffness: 117.0e+6        # N/m, preloaded ball guides (Sec. 3.1.2)
    bearing_damping: 1.0e+4            # N s/m
    # At 4.5 m/s the back-EMF (Ke v = 204 V line to line) uses most of the bus: the
    # R-L current loop shows the amplifier's voltage limit.  Off by default like on
    # the Y rigs; uncomment to study it:
    # current_loop: rl_pi
    # current_loop_bandwidth: 2000.0   # Hz

/**/servo:
  ros__parameters:
    mass: 20.0
    force_constant: 38.3
    current_limit: 25.0
    output_delay_periods: 1        # knows it: estimator and feedforward one period on
    encoder_resolution: 0.5e-6
    controller_poles_hz: [-100.0, -30.0, -80.0]  # the ball rig's (MY100) poles, not tuned
    observer_poles_hz: [-100.0, -100.1]          #   for the lighter X-wagon
    velocity_estimator: luenberger
    feedforward_cogging: false       # Sec. 6: no cogging feedforward on the ball rig;
    cogging_amplitudes: [10.0]       #   its belief, Eq. 4.12, for when it is switched on
    cogging_harmonics: [1.0]
    cogging_phases: [0.5]            # rad
    max_velocity: 4.5              # m/s, Sec. 2.1
    max_acceleration: 35.0         # m/s^2
    max_jerk: 2333.3333333333335   # m/s^3: 35 m/s^2 over the 0.015 s smoothing time
    travel_min: 0.0
    travel_max: 1.3
    friction_coulomb_positive: 27.92
    friction_coulomb_negative: 26.34
    friction_viscous_positive: 10.91
    friction_viscous_negative: 9.87
    static_friction: 40.0              # N, breakaway measured in Sec. 4.3.1 (supervision only)
