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

"""Message field mapping of the nodes, through rosbags' Jazzy classes (the same fields as rclpy's)."""
import numpy as np
import pytest

from hvtir_vibration import conversions, messages
from hvtir_vibration.errors import ConfigError
from hvtir_vibration.live.health import Level, Status
from hvtir_vibration.live.pairing import metric_labels
from hvtir_vibration.live.specs.imu_node import DEFAULT_ACCEL_STDDEV_MPS2
from hvtir_vibration.live.specs.model_node import model_node_settings
from hvtir_vibration.mounting import Mounting

TYPES = messages.rosbags_types()
STORE = messages.typestore()
STAMP = 1_700_000_000_000_000_123


def round_trip(msg, typename):
    return STORE.deserialize_cdr(STORE.serialize_cdr(msg, typename), typename)


def test_virtual_imu_is_rep145_specific_force_in_the_real_sensors_frame():
    settings = model_node_settings({"imu_mountings": ("+z", "+z", "-x", "+z", "+z")})
    line_e = next(i for i in settings.imus if i.point == "line_e")
    assert line_e.frame_id == "line_e_imu_link"  # the frame of the real sensor it is compared with
    gripper = next(i for i in settings.imus if i.point == "gripper_e")
    assert gripper.frame_id == "gripper_imu_link"
    msg = conversions.imu(TYPES, 0, line_e.frame_id, (0.0, 0.0, 0.0))
    # as the node does per sample: vertical specific force along the sensor's up axis
    force = 9.9
    x, y, z = (force * line_e.mounting.up_in_sensor).tolist()
    msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = x, y, z
    msg.header.stamp = conversions.ns_to_stamp(TYPES, STAMP)
    back = round_trip(msg, messages.IMU)
    assert back.linear_acceleration.x == pytest.approx(-9.9)  # -x points up: +g reads on -x
    assert back.orientation_covariance[0] == -1.0 and back.angular_velocity_covariance[0] == -1.0
    assert conversions.stamp_to_ns(back.header.stamp) == STAMP
    assert Mounting.up_axis("-x").vertical(np.array([x, y, z])) == pytest.approx(9.9)


def test_measured_imu_covariances_come_from_the_stddevs():
    msg = conversions.imu(TYPES, STAMP, "gripper_imu_link", (0.0, 0.0, 9.8), (0.0, 0.0, 0.0),
                          DEFAULT_ACCEL_STDDEV_MPS2, 7.1e-4)
    back = round_trip(msg, messages.IMU)
    np.testing.assert_allclose(np.diag(np.reshape(back.linear_acceleration_covariance, (3, 3))),
                               DEFAULT_ACCEL_STDDEV_MPS2**2)
    assert back.angular_velocity_covariance[0] == pytest.approx(7.1e-4**2)
    assert back.orientation_covariance[0] == -1.0


def test_status_maps_to_diagnostic_status_with_an_int_level():
    status = Status(Level.STALE, "comparator_node: gripper", "no recent prediction", "hw",
                    {"paired": 12, "rmse": float("nan")})
    msg = conversions.diagnostic_status(TYPES, int(status.level), status.name, status.message,
                                        status.hardware_id, status.values)
    array = round_trip(conversions.diagnostic_array(TYPES, STAMP, [msg]), messages.DIAGNOSTIC_ARRAY)
    (back,) = array.status
    assert back.level == 3 and back.name == "comparator_node: gripper"
    assert {kv.key: kv.value for kv in back.values} == {"paired": "12", "rmse": "nan"}


def test_rclpy_levels_are_bytes():
    rclpy_like = messages.MessageTypes(**{**TYPES.__dict__, "level_is_bytes": True})
    assert rclpy_like.diagnostic_level(int(Level.WARN)) == b"\x01"


def test_metrics_array_carries_its_labels():
    labels = metric_labels()
    values = np.arange(len(labels), dtype=float)
    back = round_trip(conversions.labelled_array(TYPES, labels, values), messages.FLOAT64_MULTI_ARRAY)
    assert back.layout.dim[0].label.split(",") == list(labels)
    np.testing.assert_array_equal(back.data, values)
    assert "sliding.max_ratio" in labels and "landing.iqr_ratio" in labels


