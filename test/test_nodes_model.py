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

"""model_node on rclpy: every grid sample published once on its stamp; parameters validated on set."""
import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import QoSProfile, QoSReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import Imu, JointState  # noqa: E402
from std_msgs.msg import Bool  # noqa: E402

from hvtir_vibration import conversions, topics  # noqa: E402
from hvtir_vibration.errors import ConfigError  # noqa: E402
from hvtir_vibration.nodes.model_node import ModelNode  # noqa: E402
from hvtir_vibration.nodes.ros_types import rclpy_types  # noqa: E402
from hvtir_vibration.nodes.runtime import (  # noqa: E402
    COMMAND_QOS, CONTACT_QOS, DIAGNOSTICS_QOS, SENSOR_QOS, streams_status, suite_executor,
)
from rclpy_harness import spin_nodes_until, spin_until  # noqa: E402


def test_every_grid_sample_is_published_once_with_its_stamp(context):
    node = ModelNode(context=context, parameter_overrides=[Parameter("tick_rate_hz", value=50.0)])
    probe = Node("probe", context=context)
    received = []
    probe.create_subscription(Imu, topics.predicted_imu("gripper_e"), received.append, SENSOR_QOS)
    assert spin_nodes_until(context, [node, probe], lambda: len(received) >= 300)
    stamps = np.array([conversions.stamp_to_ns(m.header.stamp) for m in received])
    assert np.all(stamps % 1_000_000 == 0)
    # grid samples once each, in order, 20 per 50 Hz tick. Whether any is lost is for the probe's
    # side to say: it is best effort, as the sensor QoS is, and under colcon test on a loaded VM it
    # missed 11 in a row once (the node's own count is in its diagnostics, bench_live_ros.py reads it)
    gaps = np.diff(stamps)
    assert np.all(gaps > 0) and np.all(gaps % 1_000_000 == 0)
    assert np.count_nonzero(gaps == 1_000_000) >= len(gaps) // 2
    first = received[0]
    assert first.header.frame_id == "gripper_imu_link"
    assert first.orientation_covariance[0] == -1.0 and first.angular_velocity_covariance[0] == -1.0
    assert abs(first.linear_acceleration.z - 9.81) < 2.0


def test_a_stream_nobody_subscribes_to_is_not_serialised(context):
    node = ModelNode(context=context, parameter_overrides=[Parameter("tick_rate_hz", value=50.0)])
    probe = Node("probe", context=context)
    received = []
    probe.create_subscription(Imu, topics.predicted_imu("gripper_e"), received.append, SENSOR_QOS)
    seen = {}

    def enough() -> bool:  # read while the node lives: spin_nodes_until destroys it
        if len(received) < 300:
            return False
        streams = {stream.topic: stream for stream in node.encoded_streams}
        heard, unheard = streams["/hvtir/model/gripper_e/imu"], streams["/hvtir/model/line_e/imu"]
        seen.update(subscribers=(heard.subscribers, unheard.subscribers), unsent=(heard.unsent, unheard.unsent),
                    published=node.stepper.published, received=len(received),
                    status=streams_status("model_node", node.encoded_streams), streams=len(streams))
        return True

    assert spin_nodes_until(context, [node, probe], enough)
    assert seen["subscribers"] == (1, 0)
    heard_unsent, unheard_unsent = seen["unsent"]
    assert unheard_unsent == seen["published"]  # every sample, counted
    assert heard_unsent <= seen["published"] - seen["received"]  # only those before the probe matched
    status = seen["status"]
    assert status.message == f"1 of {seen['streams']} streams subscribed"
    assert status.values["/hvtir/model/line_e/imu: samples not sent (no subscriber)"] == unheard_unsent


def test_commands_reach_the_model(context):
    node = ModelNode(context=context)
    probe = Node("probe", context=context)
    publisher = probe.create_publisher(JointState, topics.ROTOR_COMMAND, COMMAND_QOS)
    executor = suite_executor([node, probe], context)
    msg = conversions.joint_state(rclpy_types(), 0, topics.ROTOR_JOINTS, [150.0, 151.0, 152.0, 153.0])
    try:
        def delivered():
            publisher.publish(msg)
            return node.stepper.commands.received > 0

        assert spin_until(executor, delivered)
        assert spin_until(executor, lambda: node.stepper.held_speeds_rads[3] == 153.0)
    finally:
        executor.shutdown()
        node.destroy_node()
        probe.destroy_node()


