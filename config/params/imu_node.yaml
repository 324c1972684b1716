# imu_node parameters (ros2 run hvtir_vibration imu_node --ros-args --params-file THIS).
# One block per name in `sensors`; two chips share a bus at 104 (0x68) and 105 (0x69).
/**:  # whichever node is given this file, in any namespace: a key imu_node misses /robot1/imu_node
  ros__parameters:
    source: hardware            # hardware | simulated (emulated chips measuring an offset model)
    sensors: [gripper, line_e, line_f]
    poll_rate_hz: 100.0         # Hz; the FIFO holds 170 accel samples (0.17 s at 1 kHz)
    shared_transfers: true      # a bus's chips drained in one I2C transfer per step (false: one per chip)
    publish_gyro: false
    reopen_interval_s: 1.0      # s, retry period of a failed sensor
    calibration_samples: 500
    temperature_period_s: 1.0   # s
    diagnostics_period_s: 1.0   # s
    model_config: ""            # simulated source: model config (empty: shipped lab config)
    simulated_offsets: ["rotors.unbalance_amplitude*=1.2", "contact.stiffness*=0.9"]
    simulated_seed: 1
    simulated_bus_hz: 400000.0  # Hz; emulated transfers take their I2C wire time, as on the robot (0: none)
    gripper:
      bus: 1
      address: 104
      frame_id: gripper_imu_link
      accel_range_g: 2
      gyro_range_dps: 250
      dlpf_cfg: 3
      sample_rate_hz: 1000.0
      mounting: "+z"
      calibration_file: ~/.ros/hvtir_vibration/gripper_calibration.yaml
      accel_stddev_mps2: 0.033
      gyro_stddev_rads: 0.00071
      simulated_point: gripper_e
    line_e:
      bus: 1
      address: 105
      frame_id: line_e_imu_link
      accel_range_g: 2
      gyro_range_dps: 250
      dlpf_cfg: 3
      sample_rate_hz: 1000.0
      mounting: "+z"
      calibration_file: ~/.ros/hvtir_vibration/line_e_calibration.yaml
      accel_stddev_mps2: 0.033
      gyro_stddev_rads: 0.00071
      simulated_point: line_e
    line_f:
      bus: 2
      address: 104
      frame_id: line_f_imu_link
      accel_range_g: 2
      gyro_range_dps: 250
      dlpf_cfg: 3
      sample_rate_hz: 1000.0
      mounting: "+z"
      calibration_file: ~/.ros/hvtir_vibration/line_f_calibration.yaml
      accel_stddev_mps2: 0.033
      gyro_stddev_rads: 0.00071
      simulated_point: line_f
