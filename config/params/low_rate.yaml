# Fewer wake-ups for a robot computer slower than the one the defaults are set for: given after
# the nodes' own files, it overrides these values only, e.g.
#   ros2 run hvtir_vibration bringup --ros-args --params-file $params/low_rate.yaml
# The model ticks at 100 Hz and the FIFOs are polled at 50 Hz, so a prediction waits up to 10 ms
# for its tick and a measured sample up to 20 ms in its FIFO (README, "The live suite on real
# rclpy": what it saves and what it costs). Keyed by node name in any namespace, since the same
# parameter name means different things on different nodes (tick_rate_hz): a node renamed with
# __node:= misses its block, and needs one under its own name. observer_node keeps its 25 Hz:
# 40 ms is a multiple of the 10 ms tick too.
/**/model_node:
  ros__parameters:
    tick_rate_hz: 100.0         # Hz: 10 samples a tick at 1 kHz
/**/imu_node:
  ros__parameters:
    poll_rate_hz: 50.0          # Hz: 20 samples a read, 150 of the FIFO's 170 ms left
/**/comparator_node:
  ros__parameters:
    drain_period_s: 0.02        # s, a multiple of the model's 10 ms tick, so the drains share its wake-ups
