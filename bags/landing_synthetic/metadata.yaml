rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    hvtir_vibration.synthetic: 'true'
    hvtir_vibration.synthetic_recipe: '{"accel_range_g": 2, "command_rate_hz": 100.0,
      "dlpf_cfg": 3, "extra_hover_s": 1.0, "imu_rate_hz": 1000.0, "landing_hold_s":
      0.5, "landing_ramp_s": 2.0, "landing_stopped_s": 1.5, "perturbation": [["contact.stiffness",
      0.8], ["robot.gripper_arm.damping", 1.3], ["line.segment_damping", 1.5]], "seed":
      20240607, "sensors": [{"point": "gripper_e", "sensor": "gripper", "up": "+z",
      "vertical_gain_error": 0.1}, {"point": "line_e", "sensor": "line_e", "up": "-x",
      "vertical_gain_error": 0.0}, {"point": "line_f", "sensor": "line_f", "up": "+y",
      "vertical_gain_error": 0.0}], "start_ns": 1700000000000000000, "time_offset_s":
      0.003}'
  duration:
    nanoseconds: 5003000000
  files:
  - duration:
      nanoseconds: 5003000000
    message_count: 15502
    path: landing_synthetic.mcap
    starting_time:
      nanoseconds_since_epoch: 1700000000000000000
  message_count: 15502
  relative_file_paths:
  - landing_synthetic.mcap
  ros_distro: jazzy
  starting_time:
    nanoseconds_since_epoch: 1700000000000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 1
    topic_metadata:
      name: /tf_static
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 1
        durability: transient_local
        history: keep_last
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: tf2_msgs/msg/TFMessage
      type_description_hash: RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087
  - message_count: 501
    topic_metadata:
      name: hvtir/rotors/command
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 5000
    topic_metadata:
      name: hvtir/imu/gripper/data_raw
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 200
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: best_effort
      serialization_format: cdr
      type: sensor_msgs/msg/Imu
      type_description_hash: RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b
  - message_count: 5000
    topic_metadata:
      name: hvtir/imu/line_e/data_raw
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 200
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: best_effort
      serialization_format: cdr
      type: sensor_msgs/msg/Imu
      type_description_hash: RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b
  - message_count: 5000
    topic_metadata:
      name: hvtir/imu/line_f/data_raw
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 200
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: best_effort
      serialization_format: cdr
      type: sensor_msgs/msg/Imu
      type_description_hash: RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b
  version: 9
