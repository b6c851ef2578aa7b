# Air-bearing Y rig as the thesis measured it: an overlay on air_y.yaml (the nodes read
# both, in this order: --params-file air_y.yaml --params-file air_y_as_built.yaml).
# Written by `ros2 run tpsys_host fit` (scripts/fit.sh); objective 0.4613.  The servo keeps air_y.yaml's
# settings: only the plant, the truth, differs.  Each unknown, its bound and why: docs/calibration.md.
#
#   motor_force_factor = 0.9 1 (bound 0.9 .. 1.1)
#   flying_height_force_factor = 0.848808 1 (bound 0.6 .. 1.0)
#   cmot_delay_periods = 2.0 periods (bound 1.0 .. 4.0)
#   amplifier_delay = 7.00817e-05 s (bound 0.0 .. 0.0005)
#   current_loop_bandwidth = 1185.13 Hz (bound 300.0 .. 5000.0)
#   current_noise = 0.0563398 A (bound 0.0 .. 0.1)
#   encoder_noise = 5.85934e-08 m (bound 0.0 .. 3.0e-07)
#   bearing_mount_stiffness = 997413.0 N/m (bound 20000.0 .. 5.0e+06)
#   bearing_mount_damping_ratio = 0.100831 1 (bound 0.01 .. 0.3)
#   motor_force_offset = 0.0358302 m (bound -0.05 .. 0.05)
/**/plant:
  ros__parameters:
    force_constant: 29.258411759999998
    peak_force: 563.7782736
    friction_coulomb_positive: 6.651
    friction_coulomb_negative: 8.766
    friction_viscous_positive: 2.3040000000000003
    friction_viscous_negative: 4.086
    cogging_amplitudes: [4.5, 5.4]
    magnetic_attraction: 2461.1426712714238
    output_delay_periods: 2
    output_delay: 7.00817e-05
    current_loop: first_order
    current_loop_bandwidth: 1185.13
    current_noise: 0.0563398
    encoder_noise: 5.85934e-08
    bearing_mount_stiffness: 997413.0
    bearing_mount_damping_ratio: 0.100831
    motor_force_offset: 0.0358302
