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

"""nodes.executor.SuiteExecutor on rclpy: its lean round runs what rclpy's would, services once a period."""
import time
from types import SimpleNamespace

import pytest

rclpy = pytest.importorskip("rclpy")

from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup  # noqa: E402
from rclpy.node import Node  # noqa: E402
from std_msgs.msg import Bool  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from hvtir_vibration.nodes import executor as suite_executor_module  # noqa: E402
from hvtir_vibration.nodes.runtime import COMMAND_QOS, suite_executor  # noqa: E402
from rclpy_harness import spin_until, spun_apart  # noqa: E402


class _CountingWaitSet:
    """An rclpy WaitSet that counts what each wait held."""

    waits: list[dict[str, int]] = []

    def __init__(self, *args):
        self._real = _REAL_WAIT_SET(*args)
        self._added = {"timer": 0, "service": 0}

    def clear_entities(self):
        self._added = {"timer": 0, "service": 0}
        self._real.clear_entities()

    def add_timer(self, handle):
        self._added["timer"] += 1
        return self._real.add_timer(handle)

    def add_service(self, handle):
        self._added["service"] += 1
        return self._real.add_service(handle)

    def wait(self, timeout_ns):
        _CountingWaitSet.waits.append(dict(self._added))
        self._real.wait(timeout_ns)

    def __getattr__(self, name):
        return getattr(self._real, name)


_REAL_WAIT_SET = suite_executor_module._rclpy.WaitSet


@pytest.fixture
def counted_waits(monkeypatch):
    _CountingWaitSet.waits = []
    monkeypatch.setattr(suite_executor_module, "_rclpy", SimpleNamespace(WaitSet=_CountingWaitSet))
    return _CountingWaitSet.waits


def _set_gain(client, value: float):
    value_msg = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
    return client.call_async(SetParameters.Request(parameters=[ParameterMsg(name="gain", value=value_msg)]))


def _caller(context, srv_type, service: str):
    caller = Node("caller", context=context)
    return caller, caller.create_client(srv_type, service)


def test_services_are_waited_on_together_once_a_period_timers_at_every_wait(context, counted_waits):
    node = Node("waited", context=context)
    ticks = []
    node.create_timer(0.005, lambda: ticks.append(1))
    services = len(list(node.services))
    executor = suite_executor([node], context)
    try:
        start = time.monotonic()
        assert spin_until(executor, lambda: time.monotonic() - start > 0.5, timeout_s=5.0)
    finally:
        executor.shutdown()
        node.destroy_node()
    assert services == 7 and len(ticks) > 50 and len(counted_waits) >= len(ticks)
    assert all(w["timer"] == 1 for w in counted_waits)
    with_services = [w for w in counted_waits if w["service"]]
    assert all(w["service"] == services for w in with_services)  # one turn for all of them
    assert 0.5 / suite_executor_module.SERVICE_WAIT_PERIOD_S - 2 <= len(with_services) <= 0.5 / 0.05 + 2


def test_a_parameter_set_from_another_node_is_answered_beside_a_busy_timer(context):
    node = Node("answering", context=context)
    node.declare_parameter("gain", 1.0)
    node.create_timer(0.002, lambda: None)  # wakes the executor 500 times a second
    caller, client = _caller(context, SetParameters, "/answering/set_parameters")
    with spun_apart(context, node, caller) as caller_executor:
        assert spin_until(caller_executor, client.service_is_ready, timeout_s=5.0)
        future = _set_gain(client, 2.5)
        assert spin_until(caller_executor, future.done, timeout_s=5.0)
        assert future.result().results[0].successful
        assert node.get_parameter("gain").value == 2.5


def test_an_idle_node_still_answers_its_services(context):
    """No timer wakes the executor: its wait ends for the services' next turn."""
    node = Node("idle", context=context)
    node.declare_parameter("gain", 1.0)
    caller, client = _caller(context, SetParameters, "/idle/set_parameters")
    with spun_apart(context, node, caller) as caller_executor:
        assert spin_until(caller_executor, client.service_is_ready, timeout_s=5.0)
        time.sleep(0.3)  # the executor is deep in a wait with the services left out, if it ever is
        future = _set_gain(client, 4.0)
        assert spin_until(caller_executor, future.done, timeout_s=5.0)
        assert node.get_parameter("gain").value == 4.0