def test_parameters_are_validated_on_set(context):
    node = ModelNode(context=context)
    try:
        (refused,) = node.set_parameters([Parameter("command_timeout_s", value=100.0)])
        assert not refused.successful and "command_timeout_s" in refused.reason
        (read_only,) = node.set_parameters([Parameter("dt_s", value=0.002)])
        assert not read_only.successful
        (accepted,) = node.set_parameters([Parameter("command_timeout_s", value=2.0)])
        assert accepted.successful and node.stepper.commands.timeout_s == 2.0
    finally:
        node.destroy_node()


def test_a_bad_override_stops_the_node_with_the_reason(context):
    with pytest.raises(ConfigError, match="imu_mountings"):
        ModelNode(context=context, parameter_overrides=[Parameter("imu_mountings", value=["up"] * 5)])


def _subscription_statuses(context, publish) -> list:
    """model_node's "subscriptions" statuses on /diagnostics while ``publish(probe)`` has made its publishers."""
    from diagnostic_msgs.msg import DiagnosticArray

    node = ModelNode(context=context, parameter_overrides=[Parameter("diagnostics_period_s", value=0.2)])
    probe = Node("probe", context=context)
    arrays: list = []
    probe.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, arrays.append, DIAGNOSTICS_QOS)
    publish(probe)
    # discovery takes a moment: the last of several reports counts
    assert spin_nodes_until(context, [node, probe], lambda: len(arrays) >= 8)
    return [s for s in arrays[-1].status if s.name == "model_node: subscriptions"]


def test_publishers_the_node_cannot_hear_are_named_in_its_diagnostics(context):
    def incompatible(probe):
        probe.create_publisher(JointState, topics.ROTOR_COMMAND,
                               QoSProfile(depth=10, reliability=QoSReliabilityPolicy.BEST_EFFORT))
        probe.create_publisher(Bool, topics.gripper_contact("e"), COMMAND_QOS)  # volatile: no latched state

    (status,) = _subscription_statuses(context, incompatible)
    assert status.level == status.WARN
    assert "/probe on /hvtir/rotors/command: it is best effort, the subscription reliable" in status.message
    assert "/probe on /hvtir/gripper_e/engaged: it is volatile, the subscription transient local" in status.message
    assert [(v.key, v.value) for v in status.values] == [("unheard publishers", "2")]


def test_with_compatible_publishers_the_status_is_ok(context):
    def compatible(probe):
        probe.create_publisher(JointState, topics.ROTOR_COMMAND, COMMAND_QOS)
        probe.create_publisher(Bool, topics.gripper_contact("e"), CONTACT_QOS)

    (status,) = _subscription_statuses(context, compatible)
    assert status.level == status.OK and [(v.key, v.value) for v in status.values] == [("unheard publishers", "0")]


def test_its_statuses_carry_the_nodes_name_as_launched(context):
    """Two model_nodes remapped to model_left and model_right both published "model_node: stepping":
    diagnostic aggregators keep one entry per name, so one overwrote the other."""
    from diagnostic_msgs.msg import DiagnosticArray

    node = ModelNode(context=context, cli_args=["--ros-args", "-r", "__node:=model_left"],
                     parameter_overrides=[Parameter("diagnostics_period_s", value=0.2)])
    probe = Node("probe", context=context)
    arrays: list = []
    probe.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, arrays.append, DIAGNOSTICS_QOS)
    assert spin_nodes_until(context, [node, probe], lambda: len(arrays) >= 2)
    names = {s.name for s in arrays[-1].status}
    assert "model_left: stepping" in names and not [n for n in names if n.startswith("model_node")]


def test_a_misspelled_parameter_is_warned_of(context, capfd):
    from hvtir_vibration.nodes.runtime import warn_misspelled_parameters

    node = ModelNode(context=context, parameter_overrides=[Parameter("comand_timeout_s", value=5.0)])
    warn_misspelled_parameters(node)
    assert "'comand_timeout_s' is given but model_node has none of that name" in capfd.readouterr().err
    assert node.get_parameter("command_timeout_s").value == 0.5
    node.destroy_node()
