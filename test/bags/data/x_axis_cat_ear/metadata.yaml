rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    clock_mode: sim
    rig: "# X-axis emulated on the ball-bearing Y rig (thesis Sec. 2.1, 2.5.1 req.\
      \ 3): the same\n# Anorad motor and caged ball guides, the load cut to about\
      \ 10 kg, the X-wagon's\n# limits (35 m/s^2, 4.5 m/s) within the rig's 1.3 m\
      \ of travel.\n# /**/plant is the rig's truth, /**/servo the controller's belief\
      \ about it.\n/**:\n  ros__parameters:\n    sample_period: 420.0e-6        #\
      \ s, CMOT sample period\n\n/**/plant:\n  ros__parameters:\n    substeps: 10\
      \                   # RK4 sub-steps per period (test_plant_convergence)\n  \
      \  output_delay_periods: 1        # the CMOT writes the current at the next\
      \ sample interrupt\n    mass: 20.0                     # kg: wagon ~10 kg (incl.\
      \ 4 kg coil) + ~10 kg load\n    force_constant: 38.3\n    continuous_current:\
      \ 7.9\n    peak_current: 25.0\n    peak_force: 738.0              # N: 35 m/s^2\
      \ on 20 kg (700 N) plus friction at speed\n                                \
      \   # needs more at the end of a long acceleration\n    current_loop: ideal\n\
      \    friction_model: stick_slip     # ball guides as on the ball rig (Sec. 4.3.1);\
      \ the\n    friction_breakaway: 40.0           # lighter load changes mu * P\
      \ by < 1 N (Eq. 3.4)\n    friction_coulomb_positive: 27.92   # N, Eq. 4.11\n\
      \    friction_coulomb_negative: 26.34   # N\n    friction_viscous_positive:\
      \ 10.91   # N s/m\n    friction_viscous_negative: 9.87    # N s/m\n    friction_stribeck_velocity:\
      \ 0.01   # m/s, not given by the thesis\n    friction_stick_velocity: 1.0e-5\
      \    # m/s, Karnopp band\n    cable_chain_forces_positive: [0.0, 0.0]   # inside\
      \ the measured friction\n    cable_chain_forces_negative: [0.0]\n    cogging_amplitudes:\
      \ [10.0]         # N, Eq. 4.12: same motor and magnets\n    cogging_harmonics:\
      \ [1.0]\n    cogging_phases: [0.5]              # rad\n    electrical_cycle:\
      \ 0.06\n    encoder_resolution: 0.5e-6\n    initial_position: 0.1\n    end_stop_min:\
      \ -0.01\n    end_stop_max: 1.31\n    air_bearings: false\n    bearing_stiffness:\
      \ 117.0e+6        # N/m, preloaded ball guides (Sec. 3.1.2)\n    bearing_damping:\
      \ 1.0e+4            # N s/m\n    # At 4.5 m/s the back-EMF (Ke v = 204 V line\
      \ to line) uses most of the bus: the\n    # R-L current loop shows the amplifier's\
      \ voltage limit.  Off by default like on\n    # the Y rigs; uncomment to study\
      \ it:\n    # current_loop: rl_pi\n    # current_loop_bandwidth: 2000.0   # Hz\n\
      \n/**/servo:\n  ros__parameters:\n    mass: 20.0\n    force_constant: 38.3\n\
      \    current_limit: 25.0\n    output_delay_periods: 1        # knows it: estimator\
      \ and feedforward one period on\n    encoder_resolution: 0.5e-6\n    controller_poles_hz:\
      \ [-100.0, -30.0, -80.0]  # the ball rig's (MY100) poles, not tuned\n    observer_poles_hz:\
      \ [-100.0, -100.1]          #   for the lighter X-wagon\n    velocity_estimator:\
      \ luenberger\n    feedforward_cogging: false       # Sec. 6: no cogging feedforward\
      \ on the ball rig;\n    cogging_amplitudes: [10.0]       #   its belief, Eq.\
      \ 4.12, for when it is switched on\n    cogging_harmonics: [1.0]\n    cogging_phases:\
      \ [0.5]            # rad\n    max_velocity: 4.5              # m/s, Sec. 2.1\n\
      \    max_acceleration: 35.0         # m/s^2\n    max_jerk: 2333.3333333333335\
      \   # m/s^3: 35 m/s^2 over the 0.015 s smoothing time\n    travel_min: 0.0\n\
      \    travel_max: 1.3\n    friction_coulomb_positive: 27.92\n    friction_coulomb_negative:\
      \ 26.34\n    friction_viscous_positive: 10.91\n    friction_viscous_negative:\
      \ 9.87\n    static_friction: 40.0              # N, breakaway measured in Sec.\
      \ 4.3.1 (supervision only)\n"
    rig_file: /work/main/ros2_ws/install/tpsys_host/share/tpsys_host/rigs/x_axis.yaml
    scenario: "# The X-axis \"cat ear\" (thesis Sec. 2.5.1 req. 3c): fast, brake to\
      \ 1.8 m/s over the\n# camera (0.6-0.8 m), fast, stop.  For the x_axis rig, at\
      \ 30 m/s^2: at 35 m/s^2 and\n# 3.5 m/s the 20 kg wagon needs more than the motor's\
      \ 738 N peak force (\"as high as\n# possible below 35 m/s^2\", req. 3a).  About\
      \ 0.5 s.\nname: cat_ear\nstart_time: 0.05\nmoves:\n  - {by: 1.1, profile: cat_ear,\
      \ cruise_velocity: 1.8, window_start: 0.6, window_end: 0.8,\n     max_acceleration:\
      \ 30.0, hold: 0.1}\n"
    scenario_file: /work/main/ros2_ws/install/tpsys_host/share/tpsys_host/scenarios/cat_ear.yaml
  duration:
    nanoseconds: 732480000
  files:
  - duration:
      nanoseconds: 732480000
    message_count: 192
    path: x_axis_cat_ear.mcap
    starting_time:
      nanoseconds_since_epoch: 1000000000
  message_count: 192
  relative_file_paths:
  - x_axis_cat_ear.mcap
  ros_distro: jazzy
  starting_time:
    nanoseconds_since_epoch: 1000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 79
    topic_metadata:
      name: /ywagon/servo_state_batch
      offered_qos_profiles: ''
      serialization_format: cdr
      type: ywagon_msgs/msg/ServoStateBatch
      type_description_hash: RIHS01_8b6d9832efacbdb5d2f7e44a89b084970ae943413946c6c5a125e5885360413a
  - message_count: 80
    topic_metadata:
      name: /ywagon/plant_truth_batch
      offered_qos_profiles: ''
      serialization_format: cdr
      type: ywagon_msgs/msg/PlantTruthBatch
      type_description_hash: RIHS01_f689ad76eb253cfae25dfab6b9615dc18e731bb923d0f9603c57d0e6e41a5324
  - message_count: 30
    topic_metadata:
      name: /ywagon/servo_status
      offered_qos_profiles: ''
      serialization_format: cdr
      type: ywagon_msgs/msg/ServoStatus
      type_description_hash: RIHS01_0005fa87f9fe3504e5160136621655d3551cef63ef8af871efa0627c05f07cc1
  - message_count: 1
    topic_metadata:
      name: /ywagon/move_command
      offered_qos_profiles: ''
      serialization_format: cdr
      type: ywagon_msgs/msg/MoveCommand
      type_description_hash: RIHS01_b8c917c66997f03360c9e0a5cdb807c170ab35dc75238a968d4f0f24de634842
  - message_count: 0
    topic_metadata:
      name: /ywagon/air_pressure
      offered_qos_profiles: ''
      serialization_format: cdr
      type: sensor_msgs/msg/FluidPressure
      type_description_hash: RIHS01_22dfb2b145a0bd5a31a1ac3882a1b32148b51d9b2f3bab250290d66f3595bc32
  - message_count: 0
    topic_metadata:
      name: /ywagon/fault_command
      offered_qos_profiles: ''
      serialization_format: cdr
      type: ywagon_msgs/msg/FaultCommand
      type_description_hash: RIHS01_280fb6fd6b0a9b864af7f67854e6faa597aea7896e1a37aa53e4da75e9e908f3
  - message_count: 2
    topic_metadata:
      name: /diagnostics
      offered_qos_profiles: ''
      serialization_format: cdr
      type: diagnostic_msgs/msg/DiagnosticArray
      type_description_hash: RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
  version: 9
