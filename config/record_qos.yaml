# QoS overrides for `ros2 bag record` of the live suite's 1 kHz streams:
#   ros2 bag record --qos-profile-overrides-path config/record_qos.yaml <topics...>
# rosbag2 subscribes with a history of 10, and the streams come in bursts (a model tick, a
# FIFO read) that a busy recorder does not always take before the next one overwrites them.
# Best effort and volatile, as the publishers offer; under a namespace, prefix the names.

/hvtir/model/gripper_e/imu:
  history: keep_last
  depth: 1000
  reliability: best_effort
  durability: volatile
/hvtir/model/gripper_f/imu:
  history: keep_last
  depth: 1000
  reliability: best_effort
  durability: volatile
/hvtir/model/line_e/imu:
  history: keep_last
  depth: 1000
  reliability: best_effort
  durability: volatile
/hvtir/model/line_f/imu:
  history: keep_last
  depth: 1000
  reliability: best_effort
  durability: volatile
/hvtir/model/body/imu:
  history: keep_last
  depth: 1000
  reliability: best_effort
  durability: volatile
/hvtir/model/contact_e/wrench:
  history: keep_last
  depth: 1000
  reliability: best_effort
  durability: volatile
/hvtir/model/contact_f/wrench:
  history: keep_last
  depth: 1000
  reliability: best_effort
  durability: volatile
/hvtir/imu/gripper/data_raw:
  history: keep_last
  depth: 1000
  reliability: best_effort
  durability: volatile
/hvtir/imu/line_e/data_raw:
  history: keep_last
  depth: 1000
  reliability: best_effort
  durability: volatile
/hvtir/imu/line_f/data_raw:
  history: keep_last
  depth: 1000
  reliability: best_effort
  durability: volatile
