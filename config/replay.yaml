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

# Measured IMU (sensor_msgs/Imu) -> model point, and which sensor axis points up.
# These are the mountings of the rig (and of the synthetic sample bag in bags/).
sensors:
  gripper: {topic: hvtir/imu/gripper/data_raw, point: gripper_e, mounting: "+z"}
  line_e:  {topic: hvtir/imu/line_e/data_raw,  point: line_e,    mounting: "-x"}
  line_f:  {topic: hvtir/imu/line_f/data_raw,  point: line_f,    mounting: "+y"}
