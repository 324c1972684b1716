# Copyright 2026 The hvtir_vibration authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Helpers of the rclpy node tests (run under colcon test on a ROS 2 Jazzy machine).

The ``context`` fixture they use is in conftest.py.
"""
from __future__ import annotations

import itertools
import os
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

_DOMAINS = itertools.count()


def own_domain_id() -> int:
    """A DDS domain for one test, away from ROS_DOMAIN_ID's and from the tests before it.

    On the shared domain a test hears every other participant: a suite a developer runs on
    this machine made two node tests fail (a second model_node's samples, another
    comparator's diagnostics).  1-101: the domains whose ports Linux leaves alone.
    """
    shared = int(os.environ.get("ROS_DOMAIN_ID") or 0)
    while True:
        domain = 1 + (os.getpid() + next(_DOMAINS)) % 101
        if domain != shared:
            return domain


def spin_until(executor, condition, timeout_s: float = 10.0) -> bool:
    """Spin ``executor`` until ``condition()`` holds (True) or ``timeout_s`` of wall time passed."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
        if condition():
            return True
    return False


def spin_nodes_until(context, nodes, condition, timeout_s: float = 10.0) -> bool:
    """Spin ``nodes`` on one executor until ``condition()`` holds (True) or ``timeout_s`` passed;
    the executor is shut down and the nodes destroyed either way."""
    from hvtir_vibration.nodes.runtime import suite_executor

    executor = suite_executor(nodes, context)
    try:
        return spin_until(executor, condition, timeout_s)
    finally:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()


@contextmanager
def spun_apart(context, node, probe) -> Iterator[object]:
    """``node`` spinning on the suite's executor on a thread of its own, as ``runtime.spin`` spins
    it; ``probe`` on an rclpy executor the test spins (yielded).  Both are shut down and their
    nodes destroyed after: a probe with a client would put the suite's executor on rclpy's round."""
    from rclpy.executors import SingleThreadedExecutor

    from hvtir_vibration.nodes.runtime import suite_executor

    executor = suite_executor([node], context)
    spinning = threading.Thread(target=executor.spin, daemon=True)
    spinning.start()
    probe_executor = SingleThreadedExecutor(context=context)
    probe_executor.add_node(probe)
    try:
        yield probe_executor
    finally:
        executor.shutdown()
        spinning.join(timeout=5.0)
        probe_executor.shutdown()
        probe.destroy_node()
        node.destroy_node()
