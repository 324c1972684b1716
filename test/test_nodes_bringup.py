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

"""bringup --simulated on rclpy: commands, prediction, "measurement" and metrics on one desk."""
import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import Imu  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from hvtir_vibration import topics  # noqa: E402
from hvtir_vibration.live.bringup_plan import BringupOptions, plan  # noqa: E402
from hvtir_vibration.nodes.bringup import make_nodes  # noqa: E402
from hvtir_vibration.nodes.runtime import COMMAND_QOS, SENSOR_QOS  # noqa: E402
from rclpy_harness import spin_until  # noqa: E402


@pytest.mark.parametrize("over_dds", [False, True], ids=["in process", "over DDS"])
def test_the_simulated_chain_produces_metrics(over_dds):
    rclpy.init(args=[])
    nodes = []
    try:
        nodes = make_nodes(plan(BringupOptions(simulated=True, in_process=not over_dds)))
        assert [n.get_name() for n in nodes] == [
            "rotor_profile", "model_node", "imu_node", "comparator_node", "observer_node"]
        comparator = nodes[3]
        assert {i.source for i in comparator.in_process_inputs} == {"over DDS" if over_dds else "in process"}
        imu_subscriptions = [s for s in comparator.subscriptions if s.msg_type is Imu]
        assert len(imu_subscriptions) == (6 if over_dds else 0)  # nothing heard twice
        probe = Node("probe")
        nodes.append(probe)
        metrics, measured = [], []
        probe.create_subscription(Float64MultiArray, topics.comparison_metrics("gripper"), metrics.append, COMMAND_QOS)
        # the streams handed over in process are still published for everyone else
        probe.create_subscription(Imu, topics.measured_imu("gripper"), measured.append, SENSOR_QOS)
        executor = SingleThreadedExecutor()  # as runtime.spin runs them
        for node in nodes:
            executor.add_node(node)

        def compared():
            if not metrics:
                return False
            values = dict(zip(metrics[-1].layout.dim[0].label.split(","), metrics[-1].data))
            return values["sliding.n"] > 500

        assert spin_until(executor, compared, timeout_s=30.0)
        assert spin_until(executor, lambda: len(measured) > 10, timeout_s=5.0)
        executor.shutdown()
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
