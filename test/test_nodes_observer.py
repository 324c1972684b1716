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

"""observer_node on rclpy: the contact force estimated from emulated sensors, published and diagnosed."""
import math
import threading

import pytest

rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import Vector3Stamped, WrenchStamped  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from hvtir_vibration import topics  # noqa: E402
from hvtir_vibration.nodes.imu_node import ImuNode  # noqa: E402
from hvtir_vibration.nodes.observer_node import ObserverNode  # noqa: E402
from hvtir_vibration.nodes.runtime import COMMAND_QOS, SENSOR_QOS, connect_in_process, suite_executor  # noqa: E402
from rclpy_harness import spin_until  # noqa: E402


@pytest.mark.parametrize("in_process", [False, True], ids=["over DDS", "in process"])
def test_the_observer_estimates_the_contact_force_from_simulated_sensors(context, tmp_path, in_process):
    imu = ImuNode(context=context, parameter_overrides=[
        Parameter("source", value="simulated"), Parameter("simulated_offsets", value=["contact.stiffness*=1.0"]),
        *(Parameter(f"{s}.calibration_file", value=str(tmp_path / f"{s}.yaml")) for s in topics.MEASURED_SENSORS),
    ])
    observer = ObserverNode(context=context, parameter_overrides=[Parameter("diagnostics_period_s", value=0.2)])
    if in_process:
        assert len(connect_in_process([imu, observer])) == 3
    probe = Node("probe", context=context)
    wrenches, innovations, diagnostics = [], [], []
    probe.create_subscription(WrenchStamped, topics.observer_wrench("e"), wrenches.append, SENSOR_QOS)
    probe.create_subscription(Vector3Stamped, topics.observer_innovation("gripper"), innovations.append, SENSOR_QOS)
    probe.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, diagnostics.append, COMMAND_QOS)
    executor = suite_executor([imu, observer], context)
    # the probe takes its 2 kHz of messages one callback each: on the nodes' executor that starved
    # the observer's tick past its lag, as another process's subscriber never does
    probe_executor = SingleThreadedExecutor(context=context)
    probe_executor.add_node(probe)
    probing = threading.Thread(target=probe_executor.spin, daemon=True)
    probing.start()
    try:
        def estimating() -> bool:  # a stall of this machine can silence the emulated sensors for a while
            finite = sum(math.isfinite(i.vector.z) for i in innovations[-200:])
            return len(wrenches) > 500 and len(innovations) > 500 and finite > 100

        assert spin_until(executor, estimating, timeout_s=30.0)
        # hovering on the line: each contact carries part of the weight the rotors do not lift
        forces = [w.wrench.force.z for w in wrenches[-200:]]
        assert all(abs(f) < 200.0 for f in forces)
        assert wrenches[-1].header.frame_id == topics.contact_frame("e")
        # z: the predicted 1 sigma of the innovation; nan at a grid time whose sample was missing
        # or came later than the observer waits (a stall of this machine can do that)
        sigmas = [i.vector.z for i in innovations[-200:] if math.isfinite(i.vector.z)]
        assert all(s > 0.0 for s in sigmas)
        # the vertical at the sensor's point, not a frame of imu_node's that a robot may name otherwise
        assert innovations[-1].header.frame_id == topics.mount_link("gripper_e")

        def reported():
            names = {s.name for d in diagnostics for s in d.status}
            return {"observer_node: contact force", "observer_node: gripper"} <= names

        assert spin_until(executor, reported, timeout_s=5.0)
    finally:
        executor.shutdown()
        probe_executor.shutdown()
        probing.join(timeout=5.0)
        for node in (imu, observer, probe):
            node.destroy_node()
