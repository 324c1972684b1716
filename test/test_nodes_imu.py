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

"""imu_node on rclpy with the simulated source: data_raw on the chip clock, and the calibrate service."""
import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import Imu  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from hvtir_vibration import conversions, topics  # noqa: E402
from hvtir_vibration.nodes.imu_node import ImuNode  # noqa: E402
from hvtir_vibration.topics import calibration_service  # noqa: E402
from hvtir_vibration.nodes.runtime import SENSOR_QOS, suite_executor  # noqa: E402
from rclpy_harness import spin_until, spun_apart  # noqa: E402


def test_simulated_sensor_streams_and_calibrates(context, tmp_path):
    node = ImuNode(context=context, parameter_overrides=[
        Parameter("source", value="simulated"), Parameter("sensors", value=["gripper"]),
        Parameter("simulated_offsets", value=["rotors.unbalance_amplitude*=0.0"]),  # still, for calibration
        Parameter("gripper.calibration_file", value=str(tmp_path / "gripper.yaml")),
        Parameter("calibration_samples", value=200),
    ])
    probe = Node("probe", context=context)
    received = []
    probe.create_subscription(Imu, topics.measured_imu("gripper"), received.append, SENSOR_QOS)
    client = probe.create_client(Trigger, calibration_service("gripper"))
    # the node on one thread, as it spins (runtime.spin): its calibrate service, a coroutine,
    # awaits its samples while the poll timer gathers them; the probe, a client, on rclpy's executor
    with spun_apart(context, node, probe) as probe_executor:
        assert spin_until(probe_executor, lambda: len(received) >= 500)
        stamps = np.array([conversions.stamp_to_ns(m.header.stamp) for m in received[100:]])
        assert np.all(np.diff(stamps) > 0)
        assert abs(np.median(np.diff(stamps)) - 1_000_000) < 50_000
        assert received[-1].header.frame_id == "gripper_imu_link"
        assert client.wait_for_service(timeout_sec=5.0)
        future = client.call_async(Trigger.Request())
        probe_executor.spin_until_future_complete(future, timeout_sec=15.0)
        response = future.result()
        assert response is not None and response.success, response
        assert (tmp_path / "gripper.yaml").is_file()


def test_each_sensor_frame_is_latched_on_tf_static_on_its_link(context, tmp_path):
    from tf2_msgs.msg import TFMessage

    from hvtir_vibration.nodes.runtime import STATIC_TRANSFORM_QOS

    node = ImuNode(context=context, parameter_overrides=[
        Parameter("source", value="simulated"), Parameter("sensors", value=["gripper", "line_e"]),
        Parameter("line_e.mounting", value="-x"),
        *(Parameter(f"{s}.calibration_file", value=str(tmp_path / f"{s}.yaml")) for s in ("gripper", "line_e")),
    ])
    probe = Node("probe", context=context)  # made after the node published: transient local still delivers
    received = []
    probe.create_subscription(TFMessage, topics.TF_STATIC, received.append, STATIC_TRANSFORM_QOS)
    executor = suite_executor([node, probe], context)
    try:
        assert spin_until(executor, lambda: bool(received))
        mounts = conversions.sensor_mounts(received[0])
        assert set(mounts) == {"gripper_imu_link", "line_e_imu_link"}
        assert mounts["line_e_imu_link"].parent == "line_e_link"
        np.testing.assert_allclose(mounts["line_e_imu_link"].mounting.up_in_sensor, [-1.0, 0.0, 0.0], atol=1e-12)
        np.testing.assert_allclose(mounts["gripper_imu_link"].mounting.up_in_sensor, [0.0, 0.0, 1.0], atol=1e-12)
    finally:
        executor.shutdown()
        node.destroy_node()
        probe.destroy_node()


def test_shared_transfers_false_reads_a_bus_chip_by_chip(context, tmp_path):
    node = ImuNode(context=context, parameter_overrides=[
        Parameter("source", value="simulated"), Parameter("sensors", value=["gripper", "line_e"]),
        Parameter("shared_transfers", value=False),
        *(Parameter(f"{s}.calibration_file", value=str(tmp_path / f"{s}.yaml")) for s in ("gripper", "line_e")),
    ])
    try:
        [reader] = node.readers  # both on bus 1
        assert len(reader.pollers) == 2
        assert reader.status("imu_node").values["FIFO transfers"] == "one transfer per chip, as asked"
    finally:
        node.destroy_node()


def test_a_simulated_robot_that_dies_is_a_sensor_down_and_the_node_runs_on(context, tmp_path):
    """The child process gone: every transfer fails, the bus reader polls on, /diagnostics says why."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from sensor_msgs.msg import JointState

    from hvtir_vibration.nodes.runtime import COMMAND_QOS, DIAGNOSTICS_QOS

    node = ImuNode(context=context, parameter_overrides=[
        Parameter("source", value="simulated"), Parameter("sensors", value=["gripper"]),
        Parameter("gripper.calibration_file", value=str(tmp_path / "gripper.yaml")),
        Parameter("diagnostics_period_s", value=0.2),
    ])
    probe = Node("probe", context=context)
    received, statuses = [], {}
    probe.create_subscription(Imu, topics.measured_imu("gripper"), received.append, SENSOR_QOS)
    probe.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, lambda d: statuses.update(
        {s.name: s for s in d.status}), DIAGNOSTICS_QOS)
    commands = probe.create_publisher(JointState, topics.ROTOR_COMMAND, COMMAND_QOS)

    def command():  # rotor commands keep coming: the robot's inputs are sent with every poll
        msg = JointState(name=list(topics.ROTOR_JOINTS), velocity=[600.0] * len(topics.ROTOR_JOINTS))
        msg.header.stamp = probe.get_clock().now().to_msg()
        commands.publish(msg)

    probe.create_timer(0.01, command)
    # no subscriber to the commands until the chips are read: a landing waiting for its subscribers
    # (rotor_profile's wait_for_subscribers) would otherwise start while the node still opens them
    assert node._robot_commands is None
    executor = suite_executor([node, probe], context)
    try:
        assert spin_until(executor, lambda: len(received) >= 100)
        assert node._robot_commands is not None

        def robot_cpu() -> float:  # the child's stats, kept by the bus reader between its polls
            source = statuses.get("imu_node: simulated source")
            values = {} if source is None else {v.key: v.value for v in source.values}
            return float(values.get("simulated robot process CPU (cores)", 0.0))

        assert spin_until(executor, lambda: robot_cpu() > 0.0)
        robot = node._robot
        robot._process.kill()
        robot._process.wait()

        def reported_down():
            sensor, source = statuses.get("imu_node: gripper"), statuses.get("imu_node: simulated source")
            return (sensor is not None and sensor.level == DiagnosticStatus.ERROR
                    and source is not None and source.level == DiagnosticStatus.ERROR)

        assert spin_until(executor, reported_down)
        assert "simulated robot gone" in statuses["imu_node: gripper"].message
        assert all(reader.alive for reader in node.readers)
    finally:
        executor.shutdown()
        node.destroy_node()
        probe.destroy_node()
