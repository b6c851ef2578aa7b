# Ball-bearing Y rig as the thesis measured it: an overlay on ball_y.yaml (the nodes read
# both, in this order: --params-file ball_y.yaml --params-file ball_y_as_built.yaml).
# Written by `ros2 run tpsys_host fit` (scripts/fit.sh); objective 0.4644 (--noise-seeds 1 --robust-draws 3).
# The servo keeps ball_y.yaml's settings: only the plant, the truth, differs.  Each unknown, its bound and why: docs/calibration.md.
#
#   motor_force_factor = 0.9 1 (bound 0.9 .. 1.1)
#   cmot_delay_periods = 2.0 periods (bound 1.0 .. 4.0)
#   amplifier_delay = 6.42504e-05 s (bound 0.0 .. 0.0005)
#   current_loop_bandwidth = 1052.25 Hz (bound 300.0 .. 5000.0)
#   current_noise = 0.0429193 A (bound 0.0 .. 0.1)
#   encoder_noise = 5.85934e-08 m (bound 2.0e-08 .. 3.0e-07)
#   friction_stribeck_velocity = 7.60038e-05 m/s (bound 1.0e-05 .. 0.01)
#   friction_presliding_distance = 2.0e-05 m (bound 5.0e-07 .. 2.0e-05)
#   friction_breakaway = 30.0 N (bound 30.0 .. 45.0)
/**/plant:
  ros__parameters:
    force_constant: 34.47
    peak_force: 664.2
    friction_coulomb_positive: 25.128000000000004
    friction_coulomb_negative: 23.706
    friction_viscous_positive: 9.819
    friction_viscous_negative: 8.883
    cogging_amplitudes: [9.0]
    output_delay_periods: 2
    output_delay: 6.42504e-05
    current_loop: first_order
    current_loop_bandwidth: 1052.25
    current_noise: 0.0429193
    encoder_noise: 5.85934e-08
    friction_stribeck_velocity: 7.60038e-05
    friction_presliding_distance: 2.0e-05
    friction_breakaway: 30.0
