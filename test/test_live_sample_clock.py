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

"""The sample clock: the nodes' sample-rate work on one thread, in phase, late rather than twice."""
import threading
import time

import pytest

from hvtir_vibration.errors import ConfigError
from hvtir_vibration.live.sample_clock import SampleClock, SampleTask


def recording_clock(periods_s, ran):
    tasks = [SampleTask(f"task {p}", p, lambda p=p: ran.append(p)) for p in periods_s]
    return SampleClock(tasks, on_failure=lambda task, exc: None)


def test_tasks_whose_periods_divide_each_other_run_in_the_same_wakeup_in_their_order():
    ran = []
    clock = recording_clock([0.010, 0.005], ran)
    assert clock.run_due(0.0) == pytest.approx(0.005)
    assert ran == [0.010, 0.005]
    ran.clear()
    assert clock.run_due(0.005) == pytest.approx(0.010)
    assert ran == [0.005]
    ran.clear()
    clock.run_due(0.010)
    assert ran == [0.010, 0.005]


def test_a_held_up_clock_runs_each_task_once_and_late_then_goes_on_in_phase():
    ran = []
    clock = recording_clock([0.005], ran)
    clock.run_due(0.0)
    next_due = clock.run_due(0.032)  # six periods missed
    assert ran == [0.005, 0.005]
    assert clock.late == 1
    assert next_due == pytest.approx(0.035)


def test_a_period_must_be_positive():
    with pytest.raises(ConfigError, match="model_node tick: a sample task's period must be > 0 s"):
        SampleTask("model_node tick", 0.0, lambda: None)


def test_its_thread_runs_the_tasks_until_stopped():
    ran = []
    clock = recording_clock([0.002], ran)
    clock.start()
    time.sleep(0.1)
    clock.stop()
    count = len(ran)
    assert 10 < count <= 51
    time.sleep(0.02)
    assert len(ran) == count  # stopped means stopped


def test_an_exception_stops_the_clock_and_is_handed_on_with_its_task():
    failed = threading.Event()
    seen = []

    def broken():
        raise ZeroDivisionError("a bug in a tick")

    tasks = [SampleTask("fine", 0.001, lambda: None), SampleTask("broken", 0.001, broken)]
    clock = SampleClock(tasks, on_failure=lambda task, exc: (seen.append((task.name, exc)), failed.set()))
    clock.start()
    assert failed.wait(1.0)
    clock.stop()
    assert [(name, type(exc)) for name, exc in seen] == [("broken", ZeroDivisionError)]


def test_a_clock_without_tasks_starts_no_thread():
    clock = SampleClock([], on_failure=lambda task, exc: None)
    clock.start()
    assert not any(t.name == "sample clock" for t in threading.enumerate())
    clock.stop()
