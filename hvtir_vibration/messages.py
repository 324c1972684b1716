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

"""The ROS message classes the project uses, gathered in one value.

Conversions (``hvtir_vibration.conversions``) take a ``MessageTypes`` so that the same
pure functions build rclpy messages in the nodes and rosbags messages offline: both carry
the same fields.  Offline classes come from the pinned ``Stores.ROS2_JAZZY`` typestore;
the rclpy set is made in ``hvtir_vibration.nodes`` (the only place that imports rclpy).
"""
from __future__ import annotations

import array
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from hvtir_vibration.arrays import FloatArray

#: Message type names, as in a bag's topic table.
IMU = "sensor_msgs/msg/Imu"
JOINT_STATE = "sensor_msgs/msg/JointState"
TEMPERATURE = "sensor_msgs/msg/Temperature"
WRENCH_STAMPED = "geometry_msgs/msg/WrenchStamped"
BOOL = "std_msgs/msg/Bool"
FLOAT64_MULTI_ARRAY = "std_msgs/msg/Float64MultiArray"
DIAGNOSTIC_ARRAY = "diagnostic_msgs/msg/DiagnosticArray"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
VECTOR3_STAMPED = "geometry_msgs/msg/Vector3Stamped"


@dataclass(frozen=True)
class MessageTypes:
    Time: Any
    Header: Any
    Vector3: Any
    Quaternion: Any
    Wrench: Any
    Imu: Any
    JointState: Any
    Temperature: Any
    WrenchStamped: Any
    Bool: Any
    MultiArrayDimension: Any
    MultiArrayLayout: Any
    Float64MultiArray: Any
    KeyValue: Any
    DiagnosticStatus: Any
    DiagnosticArray: Any
    Transform: Any
    TransformStamped: Any
    TFMessage: Any
    Vector3Stamped: Any
    #: rclpy's DiagnosticStatus.level is bytes (b'\x00'), rosbags' is an int.
    level_is_bytes: bool = False
    #: rclpy's float64[] fields (JointState.velocity, Float64MultiArray.data) take an
    #: array.array('d') or a list (a numpy array fails their type check); rosbags' take numpy.
    float_sequence_is_array: bool = False

    def diagnostic_level(self, level: int) -> int | bytes:
        return bytes([level]) if self.level_is_bytes else int(level)

    def float_sequence(self, values: Sequence[float] | FloatArray) -> Any:
        """``values`` as this library's float64[] field value."""
        values = np.asarray(values, dtype=float)
        return array.array("d", values.tobytes()) if self.float_sequence_is_array else values


@lru_cache(maxsize=1)
def typestore():  # noqa: ANN201 - rosbags' Typestore, imported lazily
    """The pinned ROS 2 Jazzy typestore of rosbags (one shared store: building it takes ~10 ms)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


@lru_cache(maxsize=1)
def rosbags_types() -> MessageTypes:
    types = typestore().types
    return MessageTypes(
        Time=types["builtin_interfaces/msg/Time"],
        Header=types["std_msgs/msg/Header"],
        Vector3=types["geometry_msgs/msg/Vector3"],
        Quaternion=types["geometry_msgs/msg/Quaternion"],
        Wrench=types["geometry_msgs/msg/Wrench"],
        Imu=types[IMU],
        JointState=types[JOINT_STATE],
        Temperature=types[TEMPERATURE],
        WrenchStamped=types[WRENCH_STAMPED],
        Bool=types[BOOL],
        MultiArrayDimension=types["std_msgs/msg/MultiArrayDimension"],
        MultiArrayLayout=types["std_msgs/msg/MultiArrayLayout"],
        Float64MultiArray=types[FLOAT64_MULTI_ARRAY],
        KeyValue=types["diagnostic_msgs/msg/KeyValue"],
        DiagnosticStatus=types["diagnostic_msgs/msg/DiagnosticStatus"],
        DiagnosticArray=types[DIAGNOSTIC_ARRAY],
        Transform=types["geometry_msgs/msg/Transform"],
        TransformStamped=types["geometry_msgs/msg/TransformStamped"],
        TFMessage=types[TF_MESSAGE],
        Vector3Stamped=types[VECTOR3_STAMPED],
        level_is_bytes=False,
    )
