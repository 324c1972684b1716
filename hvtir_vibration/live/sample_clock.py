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

"""The suite's sample-rate work on a thread of its own, woken by a sleep rather than by rclpy's executor (ROS-free).

An rclpy executor wake-up costs far more CPU than the work of a model tick: on this
two-core VM a 200 Hz timer on the executor of bringup's five nodes cost 0.15–0.19 of a
core doing nothing, the same 200 Hz from a ``time.sleep`` loop beside that executor 0.017
(``benchmarks/bench_live_ros.py`` measures both).  rclpy 7.1 rebuilds its wait set from
every entity of every node at each wake-up.  So the model tick, the comparator's drain,
the observer's tick and the rotor profile run here, one schedule for all of them (tasks
whose periods divide each other run in the same wake-up, in the order given), and the
executor is left what is rare: parameters, services, contacts and the once-a-second
housekeeping.

The schedule is the monotonic clock; the tasks read ROS time themselves, so with
``use_sim_time`` they step to the simulated clock at whatever rate it runs.  A task
shares its node's state with the executor's callbacks: each holds its node's lock.
"""
from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from hvtir_vibration.errors import ConfigError


@dataclass(frozen=True)
class SampleTask:
    """``run()`` every ``period_s`` seconds; ``name`` says whose it is in errors and diagnostics."""

    name: str
    period_s: float
    run: Callable[[], None]

    def __post_init__(self) -> None:
        if not self.period_s > 0.0:
            raise ConfigError(f"{self.name}: a sample task's period must be > 0 s, got {self.period_s!r}")


#: Tasks due within this much of each other run in the same wake-up (s).
SAME_WAKEUP_S = 2e-4


class SampleClock:
    """Runs ``tasks`` on their periods, from :meth:`start` on a thread, or by :meth:`run_due` (tests).

    An exception escaping a task stops the clock and is handed to ``on_failure`` (the node
    process re-raises it on its main thread, as an exception in a timer callback would end
    ``executor.spin``); a task runs late rather than twice when the thread was held up.
    """

    def __init__(self, tasks: Sequence[SampleTask], *, on_failure: Callable[[SampleTask, BaseException], None],
                 monotonic: Callable[[], float] = time.monotonic):
        self.tasks = tuple(tasks)
        self._on_failure = on_failure
        self._monotonic = monotonic
        self._due: list[float] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="sample clock", daemon=True)
        #: runs that found their task a whole period or more late (the thread was held up)
        self.late = 0
        #: the task running now, if any (the one to blame for an exception)
        self.running: SampleTask | None = None

    def start(self) -> None:
        """Start every task now, in phase, on the clock's thread (a clock without tasks starts no thread)."""
        self._due = [self._monotonic()] * len(self.tasks)
        if self.tasks:
            self._thread.start()

    def stop(self, timeout_s: float = 1.0) -> None:
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout_s)

    def run_due(self, now_s: float) -> float:
        """Run every task due by ``now_s`` (plus :data:`SAME_WAKEUP_S`); the time the next one is due."""
        if not self._due:
            self._due = [now_s] * len(self.tasks)
        for i, task in enumerate(self.tasks):
            if self._due[i] > now_s + SAME_WAKEUP_S:
                continue
            self.running = task
            task.run()
            self.running = None
            due = self._due[i] + task.period_s
            if due <= now_s:  # held up a whole period or more: on to the next time in phase
                self.late += 1
                due += task.period_s * (1 + (now_s - due) // task.period_s)
            self._due[i] = due
        return min(self._due, default=now_s)

    def _run(self) -> None:
        try:
            next_s = self._monotonic()
            while not self._stop.wait(max(0.0, next_s - self._monotonic())):
                next_s = self.run_due(self._monotonic())
        except BaseException as exc:  # noqa: BLE001 - handed to the node's main thread, which re-raises it
            self._on_failure(self.running or self.tasks[0], exc)
