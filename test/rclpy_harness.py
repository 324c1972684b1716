"""Helpers of the rclpy node tests (run under colcon test on a ROS 2 Jazzy machine).

The ``context`` fixture they use is in conftest.py.
"""
from __future__ import annotations

import time


def spin_until(executor, condition, timeout_s: float = 10.0) -> bool:
    """Spin ``executor`` until ``condition()`` holds (True) or ``timeout_s`` of wall time passed."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
        if condition():
            return True
    return False
