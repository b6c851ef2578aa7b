rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    clock_mode: sim
    rig: "# Air-bearing Y-axis test rig (thesis Sec. 2.3, 4.4, 5.6.5).\n# /**/plant\
      \ is the rig's truth, /**/servo the controller's belief about it: a mismatch\n\
      # is an edit of one side (see \"Truth vs belief\" below).\n/**:\n  ros__parameters:\n\
      \    sample_period: 420.0e-6        # s, CMOT sample period\n\n/**/plant:\n\
      \  ros__parameters:\n    substeps: 10                   # RK4 sub-steps per\
      \ period (test_plant_convergence)\n    output_delay_periods: 1        # the\
      \ CMOT writes the current at the next sample interrupt\n    mass: 30.0     \
      \                # kg: wagon ~10 kg (incl. 4 kg coil) + 20 kg of weights\n \
      \   force_constant: 38.3           # N/A, Anorad LCK-S-3-P-NC\n    continuous_current:\
      \ 7.9        # A\n    peak_current: 25.0             # A, amplifier limit =\
      \ +-10 V on the reference line\n    peak_force: 738.0              # N at the\
      \ peak current (Kf falls off above 7.9 A)\n    current_loop: ideal         \
      \   # Sec. 4.3: the amplifier as an ideal current source\n    friction_model:\
      \ smooth         # no stick-slip; force falls smoothly to zero (Sec. 4.4.1)\n\
      \    friction_coulomb_positive: 7.39    # N, Eq. 4.13 (cable chain)\n    friction_coulomb_negative:\
      \ 9.74    # N\n    friction_viscous_positive: 2.56    # N s/m\n    friction_viscous_negative:\
      \ 4.54    # N s/m\n    friction_smoothing_velocity: 0.005 # m/s, not given by\
      \ the thesis\n    # Sec. 5.3: slow cable-chain force on top of Eq. 4.13 (amplitudes\
      \ and places not given)\n    cable_chain_forces_positive: [1.5, 2.0]     # N,\
      \ v > 0: before the chain falls into\n    cable_chain_positions_positive: [0.8,\
      \ 1.3]  # m   its holder, and at the end of the axis\n    cable_chain_forces_negative:\
      \ [2.5]          # N, v < 0: where the chain is lifted out\n    cable_chain_positions_negative:\
      \ [0.5]       # m\n    cable_chain_width: 0.1                      # m\n   \
      \ cogging_amplitudes: [5.0, 6.0]     # N, Eq. 4.14 with a true second harmonic\n\
      \    cogging_harmonics: [1.0, 2.0]\n    cogging_phases: [1.8, 2.0]         #\
      \ rad\n    electrical_cycle: 0.06             # m\n    encoder_resolution: 0.5e-6\
      \         # m per count\n    initial_position: 0.2              # m\n    air_bearings:\
      \ true\n    air_supply_pressure: 701325.0      # Pa absolute: 6 bar gauge (Sec.\
      \ 4.1)\n    air_lift_pressure: 501325.0        # Pa absolute: 4 bar gauge, pads\
      \ rated 4-5.5 bar\n    air_pressure_time_constant: 1.0    # s, not given by\
      \ the thesis\n    pad_friction_coefficient: 0.15     # touched-down porous carbon\
      \ pads, not given\n    # Error sources of Sec. 5.5 and 8.1, off here; uncomment\
      \ to study one\n    # (values are documented guesses, see ywagon_plant/config.py):\n\
      \    # payload_mass: 20.0               # kg of the 30: the loose weights on\
      \ their bolt\n    # payload_frequency: 40.0          # Hz, wagon-payload mode\n\
      \    # payload_damping_ratio: 0.03\n    # frame_mass: 100.0                #\
      \ kg; with frame_stiffness 6e6 N/m the frame moves\n    # frame_stiffness: 6.0e+6\
      \          # N/m  0.09 mm on a full-stroke move (Sec. 4.1)\n    # frame_damping_ratio:\
      \ 0.2\n    # output_delay: 100.0e-6           # s from the sample instant to\
      \ the new current\n    # dac_bits: 16                     # +-10 V reference\
      \ line\n    # current_loop: rl_pi              # R-L winding, back-EMF, PI current\
      \ loop ...\n    # current_loop_bandwidth: 2000.0   # Hz\n    # disturbance_force_amplitudes:\
      \ [2.0]     # N, vibration from the other axes\n    # disturbance_force_frequencies:\
      \ [35.0]   # Hz\n    # disturbance_force_phases: [0.0]         # rad\n    #\
      \ frame_motion_amplitudes: [100.0e-6]     # m, Table 6.2: the rig shaken by\
      \ hand\n    # frame_motion_frequencies: [3.0]         # Hz\n    # frame_motion_phases:\
      \ [1.5708]           # rad: starts at rest\n    # motor_force_offset: 0.1  \
      \        # m, Sec. 4.2: r_F; the read head then reads\n    # bearing_damping:\
      \ 1300.0          # N s/m  r_enc sin(dphi) off (Eq. 4.8)\n    # force_ripple_amplitudes:\
      \ [0.02]  # Eq. 3.7, Kf(x) = Kf (1 + 0.02 sin(...))\n    # force_ripple_harmonics:\
      \ [1.0]\n    # force_ripple_phases: [0.0]\n\n/**/servo:\n  ros__parameters:\n\
      \    mass: 30.0\n    force_constant: 38.3\n    current_limit: 25.0\n    output_delay_periods:\
      \ 1        # knows it: estimator and feedforward one period on\n    encoder_resolution:\
      \ 0.5e-6\n    # Sec. 5.6.5, the seed's final air-rig controller (used for Table\
      \ D.1): state\n    # feedback, dual observer, friction and cogging feedforward.\n\
      \    controller_poles_hz: [-70.0, -50.0, -40.0]\n    observer_poles_hz: [-100.0,\
      \ -100.0]\n    velocity_estimator: dual_observer\n    feedforward_cogging: true\
      \        # Sec. 5.3: the feedforward tuned on the rig, Eq. 5.5's\n    cogging_amplitudes:\
      \ [2.0, 4.0]   #   belief (N) about the plant's Eq. 4.14 truth\n    cogging_harmonics:\
      \ [1.0, 2.0]    #   (5 and 6 N) above\n    cogging_phases: [1.8, 2.0]      \
      \ # rad\n    max_velocity: 2.0\n    max_acceleration: 10.0\n    max_jerk: 666.6666666666666\
      \    # m/s^3: 10 m/s^2 over the 0.015 s smoothing time\n    friction_coulomb_positive:\
      \ 7.39\n    friction_coulomb_negative: 9.74\n    friction_viscous_positive:\
      \ 2.56\n    friction_viscous_negative: 4.54\n    air_pressure_min: 651325.0\
      \       # Pa absolute: 5.5 bar gauge, the top of the pads'\n               \
      \                      #   rating (Sec. 8.2: detect a supply loss and stop):\n\
      \                                     #   reached 0.09 s after a cut, 0.32 s\
      \ before the pads\n                                     #   touch down (plant:\
      \ 4 bar lift, 1 s time constant),\n                                     #  \
      \ room for the 0.215 s stop from 2 m/s\n    # Truth vs belief: the seed's mismatches,\
      \ one servo line each (the plant keeps the truth)\n    # force_constant: 27.08\
      \          # Sec. 6: Kf mix-up, the N/A_pk figure where the drive\n    #   \
      \                             #   takes A_rms: believed/true = 1/sqrt 2 (the\
      \ loop 1.41x\n    #                                #   too stiff; docs/calibration.md\
      \ says why)\n    # friction_coulomb_positive: 12.0  # Fig. 5.6: static friction\
      \ set too high\n    # velocity_estimator: luenberger   # Sec. 5.4-5.5: the first\
      \ controller (benchmark of\n    # feedforward_cogging: false       #   Tables\
      \ 5.1-5.4), without the later additions\n    # The cable-chain terms above have\
      \ no counterpart here: the feedforward never knows\n    # them (Sec. 5.3).\n"
    rig_file: /work/main/ros2_ws/install/tpsys_host/share/tpsys_host/rigs/air_y.yaml
    scenario: "# Thesis Sec. 8.2: the air supply fails during a fast move.  On air_y\
      \ the servo detects the\n# falling pressure (air_pressure_min) and stops the\
      \ wagon before the pads touch down.\nname: air_loss\nstart_time: 0.1\nmoves:\n\
      \  - {by: 0.8, hold: 0.3}\nfaults:\n  - {at: 0.3, fault: air_pressure_loss}\
      \   # s after step 0, at full speed\n# s of records after the servo's fault:\
      \ to past the pads' touch-down (0.41 s after the cut)\nobserve: 0.35\n"
    scenario_file: /work/main/ros2_ws/install/tpsys_host/share/tpsys_host/scenarios/air_loss.yaml
  duration:
    nanoseconds: 828660000
  files:
  - duration:
      nanoseconds: 828660000
    message_count: 305
    path: air_y_air_loss.mcap
    starting_time:
      nanoseconds_since_epoch: 1000000000
  message_count: 305
  relative_file_paths:
  - air_y_air_loss.mcap
  ros_distro: jazzy
  starting_time:
    nanoseconds_since_epoch: 1000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 92
    topic_metadata:
      name: /ywagon/servo_state_batch
      offered_qos_profiles: ''
      serialization_format: cdr
      type: ywagon_msgs/msg/ServoStateBatch
      type_description_hash: RIHS01_8b6d9832efacbdb5d2f7e44a89b084970ae943413946c6c5a125e5885360413a
  - message_count: 92
    topic_metadata:
      name: /ywagon/plant_truth_batch
      offered_qos_profiles: ''
      serialization_format: cdr
      type: ywagon_msgs/msg/PlantTruthBatch
      type_description_hash: RIHS01_f689ad76eb253cfae25dfab6b9615dc18e731bb923d0f9603c57d0e6e41a5324
  - message_count: 34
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
  - message_count: 83
    topic_metadata:
      name: /ywagon/air_pressure
      offered_qos_profiles: ''
      serialization_format: cdr
      type: sensor_msgs/msg/FluidPressure
      type_description_hash: RIHS01_22dfb2b145a0bd5a31a1ac3882a1b32148b51d9b2f3bab250290d66f3595bc32
  - message_count: 1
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
