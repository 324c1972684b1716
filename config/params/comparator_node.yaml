# comparator_node parameters (ros2 run hvtir_vibration comparator_node --ros-args --params-file THIS).
# The still interval is in s after each pair's first measured sample; each landing (the
# deceleration in hvtir/rotors/command) is summarised once, as replay summarises it.
/**:  # whichever node is given this file, in any namespace: a key comparator_node misses /robot1/comparator_node
  ros__parameters:
    model_config: ""            # for rotors.max_speed: commands past it are refused, as the model refuses them
    pairs: ["gripper:gripper_e", "line_e:line_e", "line_f:line_f"]   # measured sensor : model point
    mountings: ["+z", "+z", "+z"]
    sliding_window_s: 10.0
    noise_stddev_mps2: 0.033    # m/s^2, sensor noise: windows whose prediction is below it get no ratios
    history_s: 60.0             # s of both streams kept: the longest landing summarised
    max_lag_s: 0.02             # s, landing summary: lag search as replay (0: compare as stamped)
    lowpass_hz: 0.0             # Hz, landing summary: common low-pass as replay (0: none)
    remove_still_bias: true     # the robot hovers still before the landing
    still_interval_s: [0.0, 1.5]
    lag_s: 0.0                  # s, > 0: the measurement lags the prediction
    max_wait_s: 0.5
    max_rate_hz: 1200.0
    gravity_mps2: 9.81
    input_timeout_s: 1.0
    report_period_s: 1.0
    drain_period_s: 0.015       # s, one pair taken a drain; a multiple of model_node's tick period (5 ms)
    take_batches: true          # the IMU streams as their <topic>/batch companions (false: as sensor_msgs/Imu)
