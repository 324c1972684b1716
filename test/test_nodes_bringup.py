"""bringup --simulated on rclpy: commands, prediction, "measurement" and metrics on one desk."""
import argparse

import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from hvtir_vibration import topics  # noqa: E402
from hvtir_vibration.live.bringup import add_arguments, plan  # noqa: E402
from hvtir_vibration.nodes.bringup import make_nodes  # noqa: E402
from hvtir_vibration.nodes.runtime import COMMAND_QOS  # noqa: E402
from rclpy_harness import spin_until  # noqa: E402


def test_the_simulated_chain_produces_metrics():
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    rclpy.init(args=[])
    nodes = []
    try:
        nodes = make_nodes(plan(parser.parse_args(["--simulated"])))
        assert [n.get_name() for n in nodes] == ["model_node", "imu_node", "comparator_node", "rotor_profile"]
        probe = Node("probe")
        nodes.append(probe)
        metrics = []
        probe.create_subscription(Float64MultiArray, topics.comparison_metrics("gripper"), metrics.append, COMMAND_QOS)
        executor = SingleThreadedExecutor()  # as runtime.spin runs them
        for node in nodes:
            executor.add_node(node)

        def compared():
            if not metrics:
                return False
            values = dict(zip(metrics[-1].layout.dim[0].label.split(","), metrics[-1].data))
            return values["sliding.n"] > 500

        assert spin_until(executor, compared, timeout_s=30.0)
        executor.shutdown()
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
