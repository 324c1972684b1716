"""Helpers of the rclpy node tests (run under colcon test on a ROS 2 Jazzy machine).

Import it after ``pytest.importorskip("rclpy")``.
"""
from __future__ import annotations

import time

import pytest
import rclpy
from rclpy.context import Context


@pytest.fixture
def context():
    """A context of the test's own, shut down after it."""
    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def spin_until(executor, condition, timeout_s: float = 10.0) -> bool:
    """Spin ``executor`` until ``condition()`` holds (True) or ``timeout_s`` of wall time passed."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
        if condition():
            return True
    return False
