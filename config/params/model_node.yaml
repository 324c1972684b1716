# model_node parameters (ros2 run hvtir_vibration model_node --ros-args --params-file THIS).
# Doubles must be written with a decimal point: rclpy refuses 1 for a double parameter.
/**:  # whichever node is given this file, in any namespace: a key model_node misses /robot1/model_node
  ros__parameters:
    model_config: ""            # empty: the shipped config/hvtir_lab.yaml
    dt_s: 0.001                 # s, model grid step; every grid sample is published
    tick_rate_hz: 200.0         # Hz, catch-up timer (each tick publishes ~dt_s^-1 / tick_rate samples)
    dlpf_cfg: 3                 # MPU6050 DLPF applied to the virtual IMUs (-1: none)
    imu_points: [gripper_e, gripper_f, line_e, line_f, body]
    imu_frames: [gripper_imu_link, gripper_f_imu_link, line_e_imu_link, line_f_imu_link, body_imu_link]
    imu_mountings: ["+z", "+z", "+z", "+z", "+z"]
    publish_wrench: true
    command_timeout_s: 0.5      # s, older commands are stale (held, WARN on /diagnostics)
    max_catch_up_s: 1.0         # s, a longer clock leap restarts the model instead of stepping
    diagnostics_period_s: 1.0   # s
