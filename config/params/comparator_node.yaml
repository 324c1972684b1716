# comparator_node parameters (ros2 run hvtir_vibration comparator_node --ros-args --params-file THIS).
# Windows are in s after each pair's first measured sample.
comparator_node:
  ros__parameters:
    pairs: ["gripper:gripper_e", "line_e:line_e", "line_f:line_f"]   # measured sensor : model point
    mountings: ["+z", "+z", "+z"]
    sliding_window_s: 10.0
    landing_window_s: [0.0, 30.0]
    remove_still_bias: true     # the robot hovers still before the landing
    still_interval_s: [0.0, 1.5]
    lag_s: 0.0                  # s, > 0: the measurement lags the prediction
    max_wait_s: 0.5
    max_rate_hz: 1200.0
    gravity_mps2: 9.81
    input_timeout_s: 1.0
    report_period_s: 1.0
