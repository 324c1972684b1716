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

"""comparator_node on rclpy: best-effort IMU streams in (taken in bulk), metrics, landing summary, diagnostics."""
import math

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import Imu, JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from hvtir_vibration import conversions, topics  # noqa: E402
from hvtir_vibration.batches import BatchEncoder  # noqa: E402
from hvtir_vibration.errors import ConfigError  # noqa: E402
from hvtir_vibration.cdr import imu_encoder  # noqa: E402
from hvtir_vibration.model import LandingProfile  # noqa: E402
from hvtir_vibration.nodes.comparator_node import ComparatorNode  # noqa: E402
from hvtir_vibration.nodes.ros_types import rclpy_types  # noqa: E402
from hvtir_vibration.nodes.runtime import (  # noqa: E402
    COMMAND_QOS, DIAGNOSTICS_QOS, SENSOR_QOS, SUMMARY_QOS, EncodedStream, suite_executor,
)
from rclpy_harness import spin_until  # noqa: E402

MS = 1_000_000


def labelled(msg):
    return dict(zip(msg.layout.dim[0].label.split(","), msg.data))


@pytest.mark.parametrize("batches", [True, False], ids=["batches", "Imu messages"])
def test_streams_are_paired_and_each_landing_is_summarised(context, batches):
    node = ComparatorNode(context=context, parameter_overrides=[
        Parameter("pairs", value=["gripper:gripper_e"]), Parameter("mountings", value=["+z"]),
        Parameter("report_period_s", value=0.2), Parameter("max_lag_s", value=0.0),
        Parameter("take_batches", value=batches),
    ])
    probe = Node("probe", context=context)
    msg_type, suffix = (Float64MultiArray, "/batch") if batches else (Imu, "")
    pred = probe.create_publisher(msg_type, topics.predicted_imu("gripper_e") + suffix, SENSOR_QOS)
    meas = probe.create_publisher(msg_type, topics.measured_imu("gripper") + suffix, SENSOR_QOS)
    encoder = BatchEncoder(imu_encoder("gripper_imu_link").names)
    command = probe.create_publisher(JointState, topics.ROTOR_COMMAND, COMMAND_QOS)
    metrics, landings, diagnostics = [], [], []
    probe.create_subscription(Float64MultiArray, topics.comparison_metrics("gripper"), metrics.append, COMMAND_QOS)
    probe.create_subscription(Float64MultiArray, topics.landing_metrics("gripper"), landings.append, SUMMARY_QOS)
    probe.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, diagnostics.append, DIAGNOSTICS_QOS)
    executor = suite_executor([node, probe], context)
    types = rclpy_types()
    profile = LandingProfile(174.4, hold_s=0.3, ramp_s=0.4, stopped_s=0.5)
    t0_ns = node.get_clock().now().nanoseconds
    sent = [0]
    commands = []  # (stamp, message), sent once the clock has reached their stamp: a later one counts from its arrival

    def publish(publisher, stamps, z):
        if batches:
            publisher.publish(encoder.encode(np.array(stamps), np.column_stack([np.zeros((len(z), 2)), z])))
            return
        for stamp, value in zip(stamps, z):
            publisher.publish(conversions.imu(types, stamp, "gripper_imu_link", (0.0, 0.0, value)))

    def publish_some():
        # ahead of the node clock by no more than the streams' depth allows (the node drains every 20 ms)
        stamps, z = [], []
        while sent[0] < 1300 and t0_ns + sent[0] * MS <= node.get_clock().now().nanoseconds + 50 * MS:
            k = sent[0]
            stamps.append(t0_ns + k * MS)
            z.append(9.81 + 0.3 * np.sin(2 * np.pi * 10 * k / 1000) * profile.speeds_at(np.array([k / 1000]))[0, 0]
                     / 174.4)
            if k == 100:
                pred.publish(b"\x00\x01\x00\x00not a message")  # bad input: counted, and the node goes on
            if k % 10 == 0:
                speeds = profile.speeds_at(np.array([k / 1000]))[0]
                commands.append((stamps[-1], conversions.joint_state(types, stamps[-1], topics.ROTOR_JOINTS, speeds)))
            if k == 50:  # past the model's rotors.max_speed: refused, as model_node and replay refuse it
                garbled = conversions.joint_state(types, stamps[-1], topics.ROTOR_JOINTS, [1e4] * 4)
                commands.append((stamps[-1], garbled))
            sent[0] += 1
        while commands and commands[0][0] <= node.get_clock().now().nanoseconds:
            command.publish(commands.pop(0)[1])
        if stamps:
            publish(pred, stamps, z)
            publish(meas, [stamp + 200_000 for stamp in stamps], z)
        statuses = [s for d in diagnostics for s in d.status if s.name == "comparator_node: gripper"]
        return bool(landings) and bool(statuses) and any(labelled(m)["sliding.n"] >= 100 for m in metrics)

    try:
        # samples sent before discovery matched them would be lost and never counted
        assert spin_until(executor, lambda: pred.get_subscription_count() > 0 and meas.get_subscription_count() > 0
                          and command.get_subscription_count() > 0)
        assert spin_until(executor, publish_some, timeout_s=20.0)
    finally:
        executor.shutdown()
        node.destroy_node()
        probe.destroy_node()
    sliding = labelled(next(m for m in metrics if labelled(m)["sliding.n"] >= 100))
    assert sliding["sliding.pearson_r"] > 0.99 and sliding["sliding.rmse"] < 0.01
    landing = labelled(landings[0])
    # the deceleration: from the last command at hover (0.3 s) to the first with the rotors stopped (0.7 s);
    # the summary spans the samples in it, and best effort may lose some on a loaded machine (once
    # under colcon test: 0.328 s)
    assert node.landing_duration_s == pytest.approx(0.4, abs=1e-9)
    assert node.rejected_commands == 1
    assert 0.3 < landing["landing.t1_s"] - landing["landing.t0_s"] <= 0.4 + 2e-3
    assert landing["landing.pearson_r"] > 0.99 and math.isnan(landing["sliding.n"])
    pair = node.pairs[0].pair.counters
    assert pair.paired + pair.calibrating >= 0.99 * pair.measured and pair.timed_out == 0
    statuses = [s for d in diagnostics for s in d.status if s.name == "comparator_node: gripper"]
    assert isinstance(statuses[-1].level, bytes)
    values = {kv.key: kv.value for kv in statuses[-1].values}
    assert math.isfinite(float(values["measurement stamp-to-take p99 (ms)"]))
    assert values["rejected messages"] == "1"  # stamps here run ahead of the clock
    assert values["last rejected"].startswith("batch: not a Float64MultiArray" if batches else "1 of ")
    assert values["taken"] == ("prediction over DDS in batches and measurement over DDS in batches" if batches else
                               "prediction over DDS and measurement over DDS")


