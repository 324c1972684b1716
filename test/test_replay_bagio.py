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

"""Reading bags: both storage formats give the same samples; unusable messages are skipped and counted."""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer

from hvtir_vibration import conversions, topics
from hvtir_vibration.messages import IMU, JOINT_STATE, rosbags_types, typestore
from hvtir_vibration.replay.bagio import BagReader, CommandRecord, ImuRecord
from hvtir_vibration.replay.errors import BagError

TYPES = rosbags_types()
STORE = typestore()
IMU_TOPIC = topics.measured_imu("gripper")


def write_bag(path: Path, plugin: StoragePlugin, accel: np.ndarray, speeds: np.ndarray) -> None:
    """IMU at 1 kHz and commands at 100 Hz, stamped from 1000 s."""
    with Writer(path, version=9, storage_plugin=plugin) as bag:
        imu = bag.add_connection(IMU_TOPIC, IMU, typestore=STORE)
        cmd = bag.add_connection(topics.ROTOR_COMMAND, JOINT_STATE, typestore=STORE)
        for k, a in enumerate(accel):
            ns = 1000 * 10**9 + k * 10**6
            if k % 10 == 0:
                msg = conversions.joint_state(TYPES, ns, topics.ROTOR_JOINTS, speeds[k // 10])
                bag.write(cmd, ns, STORE.serialize_cdr(msg, JOINT_STATE))
            bag.write(imu, ns, STORE.serialize_cdr(conversions.imu(TYPES, ns, "gripper_imu_link", a), IMU))


def read(path: Path) -> tuple[dict[str, ImuRecord], CommandRecord]:
    with BagReader(path) as bag:
        return bag.read([IMU_TOPIC], topics.ROTOR_COMMAND, topics.ROTOR_JOINTS)


def test_sqlite3_and_mcap_read_back_identically(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    accel = rng.normal(size=(200, 3)) + [0.0, 0.0, 9.81]
    speeds = rng.uniform(0.0, 200.0, size=(20, 4))
    records = {}
    for plugin in (StoragePlugin.SQLITE3, StoragePlugin.MCAP):
        write_bag(tmp_path / plugin.name, plugin, accel, speeds)
        records[plugin] = read(tmp_path / plugin.name)
    (imus_sql, cmd_sql), (imus_mcap, cmd_mcap) = records.values()
    for imus, cmd in records.values():
        assert np.array_equal(imus[IMU_TOPIC].accel_mps2, accel)
        assert np.array_equal(imus[IMU_TOPIC].stamp_ns, 1000 * 10**9 + np.arange(200) * 10**6)
        assert np.array_equal(cmd.speeds_rads, speeds)
    assert np.array_equal(cmd_sql.stamp_ns, cmd_mcap.stamp_ns)


def test_bare_storage_file_reads_like_its_directory(tmp_path: Path) -> None:
    accel = np.tile([0.0, 0.0, 9.81], (50, 1))
    write_bag(tmp_path / "bag", StoragePlugin.MCAP, accel, np.full((5, 4), 100.0))
    imus, _ = read(tmp_path / "bag" / "bag.mcap")
    assert np.array_equal(imus[IMU_TOPIC].accel_mps2, accel)


def test_nan_messages_are_skipped_and_counted(tmp_path: Path) -> None:
    accel = np.tile([0.0, 0.0, 9.81], (100, 1))
    accel[[3, 50, 51], 1] = np.nan
    speeds = np.full((10, 4), 150.0)
    speeds[4, 2] = np.nan
    write_bag(tmp_path / "bag", StoragePlugin.MCAP, accel, speeds)
    imus, commands = read(tmp_path / "bag")
    assert (len(imus[IMU_TOPIC]), imus[IMU_TOPIC].skipped) == (97, 3)
    assert np.all(np.isfinite(imus[IMU_TOPIC].accel_mps2))
    assert (len(commands), commands.skipped) == (9, 1)
    assert "not finite" in commands.first_skip_reason


def test_wrong_type_names_both_types(tmp_path: Path) -> None:
    write_bag(tmp_path / "bag", StoragePlugin.MCAP, np.zeros((10, 3)), np.zeros((1, 4)))
    with BagReader(tmp_path / "bag") as bag, pytest.raises(BagError, match="has type sensor_msgs/msg/Imu, expected"):
        bag.require(IMU_TOPIC, JOINT_STATE)


def test_a_bug_in_the_imu_decoder_keeps_its_traceback(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Only rosbags' deserialiser errors mean a corrupt bag; our own code's errors are not hidden."""
    import hvtir_vibration.replay.bagio as bagio

    def broken(raws: Sequence[bytes | memoryview]) -> NoReturn:
        raise ZeroDivisionError("a bug")

    write_bag(tmp_path / "bag", StoragePlugin.MCAP, np.zeros((10, 3)), np.zeros((1, 4)))
    monkeypatch.setattr(bagio, "decode_imu", broken)
    with pytest.raises(ZeroDivisionError):
        read(tmp_path / "bag")


def test_written_bags_say_jazzy_and_offer_the_live_publishers_qos(tmp_path: Path) -> None:
    import yaml
    from rosbags.interfaces import QosDurability, QosReliability
    from rosbags.rosbag2 import Reader

    from hvtir_vibration import qos
    from hvtir_vibration.replay.bagio import BagWriter

    with BagWriter(tmp_path / "bag") as bag:
        bag.add_topic(topics.TF_STATIC, "tf2_msgs/msg/TFMessage", qos.LATCHED)
        bag.add_topic(topics.measured_imu("gripper"), IMU, qos.SENSOR)
    info = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["ros_distro"] == "jazzy"
    with Reader(tmp_path / "bag") as reader:
        offered = {c.topic: c.ext.offered_qos_profiles[0] for c in reader.connections}
    latched, sensor = offered[topics.TF_STATIC], offered[topics.measured_imu("gripper")]
    assert (latched.reliability, latched.durability, latched.depth) == (
        QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, 1)
    assert (sensor.reliability, sensor.durability, sensor.depth) == (
        QosReliability.BEST_EFFORT, QosDurability.VOLATILE, 200)
