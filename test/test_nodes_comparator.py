"""comparator_node on rclpy: best-effort IMU streams in, labelled metrics and diagnostics out."""
import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import Imu  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from hvtir_vibration import conversions, topics  # noqa: E402
from hvtir_vibration.nodes.comparator_node import ComparatorNode  # noqa: E402
from hvtir_vibration.nodes.ros_types import rclpy_types  # noqa: E402
from hvtir_vibration.nodes.runtime import COMMAND_QOS, DIAGNOSTICS_QOS, SENSOR_QOS  # noqa: E402
from rclpy_harness import spin_until  # noqa: E402

T0 = 1_700_000_000_000_000_000


def test_metrics_of_identical_streams(context):
    node = ComparatorNode(context=context, parameter_overrides=[
        Parameter("pairs", value=["gripper:gripper_e"]), Parameter("mountings", value=["+z"]),
        Parameter("report_period_s", value=0.2),
    ])
    probe = Node("probe", context=context)
    pred = probe.create_publisher(Imu, topics.predicted_imu("gripper_e"), SENSOR_QOS)
    meas = probe.create_publisher(Imu, topics.measured_imu("gripper"), SENSOR_QOS)
    metrics, diagnostics = [], []
    probe.create_subscription(Float64MultiArray, topics.comparison_metrics("gripper"), metrics.append, COMMAND_QOS)
    probe.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, diagnostics.append, DIAGNOSTICS_QOS)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(probe)
    types = rclpy_types()
    sent = [0]
    pair = node.pairs[0].pair

    def publish_some():
        # rclpy takes one message per subscription per wait and spin_until runs one callback per
        # call: publish more only while the node keeps up (under 40 predictions not yet taken), or
        # the 200-deep best-effort queues overflow and the comparator sees a decimated stream
        if sent[0] - pair.counters.predicted < 40:
            for _ in range(20):
                k = sent[0]
                z = 9.81 + 0.3 * np.sin(2 * np.pi * 10 * k / 1000)
                pred.publish(conversions.imu(types, T0 + k * 1_000_000, "gripper_imu_link", (0.0, 0.0, z)))
                meas.publish(conversions.imu(types, T0 + k * 1_000_000 + 200_000, "gripper_imu_link",
                                             (0.0, 0.0, z)))
                sent[0] += 1
        labels = metrics[-1].layout.dim[0].label.split(",") if metrics else []
        return bool(labels) and dict(zip(labels, metrics[-1].data))["sliding.n"] >= 100

    try:
        # samples sent before discovery matched them would be lost and never counted as taken
        assert spin_until(executor, lambda: pred.get_subscription_count() > 0 and meas.get_subscription_count() > 0)
        assert spin_until(executor, publish_some, timeout_s=20.0)
    finally:
        executor.shutdown()
        node.destroy_node()
        probe.destroy_node()
    values = dict(zip(metrics[-1].layout.dim[0].label.split(","), metrics[-1].data))
    assert values["sliding.pearson_r"] > 0.99 and values["sliding.rmse"] < 0.01
    statuses = [s for d in diagnostics for s in d.status if s.name == "comparator_node: gripper"]
    assert statuses and isinstance(statuses[-1].level, bytes)
