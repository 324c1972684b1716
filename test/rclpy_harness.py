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

import time

from hvtir_vibration.live.sample_clock import SampleClock


def spin_until(executor, condition, timeout_s: float = 10.0) -> bool:
    """Spin ``executor`` until ``condition()`` holds (True) or ``timeout_s`` of wall time passed.

    Its nodes' sample tasks run meanwhile on a sample clock, as ``runtime.spin`` runs them;
    an exception of one is raised here.
    """
    failures: list[BaseException] = []
    tasks = [task for node in executor.get_nodes() for task in getattr(node, "sample_tasks", ())]
    clock = SampleClock(tasks, on_failure=lambda task, exc: failures.append(exc))
    clock.start()
    try:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not failures:
            executor.spin_once(timeout_sec=0.05)
            if condition():
                return True
    finally:
        clock.stop()
    if failures:
        raise failures[0]
    return False
