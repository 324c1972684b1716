"""Vibration tactile sensing: the gripper–line contact force estimated from the IMUs (ROS-free)."""
