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

"""runtime.SuiteExecutor on rclpy: services waited on once a period, and still answered."""
import pytest

rclpy = pytest.importorskip("rclpy")

from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.node import Node  # noqa: E402

from hvtir_vibration.nodes import runtime  # noqa: E402
from hvtir_vibration.nodes.runtime import SuiteExecutor  # noqa: E402
from rclpy_harness import spin_until  # noqa: E402


def test_a_service_is_in_the_wait_set_once_a_period_other_entities_always(context, monkeypatch):
    node = Node("waited", context=context)
    timer = node.create_timer(0.005, lambda: None)
    executor = SuiteExecutor(context=context)
    clock = [100.0]
    monkeypatch.setattr(runtime.time, "monotonic", lambda: clock[0])
    service, other = list(node.services)[:2]
    try:
        assert executor.can_execute(service) and executor.can_execute(timer)
        clock[0] += runtime.SERVICE_WAIT_PERIOD_S / 2
        assert not executor.can_execute(service) and executor.can_execute(timer)
        assert executor.can_execute(other)  # each service has its own turn
        clock[0] += runtime.SERVICE_WAIT_PERIOD_S / 2
        assert executor.can_execute(service)
    finally:
        executor.shutdown()
        node.destroy_node()


def test_a_parameter_set_from_another_node_is_answered_beside_a_busy_timer(context):
    node = Node("answering", context=context)
    node.declare_parameter("gain", 1.0)
    node.create_timer(0.002, lambda: None)  # wakes the executor 500 times a second
    caller = Node("caller", context=context)
    client = caller.create_client(SetParameters, "/answering/set_parameters")
    executor = SuiteExecutor(context=context)
    executor.add_node(node)
    executor.add_node(caller)
    try:
        assert spin_until(executor, client.service_is_ready, timeout_s=5.0)
        value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=2.5)
        future = client.call_async(SetParameters.Request(parameters=[ParameterMsg(name="gain", value=value)]))
        assert spin_until(executor, future.done, timeout_s=5.0)
        assert future.result().results[0].successful
        assert node.get_parameter("gain").value == 2.5
    finally:
        executor.shutdown()
        caller.destroy_node()
        node.destroy_node()