def test_a_coroutine_service_holds_its_group_while_the_nodes_timers_run(context):
    node = Node("slow_service", context=context)
    ticks = []
    node.create_timer(0.005, lambda: ticks.append(time.monotonic()))
    calls_in_group = []
    group = MutuallyExclusiveCallbackGroup()
    node.create_timer(0.005, lambda: calls_in_group.append(time.monotonic()), callback_group=group)

    held = []

    async def answer_after_ten_ticks(request, response):
        held.append(time.monotonic())
        start = len(ticks)
        while len(ticks) < start + 10:
            await _next_round()
        held.append(time.monotonic())
        response.success = True
        return response

    node.create_service(Trigger, "slow", answer_after_ten_ticks, callback_group=group)
    caller, client = _caller(context, Trigger, "/slow")
    with spun_apart(context, node, caller) as caller_executor:
        assert spin_until(caller_executor, client.service_is_ready, timeout_s=5.0)
        future = client.call_async(Trigger.Request())
        assert spin_until(caller_executor, future.done, timeout_s=5.0)
        assert spin_until(caller_executor, lambda: calls_in_group[-1] > held[-1], timeout_s=2.0)  # freed
    assert future.result().success
    began, ended = held
    assert sum(began < t < ended for t in ticks) >= 10  # the default group's timer ran meanwhile
    assert not [t for t in calls_in_group if began < t < ended]  # the service's group stood still


class _next_round:
    """Awaitable that suspends a coroutine callback until the executor's next round."""

    def __await__(self):
        yield


def test_a_subscription_destroyed_earlier_in_the_round_is_not_called(context):
    node = Node("destroying", context=context)
    heard = []
    subscription = node.create_subscription(Bool, "flag", heard.append, COMMAND_QOS)
    publisher = node.create_publisher(Bool, "flag", COMMAND_QOS)

    def destroy_it():
        node.destroy_subscription(subscription)

    executor = suite_executor([node], context)
    try:
        publisher.publish(Bool(data=True))
        time.sleep(0.2)  # delivered, and the timer below due by the first wait
        node.create_timer(0.001, destroy_it)
        time.sleep(0.01)
        executor.spin_once(timeout_sec=1.0)
        assert not list(node.subscriptions)  # the timer ran, before the subscription's turn
        assert not heard
    finally:
        executor.shutdown()
        node.destroy_node()


def test_a_callbacks_exception_leaves_spin_once_and_frees_its_group(context):
    node = Node("raising", context=context)
    calls = []

    def fail_once():
        calls.append(1)
        if len(calls) == 1:
            raise RuntimeError("a bug in a callback")

    node.create_timer(0.002, fail_once)
    executor = suite_executor([node], context)
    try:
        with pytest.raises(RuntimeError, match="a bug in a callback"):
            spin_until(executor, lambda: False, timeout_s=2.0)
        assert spin_until(executor, lambda: len(calls) >= 3, timeout_s=2.0)
    finally:
        executor.shutdown()
        node.destroy_node()


def test_a_node_with_a_client_is_run_by_rclpys_round(context):
    node = Node("answering", context=context)
    node.declare_parameter("gain", 1.0)
    node.create_timer(0.002, lambda: None)
    caller = Node("caller", context=context)
    client = caller.create_client(SetParameters, "/answering/set_parameters")
    executor = suite_executor([node, caller], context)
    try:
        assert spin_until(executor, client.service_is_ready, timeout_s=5.0)
        future = _set_gain(client, 2.5)
        assert spin_until(executor, future.done, timeout_s=5.0)
        assert future.result().results[0].successful
    finally:
        executor.shutdown()
        caller.destroy_node()
        node.destroy_node()
