# Offline replay (python -m hvtir_vibration replay BAG): how a landing bag maps onto the model.
# Times are seconds since the stamp of the bag's first rotor command; SI units throughout.
command_topic: hvtir/rotors/command   # sensor_msgs/JointState, velocity rad/s per rotor_a..d

model:
  dt: 0.001          # s, model grid step
  dlpf_cfg: 3        # MPU6050 DLPF_CFG of the sensors (44 Hz): the prediction gets the same filter

comparison:
  still_interval: auto  # where the sensors' bias is taken (mean vibration 0 there): auto, the steady
                        # hover before the landing, found in the commands; [t0, t1] s; null: no bias removed
  window: null       # s, [t0, t1] compared; null: the deceleration found in the commands (the paper's
                     # Table 3 window), or from the end of the still interval on if the rotors never stop
  max_lag: 0.02      # s, search the best lag within +-max_lag; null: compare as stamped
  lowpass: null      # Hz, extra low-pass applied to both signals; null: none
  noise_stddev: 0.033  # m/s^2, the sensors' noise (1 sigma, MPU6050 over DLPF 3): a window whose prediction
                       # is buried in it (IQR <= 1.349 sigma) gets no ratios, r or NRMSE, as live

# Measured IMUs (sensor_msgs/Imu) compared. Each one's topic, model point and mounting (which
# sensor axis points up) default to the live suite's, config/params/imu_node.yaml, so the two
# cannot disagree; a bag's /tf_static (imu_node publishes it, ros2 bag record keeps it) says
# how the recorded robot was built, and its mountings win over these (the report notes it).
# Give topic:, point: or mounting: here to change them.
sensors:
  gripper: {}
  line_e: {}
  line_f: {}
