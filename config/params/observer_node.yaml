# observer_node parameters (ros2 run hvtir_vibration observer_node --ros-args --params-file THIS).
# The contact force observer: a Kalman filter on the model's own discretisation, corrected by
# the measured IMUs (hvtir_vibration/observe). Noise figures are the MPU6050 datasheet's.
/**:  # whichever node is given this file, in any namespace: a key observer_node misses /robot1/observer_node
  ros__parameters:
    model_config: ""            # model YAML (empty: the shipped lab config)
    dlpf_cfg: 3                 # the sensors' DLPF_CFG, as the observer models their filter (-1: none)
    sensors: ["gripper:gripper_e", "line_e:line_e", "line_f:line_f"]   # measured sensor : model point
    mountings: ["+z", "+z", "+z"]
    tick_rate_hz: 25.0          # Hz; its period a multiple of the model tick's, so it shares their wake-ups
    lag_s: 0.2                  # s behind ROS time at most, waiting for a sensor's late FIFO burst
    max_gap_s: 0.0015           # s; a grid time with no sample this close is a missing sample
    nis_window_s: 1.0           # s, NIS mean and its chi-square band on /diagnostics
    accel_noise_density_g_rthz: 0.0004
    contact_force_n: 0.025      # N, 1 sigma of each contact force error (a contact stiffness off x2: 0.012-0.024 N RMS)
    line_force_n: 1.0           # N, 1 sigma of each external force on the line
    force_correlation_s: 0.02   # s
    unbalance_error: 1.0        # 1 sigma of the rotors' unbalance error (in phase, quadrature), relative to the model's
    unbalance_memory_s: 1.0     # s, memory of its estimate
    command_timeout_s: 0.5
    max_catch_up_s: 1.0
    diagnostics_period_s: 1.0
    take_batches: true          # the measured IMUs as their <topic>/batch companions (false: as sensor_msgs/Imu)
