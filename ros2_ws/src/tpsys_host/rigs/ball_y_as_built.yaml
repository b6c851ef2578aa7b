# Ball-bearing Y rig as the thesis measured it: an overlay on ball_y.yaml (the nodes read
# both, in this order: --params-file ball_y.yaml --params-file ball_y_as_built.yaml).
# Written by `ros2 run tpsys_host fit` (scripts/fit.sh); objective 0.4592 (--noise-seeds 1,2,3,4 --robust-draws 4).
# The servo keeps ball_y.yaml's settings: only the plant, the truth, differs.  Each unknown, its bound and why: docs/calibration.md.
#
#   motor_force_factor = 0.903632 1 (bound 0.9 .. 1.1)
#   cmot_delay_periods = 2.0 periods (bound 1.0 .. 4.0)
#   amplifier_delay = 0.000102131 s (bound 0.0 .. 0.0005)
#   current_loop_bandwidth = 2127.11 Hz (bound 300.0 .. 5000.0)
#   current_noise = 0.0429193 A (bound 0.0 .. 0.1)
#   encoder_noise = 2.0e-08 m (bound 2.0e-08 .. 3.0e-07)
#   friction_stribeck_velocity = 6.78996e-05 m/s (bound 1.0e-05 .. 0.01)
#   friction_presliding_distance = 2.0e-05 m (bound 5.0e-07 .. 2.0e-05)
#   friction_breakaway = 30.0 N (bound 30.0 .. 45.0)
/**/plant:
  ros__parameters:
    force_constant: 34.6091056
    peak_force: 666.880416
    friction_coulomb_positive: 25.22940544
    friction_coulomb_negative: 23.80166688
    friction_viscous_positive: 9.85862512
    friction_viscous_negative: 8.91884784
    cogging_amplitudes: [9.03632]
    output_delay_periods: 2
    output_delay: 0.000102131
    current_loop: first_order
    current_loop_bandwidth: 2127.11
    current_noise: 0.0429193
    encoder_noise: 2.0e-08
    friction_stribeck_velocity: 6.78996e-05
    friction_presliding_distance: 2.0e-05
    friction_breakaway: 30.0