def test_a_remapped_streams_batches_follow_it(context):
    remap = ["--ros-args", "-r", f"{topics.predicted_imu('gripper_e')}:=remapped/imu"]
    node = ComparatorNode(context=context, cli_args=remap, parameter_overrides=[
        Parameter("pairs", value=["gripper:gripper_e"]), Parameter("mountings", value=["+z"])])
    producer = Node("producer", context=context, cli_args=remap)
    stream = EncodedStream(producer, Imu, topics.predicted_imu("gripper_e"), imu_encoder("gripper_imu_link"))
    executor = suite_executor([producer], context)  # not the comparator's: its drains would take the batch
    predicted = node.pairs[0].predicted
    try:
        assert stream.topic == "/remapped/imu" and predicted.subscription.topic_name == "/remapped/imu/batch"
        assert spin_until(executor, lambda: stream.batch_subscribers == 1)
        stream.publish(np.array([5 * MS, 6 * MS]), np.array([[0.0, 0.0, 9.8], [0.0, 0.0, 9.9]]))
        taken = []
        assert spin_until(executor, lambda: taken.append(predicted.take(0)) or taken[-1] is not None)
        stamps, accel = taken[-1]
        np.testing.assert_array_equal(stamps, [5 * MS, 6 * MS])
        np.testing.assert_array_equal(accel[:, 2], [9.8, 9.9])
        assert stream.unsent == 2  # nobody took the per-sample messages: they were never made
    finally:
        executor.shutdown()
        node.destroy_node()
        producer.destroy_node()


def test_its_drains_run_at_drain_period_s_and_refresh_the_sliding_metrics_within_a_report(context):
    node = ComparatorNode(context=context, parameter_overrides=[Parameter("drain_period_s", value=0.02)])
    try:
        periods_ns = sorted(timer.timer_period_ns for timer in node.timers)
        assert periods_ns == [20 * MS, 1000 * MS]
        # three pairs in turn: each pair's sliding metrics at least once per 1 s report
        assert node._sliding_every * 0.02 * len(node.pairs) <= 1.0
    finally:
        node.destroy_node()


def test_a_cross_check_refused_at_the_start_names_its_own_parameters(context):
    # rclpy declares every parameter in one set and named only its last (take_batches) in a refusal
    with pytest.raises(ConfigError, match=r"^comparator_node: parameters \['pairs', 'mountings'\] must have the same"):
        ComparatorNode(context=context, parameter_overrides=[Parameter("mountings", value=["+z"])])
