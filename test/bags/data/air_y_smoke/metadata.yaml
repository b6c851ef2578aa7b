rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 1333060000
  files:
  - duration:
      nanoseconds: 1333060000
    message_count: 3267
    path: air_y_smoke.mcap
    starting_time:
      nanoseconds_since_epoch: 0
  message_count: 3267
  relative_file_paths:
  - air_y_smoke.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 0
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 795
    topic_metadata:
      name: /ywagon/encoder
      offered_qos_profiles: []
      serialization_format: cdr
      type: ywagon_msgs/msg/EncoderSample
      type_description_hash: 
        RIHS01_e9dd76f30fcb70cf2d134a72d863136d9c876594e8820e6912a3e463bcadf1b4
  - message_count: 792
    topic_metadata:
      name: /ywagon/current_reference
      offered_qos_profiles: []
      serialization_format: cdr
      type: ywagon_msgs/msg/CurrentReference
      type_description_hash: 
        RIHS01_d4283fb147c4dce64264d870d2ff6f124200fdde0e05586ea59bc32c20e20bbf
  - message_count: 792
    topic_metadata:
      name: /ywagon/servo_state
      offered_qos_profiles: []
      serialization_format: cdr
      type: ywagon_msgs/msg/ServoState
      type_description_hash: 
        RIHS01_eb34d3b9bcc2ec9eb42e845f70d8d9cf1b95699e93e0c576c06eb4ce71d0900b
  - message_count: 793
    topic_metadata:
      name: /ywagon/plant_truth
      offered_qos_profiles: []
      serialization_format: cdr
      type: ywagon_msgs/msg/PlantTruth
      type_description_hash: 
        RIHS01_f61ccf60a78b3d13343393d6a6aa34f48d39ca6ee666e12d3a499e82b71485cb
  - message_count: 56
    topic_metadata:
      name: /ywagon/servo_status
      offered_qos_profiles: []
      serialization_format: cdr
      type: ywagon_msgs/msg/ServoStatus
      type_description_hash: 
        RIHS01_0005fa87f9fe3504e5160136621655d3551cef63ef8af871efa0627c05f07cc1
  - message_count: 1
    topic_metadata:
      name: /ywagon/move_command
      offered_qos_profiles: []
      serialization_format: cdr
      type: ywagon_msgs/msg/MoveCommand
      type_description_hash: 
        RIHS01_b8c917c66997f03360c9e0a5cdb807c170ab35dc75238a968d4f0f24de634842
  - message_count: 34
    topic_metadata:
      name: /ywagon/air_pressure
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/FluidPressure
      type_description_hash: 
        RIHS01_22dfb2b145a0bd5a31a1ac3882a1b32148b51d9b2f3bab250290d66f3595bc32
  - message_count: 0
    topic_metadata:
      name: /ywagon/fault_command
      offered_qos_profiles: []
      serialization_format: cdr
      type: ywagon_msgs/msg/FaultCommand
      type_description_hash: 
        RIHS01_280fb6fd6b0a9b864af7f67854e6faa597aea7896e1a37aa53e4da75e9e908f3
  - message_count: 4
    topic_metadata:
      name: /diagnostics
      offered_qos_profiles: []
      serialization_format: cdr
      type: diagnostic_msgs/msg/DiagnosticArray
      type_description_hash: 
        RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
  version: 9
