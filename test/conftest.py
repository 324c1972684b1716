"""Fixtures shared across the test files."""
from __future__ import annotations

import pytest


@pytest.fixture
def context():
    """An rclpy context of the test's own, shut down after it (the node tests; skips without rclpy)."""
    rclpy = pytest.importorskip("rclpy")
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)
