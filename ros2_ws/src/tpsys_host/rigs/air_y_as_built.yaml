# Air-bearing Y rig as the thesis measured it: an overlay on air_y.yaml (the nodes read
# both, in this order: --params-file air_y.yaml --params-file air_y_as_built.yaml).
# Written by `ros2 run tpsys_host fit` (scripts/fit.sh); objective 0.4592 (--noise-seeds 1,2,3,4 --robust-draws 4).
# The servo keeps air_y.yaml's settings: only the plant, the truth, differs.  Each unknown, its bound and why: docs/calibration.md.
#
#   motor_force_factor = 0.903632 1 (bound 0.9 .. 1.1)
#   flying_height_force_factor = 0.835313 1 (bound 0.6 .. 1.0)
#   cmot_delay_periods = 2.0 periods (bound 1.0 .. 4.0)
#   amplifier_delay = 0.000102131 s (bound 0.0 .. 0.0005)
#   current_loop_bandwidth = 2127.11 Hz (bound 300.0 .. 5000.0)
#   current_noise = 0.0429193 A (bound 0.0 .. 0.1)
#   encoder_noise = 2.0e-08 m (bound 2.0e-08 .. 3.0e-07)
#   bearing_mount_stiffness = 1.06705e+06 N/m (bound 20000.0 .. 5.0e+06)
#   bearing_mount_damping_ratio = 0.0861699 1 (bound 0.01 .. 0.3)
#   motor_force_offset = 0.0320354 m (bound -0.05 .. 0.05)
/**/plant:
  ros__parameters:
    force_constant: 28.909435826052796
    peak_force: 557.053880930208
    friction_coulomb_positive: 5.57808696487024
    friction_coulomb_negative: 7.35190352338784
    friction_viscous_positive: 1.93232782544896
    friction_viscous_negative: 3.42686262794464
    cogging_amplitudes: [3.77407778408, 4.5288933408959995]
    magnetic_attraction: 2383.506512022104
    output_delay_periods: 2
    output_delay: 0.000102131
    current_loop: first_order
    current_loop_bandwidth: 2127.11
    current_noise: 0.0429193
    encoder_noise: 2.0e-08
    bearing_mount_stiffness: 1067050.0
    bearing_mount_damping_ratio: 0.0861699
    motor_force_offset: 0.0320354