def test_rotor_command_round_trip():
    from hvtir_vibration.topics import ROTOR_JOINTS

    msg = conversions.joint_state(TYPES, STAMP, ROTOR_JOINTS, [1.0, 2.0, 3.0, 4.0])
    back = round_trip(msg, messages.JOINT_STATE)
    np.testing.assert_array_equal(conversions.rotor_speeds(back, ROTOR_JOINTS), [1.0, 2.0, 3.0, 4.0])


def test_a_rotor_command_no_rotor_reaches_is_refused_naming_the_models_limit():
    """One command of 1e200 rad/s left the model NaN until a restart, every prediction NaN meanwhile."""
    from hvtir_vibration.model import load_config
    from hvtir_vibration.paths import shipped_config
    from hvtir_vibration.topics import ROTOR_JOINTS

    rotors = load_config(shipped_config("hvtir_lab.yaml")).rotors
    assert rotors.max_speed == pytest.approx(3.0 * rotors.hover_speed)
    fast = conversions.joint_state(TYPES, STAMP, ROTOR_JOINTS, [rotors.hover_speed, 1e200, 0.0, 0.0])
    with pytest.raises(conversions.MessageError, match=f"past the model's limit, {rotors.max_speed:.0f} rad/s"):
        conversions.rotor_speeds(fast, ROTOR_JOINTS, rotors.max_speed)
    hover = conversions.joint_state(TYPES, STAMP, ROTOR_JOINTS, [rotors.max_speed] * 4)
    np.testing.assert_array_equal(conversions.rotor_speeds(hover, ROTOR_JOINTS, rotors.max_speed),
                                  [rotors.max_speed] * 4)


def test_float_sequences_take_each_librarys_container():
    # rclpy's generated float64[] setters accept array.array('d') or a Sequence; a numpy
    # array is neither and fails their check, while rosbags serialises numpy arrays.
    import array
    import dataclasses
    from collections.abc import Sequence

    rclpy_like = dataclasses.replace(TYPES, float_sequence_is_array=True)
    for types, container in ((TYPES, np.ndarray), (rclpy_like, array.array)):
        command = conversions.joint_state(types, STAMP, ("rotor_a", "rotor_b"), np.array([170.0, 171.5]))
        metrics = conversions.labelled_array(types, ("a", "b"), [1.0, float("nan")])
        for value in (command.velocity, command.position, command.effort, metrics.data):
            assert isinstance(value, container)
        assert isinstance(command.velocity, (array.array, Sequence)) == (container is array.array)
        np.testing.assert_array_equal(conversions.rotor_speeds(command, ("rotor_b", "rotor_a")), [171.5, 170.0])
    back = round_trip(conversions.joint_state(TYPES, STAMP, ("rotor_a",), [3.0]), messages.JOINT_STATE)
    assert list(back.velocity) == [3.0]


@pytest.mark.parametrize("axis", ["+x", "-x", "+y", "-y", "+z", "-z"])
def test_a_mounting_survives_its_tf_quaternion(axis):
    mounting = Mounting.up_axis(axis)
    q = mounting.quaternion()
    assert q[3] >= 0.0 and abs(np.linalg.norm(q) - 1.0) < 1e-12
    np.testing.assert_allclose(Mounting.from_quaternion(*q).rotation, mounting.rotation, atol=1e-12)
    assert Mounting.from_quaternion(*q).up_angle_to(mounting) < 1e-6


def test_a_quaternion_that_is_not_a_rotation_is_refused():
    with pytest.raises(ConfigError):
        Mounting.from_quaternion(0.0, 0.0, 0.0, 0.0)
    with pytest.raises(ConfigError):
        Mounting.from_quaternion(0.0, 0.0, 0.7, 0.8)  # squared norm 1.13: tf2 ignores it too


def test_a_quaternion_written_with_two_decimals_is_taken_as_tf2_takes_it():
    quarter_turn = Mounting.from_quaternion(0.0, 0.0, 0.70, 0.71)  # squared norm 0.9941
    assert quarter_turn.up_angle_to(Mounting.up_axis("+z")) < 1e-12
    np.testing.assert_allclose(quarter_turn.rotation @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=0.02)
