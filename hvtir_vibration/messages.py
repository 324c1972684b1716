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

The ``...Like`` protocols are those fields, as both libraries' messages have them: a class
of either library is a ``type[ImuLike]``, built from keyword fields.  Plain fields are
attributes; nested messages, sequences and the fields whose type differs between the two
libraries (rosbags' numpy arrays and ints, rclpy's array.array and bytes) are read-only
properties, so that each library's own field types satisfy them.
"""
from __future__ import annotations

import array
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING, Protocol, cast

import numpy as np

from hvtir_vibration.arrays import Floats

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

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


class Message(Protocol):
    """A message of either library: its class takes every field by keyword (rosbags' have no defaults)."""

    def __init__(self, **fields: object) -> None: ...


class TimeLike(Message, Protocol):
    sec: int
    nanosec: int


class HeaderLike(Message, Protocol):

    @property
    def stamp(self) -> TimeLike: ...
    frame_id: str


class Vector3Like(Message, Protocol):
    x: float
    y: float
    z: float


class QuaternionLike(Message, Protocol):
    x: float
    y: float
    z: float
    w: float


class WrenchLike(Message, Protocol):

    @property
    def force(self) -> Vector3Like: ...
    @property
    def torque(self) -> Vector3Like: ...


class ImuLike(Message, Protocol):

    @property
    def header(self) -> HeaderLike: ...
    @property
    def orientation(self) -> QuaternionLike: ...
    @property
    def orientation_covariance(self) -> Floats: ...
    @property
    def angular_velocity(self) -> Vector3Like: ...
    @property
    def angular_velocity_covariance(self) -> Floats: ...
    @property
    def linear_acceleration(self) -> Vector3Like: ...
    @property
    def linear_acceleration_covariance(self) -> Floats: ...


class JointStateLike(Message, Protocol):

    @property
    def header(self) -> HeaderLike: ...
    @property
    def name(self) -> Sequence[str]: ...
    @property
    def position(self) -> Floats: ...
    @property
    def velocity(self) -> Floats: ...
    @property
    def effort(self) -> Floats: ...


class TemperatureLike(Message, Protocol):

    @property
    def header(self) -> HeaderLike: ...
    temperature: float
    variance: float


class WrenchStampedLike(Message, Protocol):

    @property
    def header(self) -> HeaderLike: ...
    @property
    def wrench(self) -> WrenchLike: ...


class BoolLike(Message, Protocol):
    data: bool


class MultiArrayDimensionLike(Message, Protocol):
    label: str
    size: int
    stride: int


class MultiArrayLayoutLike(Message, Protocol):

    @property
    def dim(self) -> Sequence[MultiArrayDimensionLike]: ...
    data_offset: int


class Float64MultiArrayLike(Message, Protocol):

    @property
    def layout(self) -> MultiArrayLayoutLike: ...
    @property
    def data(self) -> Floats: ...


class KeyValueLike(Message, Protocol):
    key: str
    value: str


class DiagnosticStatusLike(Message, Protocol):

    @property
    def level(self) -> int | bytes: ...
    name: str
    message: str
    hardware_id: str
    @property
    def values(self) -> Sequence[KeyValueLike]: ...


class DiagnosticArrayLike(Message, Protocol):

    @property
    def header(self) -> HeaderLike: ...
    @property
    def status(self) -> Sequence[DiagnosticStatusLike]: ...


class TransformLike(Message, Protocol):

    @property
    def translation(self) -> Vector3Like: ...
    @property
    def rotation(self) -> QuaternionLike: ...


class TransformStampedLike(Message, Protocol):

    @property
    def header(self) -> HeaderLike: ...
    child_frame_id: str
    @property
    def transform(self) -> TransformLike: ...


class TFMessageLike(Message, Protocol):

    @property
    def transforms(self) -> Sequence[TransformStampedLike]: ...


class Vector3StampedLike(Message, Protocol):

    @property
    def header(self) -> HeaderLike: ...
    @property
    def vector(self) -> Vector3Like: ...


@dataclass(frozen=True)
class MessageTypes:
    Time: type[TimeLike]
    Header: type[HeaderLike]
    Vector3: type[Vector3Like]
    Quaternion: type[QuaternionLike]
    Wrench: type[WrenchLike]
    Imu: type[ImuLike]
    JointState: type[JointStateLike]
    Temperature: type[TemperatureLike]
    WrenchStamped: type[WrenchStampedLike]
    Bool: type[BoolLike]
    MultiArrayDimension: type[MultiArrayDimensionLike]
    MultiArrayLayout: type[MultiArrayLayoutLike]
    Float64MultiArray: type[Float64MultiArrayLike]
    KeyValue: type[KeyValueLike]
    DiagnosticStatus: type[DiagnosticStatusLike]
    DiagnosticArray: type[DiagnosticArrayLike]
    Transform: type[TransformLike]
    TransformStamped: type[TransformStampedLike]
    TFMessage: type[TFMessageLike]
    Vector3Stamped: type[Vector3StampedLike]
    #: rclpy's DiagnosticStatus.level is bytes (b'\x00'), rosbags' is an int.
    level_is_bytes: bool = False
    #: rclpy's float64[] fields (JointState.velocity, Float64MultiArray.data) take an
    #: array.array('d') or a list (a numpy array fails their type check); rosbags' take numpy.
    float_sequence_is_array: bool = False

    def diagnostic_level(self, level: int) -> int | bytes:
        return bytes([level]) if self.level_is_bytes else int(level)

    def float_sequence(self, values: Floats) -> Floats:
        """``values`` as this library's float64[] field value."""
        values = np.asarray(values, dtype=float)
        return array.array("d", values.tobytes()) if self.float_sequence_is_array else values


@lru_cache(maxsize=1)
def typestore() -> Typestore:
    """The pinned ROS 2 Jazzy typestore of rosbags (one shared store: building it takes ~10 ms)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


@lru_cache(maxsize=1)
def rosbags_types() -> MessageTypes:
    # The typestore's classes are its store module's: named here, each is checked against its protocol.
    from rosbags.typesys.stores import ros2_jazzy as jazzy

    return MessageTypes(
        Time=jazzy.builtin_interfaces__msg__Time,
        Header=jazzy.std_msgs__msg__Header,
        Vector3=jazzy.geometry_msgs__msg__Vector3,
        Quaternion=jazzy.geometry_msgs__msg__Quaternion,
        Wrench=jazzy.geometry_msgs__msg__Wrench,
        Imu=jazzy.sensor_msgs__msg__Imu,
        JointState=jazzy.sensor_msgs__msg__JointState,
        Temperature=jazzy.sensor_msgs__msg__Temperature,
        WrenchStamped=jazzy.geometry_msgs__msg__WrenchStamped,
        Bool=jazzy.std_msgs__msg__Bool,
        MultiArrayDimension=jazzy.std_msgs__msg__MultiArrayDimension,
        MultiArrayLayout=jazzy.std_msgs__msg__MultiArrayLayout,
        Float64MultiArray=jazzy.std_msgs__msg__Float64MultiArray,
        KeyValue=jazzy.diagnostic_msgs__msg__KeyValue,
        DiagnosticStatus=jazzy.diagnostic_msgs__msg__DiagnosticStatus,
        DiagnosticArray=jazzy.diagnostic_msgs__msg__DiagnosticArray,
        Transform=jazzy.geometry_msgs__msg__Transform,
        TransformStamped=jazzy.geometry_msgs__msg__TransformStamped,
        TFMessage=jazzy.tf2_msgs__msg__TFMessage,
        Vector3Stamped=jazzy.geometry_msgs__msg__Vector3Stamped,
        level_is_bytes=False,
    )


# rosbags types what deserialize_cdr returns as object; it is an instance of the class named.
def deserialized_imu(store: Typestore, raw: bytes | memoryview) -> ImuLike:
    return cast("ImuLike", store.deserialize_cdr(raw, IMU))


def deserialized_joint_state(store: Typestore, raw: bytes | memoryview) -> JointStateLike:
    return cast("JointStateLike", store.deserialize_cdr(raw, JOINT_STATE))


def deserialized_tf_message(store: Typestore, raw: bytes | memoryview) -> TFMessageLike:
    return cast("TFMessageLike", store.deserialize_cdr(raw, TF_MESSAGE))


def deserialized_float64_multi_array(store: Typestore, raw: bytes | memoryview) -> Float64MultiArrayLike:
    return cast("Float64MultiArrayLike", store.deserialize_cdr(raw, FLOAT64_MULTI_ARRAY))
