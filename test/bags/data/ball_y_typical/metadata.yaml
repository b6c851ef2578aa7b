rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    clock_mode: sim
    rig: "# Ball-bearing Y-axis test rig, as in the MY100 (thesis Sec. 4.3, 6).\n\
      # /**/plant is the rig's truth, /**/servo the controller's belief about it:\
      \ a mismatch\n# is an edit of one side (see \"Truth vs belief\" below).\n/**:\n\
      \  ros__parameters:\n    sample_period: 420.0e-6        # s, CMOT sample period\n\
      \n/**/plant:\n  ros__parameters:\n    substeps: 10                   # RK4 sub-steps\
      \ per period (test_plant_convergence)\n    output_delay_periods: 1        #\
      \ the CMOT writes the current at the next sample interrupt\n    mass: 40.0 \
      \                    # kg: 400 N at 10 m/s^2 with the 30 kg T4 conveyor\n  \
      \  force_constant: 38.3\n    continuous_current: 7.9\n    peak_current: 25.0\n\
      \    peak_force: 738.0\n    current_loop: ideal\n    friction_model: stick_slip\
      \     # Karnopp with breakaway and Stribeck region\n    friction_breakaway:\
      \ 40.0           # N, Sec. 4.3.1\n    friction_coulomb_positive: 27.92   # N,\
      \ Eq. 4.11\n    friction_coulomb_negative: 26.34   # N\n    friction_viscous_positive:\
      \ 10.91   # N s/m\n    friction_viscous_negative: 9.87    # N s/m\n    friction_stribeck_velocity:\
      \ 0.01   # m/s, not given by the thesis\n    friction_stick_velocity: 1.0e-5\
      \    # m/s, Karnopp band\n    # The cable chain is part of the measured friction\
      \ of Eq. 4.11: no extra term.\n    cable_chain_forces_positive: [0.0, 0.0]\n\
      \    cable_chain_forces_negative: [0.0]\n    cogging_amplitudes: [10.0]    \
      \     # N, Eq. 4.12\n    cogging_harmonics: [1.0]\n    cogging_phases: [0.5]\
      \              # rad\n    electrical_cycle: 0.06\n    encoder_resolution: 0.5e-6\n\
      \    initial_position: 0.2\n    air_bearings: false                # caged ball\
      \ guides: no air supply\n    # Bearing dynamics (Sec. 3.1.2, 4.2) if motor_force_offset\
      \ is set: preloaded ball\n    # guides are a little stiffer and far less damped\
      \ than the air pads.\n    bearing_stiffness: 117.0e+6         # N/m: 42 N/um\
      \ without preload, x 2.8 preloaded\n    bearing_damping: 1.0e+4            \
      \ # N s/m, the ball bearing of [14]\n    # Error sources of Sec. 5.5 and 8.1,\
      \ off here; uncomment to study one\n    # (values are documented guesses, see\
      \ ywagon_plant/config.py):\n    # frame_mass: 100.0                # kg; with\
      \ frame_stiffness 6e6 N/m the frame moves\n    # frame_stiffness: 6.0e+6   \
      \       # N/m  0.09 mm on a full-stroke move (Sec. 4.1)\n    # output_delay:\
      \ 100.0e-6           # s\n    # frame_motion_amplitudes: [100.0e-6]     # m,\
      \ Table 6.2: the rig shaken by hand\n    # frame_motion_frequencies: [3.0] \
      \        # Hz\n    # frame_motion_phases: [1.5708]           # rad: starts at\
      \ rest\n\n/**/servo:\n  ros__parameters:\n    mass: 40.0\n    force_constant:\
      \ 38.3\n    current_limit: 25.0\n    output_delay_periods: 1        # knows\
      \ it: estimator and feedforward one period on\n    encoder_resolution: 0.5e-6\n\
      \    controller_poles_hz: [-100.0, -30.0, -80.0]  # Sec. 6: the MY100's poles\n\
      \    observer_poles_hz: [-100.0, -100.1]\n    velocity_estimator: luenberger\n\
      \    feedforward_cogging: false       # Sec. 6: no cogging feedforward on the\
      \ ball rig;\n    cogging_amplitudes: [10.0]       #   its belief, Eq. 4.12,\
      \ for when it is switched on\n    cogging_harmonics: [1.0]\n    cogging_phases:\
      \ [0.5]            # rad\n    max_velocity: 2.0\n    max_acceleration: 10.0\n\
      \    max_jerk: 666.6666666666666\n    friction_coulomb_positive: 27.92   # the\
      \ values measured in Sec. 4.3.1\n    friction_coulomb_negative: 26.34\n    friction_viscous_positive:\
      \ 10.91\n    friction_viscous_negative: 9.87\n    static_friction: 40.0    \
      \          # N, breakaway measured in Sec. 4.3.1 (supervision only)\n    # Truth\
      \ vs belief: the seed's mismatches, one servo line each (the plant keeps the\
      \ truth)\n    # force_constant: 27.08            # Sec. 6 / Fig. 4.3: Kf mix-up,\
      \ the N/A_pk figure\n    #                                  #   where the drive\
      \ takes A_rms: believed/true =\n    #                                  #   1/sqrt\
      \ 2 (docs/calibration.md says why)\n    # friction_coulomb_positive: 40.0  #\
      \ Fig. 5.6: static friction set too high (the\n    # friction_coulomb_negative:\
      \ 40.0  #   breakaway force used as the sliding friction)\n"
    rig_file: /work/main/ros2_ws/install/tpsys_host/share/tpsys_host/rigs/ball_y.yaml
    scenario: "# The typical cases of thesis Sec. 2.5.2 on a Y rig, for the regression\
      \ bags: a long\n# point-to-point move over the whole axis, a short one (20-100\
      \ mm), constant speed, and\n# constant speed at 20 mm/s (few encoder counts\
      \ per period).  About 1.7 s.\nname: typical\nstart_time: 0.05\nmoves:\n  - {target:\
      \ 1.3, hold: 0.1}                                              # 1.1 m\n  -\
      \ {by: -0.05, hold: 0.1}                                                # 50\
      \ mm\n  - {by: -0.1, profile: constant_velocity, cruise_velocity: 0.5, hold:\
      \ 0.1}\n  - {by: -0.004, profile: constant_velocity, cruise_velocity: 0.02,\
      \ hold: 0.1}\n"
    scenario_file: /work/main/ros2_ws/install/tpsys_host/share/tpsys_host/scenarios/typical.yaml
  duration:
    nanoseconds: 1989540000
  files:
  - duration:
      nanoseconds: 1989540000
    message_count: 521
    path: ball_y_typical.mcap
    starting_time:
      nanoseconds_since_epoch: 1000000000
  message_count: 521
  relative_file_paths:
  - ball_y_typical.mcap
  ros_distro: jazzy
  starting_time:
    nanoseconds_since_epoch: 1000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 219
    topic_metadata:
      name: /ywagon/servo_state_batch
      offered_qos_profiles: ''
      serialization_format: cdr
      type: ywagon_msgs/msg/ServoStateBatch
      type_description_hash: RIHS01_8b6d9832efacbdb5d2f7e44a89b084970ae943413946c6c5a125e5885360413a
  - message_count: 218
    topic_metadata:
      name: /ywagon/plant_truth_batch
      offered_qos_profiles: ''
      serialization_format: cdr
      type: ywagon_msgs/msg/PlantTruthBatch
      type_description_hash: RIHS01_f689ad76eb253cfae25dfab6b9615dc18e731bb923d0f9603c57d0e6e41a5324
  - message_count: 73
    topic_metadata:
      name: /ywagon/servo_status
      offered_qos_profiles: ''
      serialization_format: cdr
      type: ywagon_msgs/msg/ServoStatus
      type_description_hash: RIHS01_0005fa87f9fe3504e5160136621655d3551cef63ef8af871efa0627c05f07cc1
  - message_count: 4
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
  - message_count: 7
    topic_metadata:
      name: /diagnostics
      offered_qos_profiles: ''
      serialization_format: cdr
      type: diagnostic_msgs/msg/DiagnosticArray
      type_description_hash: RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
  version: 9
