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
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import Imu  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from hvtir_vibration import topics  # noqa: E402
from hvtir_vibration.live.bringup_plan import BringupOptions, plan  # noqa: E402
from hvtir_vibration.nodes.bringup import make_nodes  # noqa: E402
from hvtir_vibration.nodes.runtime import COMMAND_QOS, SENSOR_QOS, suite_executor  # noqa: E402
from rclpy_harness import own_domain_id, spin_until  # noqa: E402


@pytest.mark.parametrize("over_dds", [False, True], ids=["in process", "over DDS"])
def test_the_simulated_chain_produces_metrics(over_dds):
    rclpy.init(args=[], domain_id=own_domain_id())
    nodes = []
    try:
        # the user's --ros-args win over the params files, as in a process of its own (as global
        # arguments they lost to the files in process)
        nodes = make_nodes(plan(BringupOptions(simulated=True, in_process=not over_dds),
                                ["--ros-args", "-p", "sliding_window_s:=12.5"]))
        assert [n.get_name() for n in nodes] == [
            "rotor_profile", "model_node", "imu_node", "comparator_node", "observer_node"]
        comparator = nodes[3]
        assert comparator.get_parameter("sliding_window_s").value == 12.5
        assert {i.source for i in comparator.in_process_inputs} == {"over DDS in batches" if over_dds else "in process"}
        batch_subscriptions = [s for s in comparator.subscriptions if s.topic_name.endswith("/batch")]
        assert len(batch_subscriptions) == (6 if over_dds else 0)  # nothing heard twice
        assert not [s for s in comparator.subscriptions if s.msg_type is Imu]
        probe = Node("probe")
        nodes.append(probe)
        metrics, measured = [], []
        probe.create_subscription(Float64MultiArray, topics.comparison_metrics("gripper"), metrics.append, COMMAND_QOS)
        # the streams handed over in process are still published for everyone else
        probe.create_subscription(Imu, topics.measured_imu("gripper"), measured.append, SENSOR_QOS)
        executor = suite_executor(nodes)  # as runtime.spin runs them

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


def _children(pid):
    return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]


def test_imu_process_runs_imu_node_beside_bringup_and_ends_with_it(tmp_path):
    """``--imu-process``: imu_node streams from a process of bringup's, and Ctrl-C ends both."""
    log = tmp_path / "bringup.log"  # a file, not a pipe: nothing blocks on a full pipe meanwhile
    domain = own_domain_id()
    bringup = subprocess.Popen(
        [sys.executable, "-m", "hvtir_vibration", "bringup", "--simulated", "--imu-process", "--no-observer"],
        stdout=log.open("w"), stderr=subprocess.STDOUT, start_new_session=True,
        env={**os.environ, "ROS_DOMAIN_ID": str(domain)})
    rclpy.init(args=[], domain_id=domain)
    probe = Node("probe_imu_process")
    measured = []
    probe.create_subscription(Imu, topics.measured_imu("gripper"), measured.append, SENSOR_QOS)
    executor = SingleThreadedExecutor()
    executor.add_node(probe)
    try:
        assert spin_until(executor, lambda: len(measured) > 100, timeout_s=60.0)
        (child,) = _children(bringup.pid)
        assert b"own_process_main" in Path(f"/proc/{child}/cmdline").read_bytes()
        assert {"imu_node", "model_node", "comparator_node"} <= set(probe.get_node_names())
    finally:
        executor.shutdown()
        probe.destroy_node()
        rclpy.try_shutdown()
        bringup.send_signal(signal.SIGINT)
        bringup.wait(timeout=30.0)
    output = log.read_text(errors="replace")
    assert bringup.returncode == 0, output
    assert not Path(f"/proc/{child}").exists()  # ended and reaped by bringup
    assert "process ended with exit code" not in output, output
    # none of ours; a SIGINT landing inside rclpy's Task.__init__ makes rclpy's Future.__del__
    # print "Exception ignored in ... 'Task' object has no attribute '_exception'" (seen once)
    assert not re.search(r'File ".*hvtir_vibration/', output), output
