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

"""Pure conversions between ROS messages and the core's numbers (SI, REP 103/145).

Every builder takes a ``MessageTypes`` and fills every field, so it works for rclpy's
classes and for rosbags' (which have no defaults).  Readers raise ``MessageError`` with
one message naming what is wrong; callers skip and count such messages.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from hvtir_vibration.arrays import BoolArray, FloatArray, Floats, IntArray
from hvtir_vibration.errors import ConfigError, HvtirError
from hvtir_vibration.messages import (
    DiagnosticArrayLike,
    DiagnosticStatusLike,
    Float64MultiArrayLike,
    HeaderLike,
    ImuLike,
    JointStateLike,
    MessageTypes,
    TemperatureLike,
    TFMessageLike,
    TimeLike,
    Vector3StampedLike,
    WrenchStampedLike,
)
from hvtir_vibration.mounting import Mounting

NS_PER_S = 1_000_000_000
#: REP 145 / sensor_msgs/Imu: covariance[0] = -1 marks a field the source does not report.
NOT_REPORTED = np.array([-1.0, 0, 0, 0, 0, 0, 0, 0, 0])


class MessageError(HvtirError):
    """A message that cannot be used (missing joint, NaN, bad stamp...)."""


# -- time ------------------------------------------------------------------------------
def stamp_to_ns(stamp: TimeLike) -> int:
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def ns_to_stamp(types: MessageTypes, ns: int) -> TimeLike:
    sec, nanosec = divmod(int(ns), NS_PER_S)
    return types.Time(sec=sec, nanosec=nanosec)


def seconds_to_ns(seconds: float) -> int:
    return int(round(seconds * NS_PER_S))


def seconds_to_ns_array(seconds: FloatArray) -> IntArray:
    """int64 ns of float seconds, rounded like :func:`seconds_to_ns`."""
    return np.round(np.asarray(seconds, dtype=np.float64) * NS_PER_S).astype(np.int64)


def header(types: MessageTypes, ns: int, frame_id: str) -> HeaderLike:
    return types.Header(stamp=ns_to_stamp(types, ns), frame_id=frame_id)


# -- rotor commands ----------------------------------------------------------------------
def rotor_speeds(msg: JointStateLike, joints: Sequence[str], max_rads: float = math.inf) -> FloatArray:
    """rad/s of ``joints`` (in that order) from a JointState; all must be present, finite, >= 0 and
    at most ``max_rads`` (a model's ``rotors.max_speed``)."""
    names = list(msg.name)
    velocity = np.asarray(msg.velocity, dtype=float)
    if len(velocity) != len(names):
        raise MessageError(f"JointState has {len(names)} names but {len(velocity)} velocities")
    speeds = np.empty(len(joints))
    for i, joint in enumerate(joints):
        if joint not in names:
            raise MessageError(f"JointState lacks rotor joint {joint!r} (has {names})")
        speeds[i] = velocity[names.index(joint)]
    if not np.all(np.isfinite(speeds)):
        raise MessageError(f"JointState rotor velocity is not finite: {speeds.tolist()}")
    if np.any(speeds < 0):
        raise MessageError(f"JointState rotor velocity is negative: {speeds.tolist()} rad/s")
    if np.any(speeds > max_rads):
        raise MessageError(f"JointState rotor velocity {speeds.tolist()} rad/s is past the model's limit, "
                           f"{max_rads:.0f} rad/s (rotors.max_speed)")
    return speeds


def joint_state(types: MessageTypes, ns: int, joints: Sequence[str], speeds_rads: Floats) -> JointStateLike:
    return types.JointState(
        header=header(types, ns, ""),
        name=list(joints),
        position=types.float_sequence(()),
        velocity=types.float_sequence(speeds_rads),
        effort=types.float_sequence(()),
    )


# -- IMU ---------------------------------------------------------------------------------
#: The largest linear_acceleration taken as a reading (m/s², per axis): a thousand g, past any
#: accelerometer a landing robot carries (the MPU6050 reads ±16 g at most).  Past it a message is
#: damaged: one of 1e300, a flipped exponent bit, gave replay a 300-digit peak and the observer inf.
MAX_ACCEL_MPS2 = 1e4


def readings(accel_mps2: FloatArray) -> BoolArray:
    """Which rows of linear_acceleration (K, 3) are readings: finite, and within ±MAX_ACCEL_MPS2."""
    within: BoolArray = np.all(np.abs(np.asarray(accel_mps2, dtype=float)) <= MAX_ACCEL_MPS2, axis=1)
    return within


def covariance(stddev: float | None) -> FloatArray:
    """Diagonal 3x3 covariance (row-major, 9) from a per-axis stddev; None -> not reported."""
    if stddev is None:
        return NOT_REPORTED.copy()
    return np.diag(np.full(3, float(stddev) ** 2)).reshape(9)


def imu(
    types: MessageTypes,
    ns: int,
    frame_id: str,
    accel_mps2: Floats,
    gyro_rads: Floats | None = None,
    accel_stddev: float = 0.0,
    gyro_stddev: float = 0.0,
) -> ImuLike:
    """sensor_msgs/Imu with specific force (m/s^2) and optional angular rate (rad/s); no orientation."""
    ax, ay, az = (float(v) for v in accel_mps2)
    gx, gy, gz = (float(v) for v in gyro_rads) if gyro_rads is not None else (0.0, 0.0, 0.0)
    return types.Imu(
        header=header(types, ns, frame_id),
        orientation=types.Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
        orientation_covariance=NOT_REPORTED.copy(),
        angular_velocity=types.Vector3(x=gx, y=gy, z=gz),
        angular_velocity_covariance=covariance(gyro_stddev if gyro_rads is not None else None),
        linear_acceleration=types.Vector3(x=ax, y=ay, z=az),
        linear_acceleration_covariance=covariance(accel_stddev),
    )


# -- sensor mountings on /tf_static ---------------------------------------------------------
@dataclass(frozen=True)
class SensorMount:
    """A sensor frame (``child``) on the z-up link it is mounted on (``parent``), rotated by ``mounting``."""

    parent: str
    child: str
    mounting: Mounting


def static_transforms(types: MessageTypes, ns: int, mounts: Sequence[SensorMount]) -> TFMessageLike:
    """tf2_msgs/TFMessage of every mount, as tf2's static broadcaster sends them (rotation only)."""
    transforms = []
    for mount in mounts:
        x, y, z, w = mount.mounting.quaternion()
        transforms.append(types.TransformStamped(
            header=header(types, ns, mount.parent), child_frame_id=mount.child,
            transform=types.Transform(translation=types.Vector3(x=0.0, y=0.0, z=0.0),
                                      rotation=types.Quaternion(x=x, y=y, z=z, w=w)),
        ))
    return types.TFMessage(transforms=transforms)


@dataclass(frozen=True)
class UnusableMount:
    """A transform on /tf_static whose rotation is none (a zero or far from unit quaternion), and why.

    tf2 ignores such a transform; it matters only if a sensor is on that frame, so it is kept to be
    refused there: a robot's /tf_static holds its cameras' and arms' frames as well.
    """

    parent: str
    child: str
    reason: str


#: child frame -> its mount
Mounts = dict[str, SensorMount | UnusableMount]


def sensor_mounts(msg: TFMessageLike) -> Mounts:
    """child frame -> its mount, from a TFMessage (an :class:`UnusableMount` where the rotation is none)."""
    mounts: Mounts = {}
    for t in msg.transforms:
        q = t.transform.rotation
        try:
            mounts[t.child_frame_id] = SensorMount(t.header.frame_id, t.child_frame_id,
                                                   Mounting.from_quaternion(q.x, q.y, q.z, q.w))
        except ConfigError as exc:
            mounts[t.child_frame_id] = UnusableMount(t.header.frame_id, t.child_frame_id, str(exc))
    return mounts


# -- model outputs, health, metrics ---------------------------------------------------------
def vector3_stamped(types: MessageTypes, ns: int, frame_id: str, values: Floats) -> Vector3StampedLike:
    x, y, z = (float(v) for v in values)
    return types.Vector3Stamped(header=header(types, ns, frame_id), vector=types.Vector3(x=x, y=y, z=z))


def contact_wrench(types: MessageTypes, ns: int, frame_id: str, force_z_n: float) -> WrenchStampedLike:
    zero = types.Vector3(x=0.0, y=0.0, z=0.0)
    force = types.Vector3(x=0.0, y=0.0, z=float(force_z_n))
    return types.WrenchStamped(header=header(types, ns, frame_id),
                               wrench=types.Wrench(force=force, torque=zero))


def temperature(
    types: MessageTypes, ns: int, frame_id: str, celsius: float, variance: float = 0.0,
) -> TemperatureLike:
    return types.Temperature(header=header(types, ns, frame_id), temperature=float(celsius),
                             variance=float(variance))


def diagnostic_status(
    types: MessageTypes, level: int, name: str, message: str, hardware_id: str,
    values: Mapping[str, object],
) -> DiagnosticStatusLike:
    """DiagnosticStatus; ``level`` is 0 OK, 1 WARN, 2 ERROR, 3 STALE; values shown as text."""
    return types.DiagnosticStatus(
        level=types.diagnostic_level(level),
        name=name,
        message=message,
        hardware_id=hardware_id,
        values=[types.KeyValue(key=str(k), value=_text(v)) for k, v in values.items()],
    )


def diagnostic_array(types: MessageTypes, ns: int, statuses: Sequence[DiagnosticStatusLike]) -> DiagnosticArrayLike:
    return types.DiagnosticArray(header=header(types, ns, ""), status=list(statuses))


def labelled_array(types: MessageTypes, labels: Sequence[str], values: Floats) -> Float64MultiArrayLike:
    """Float64MultiArray whose one dimension's label lists the value names, comma separated."""
    dim = types.MultiArrayDimension(label=",".join(labels), size=len(labels), stride=len(labels))
    return types.Float64MultiArray(
        layout=types.MultiArrayLayout(dim=[dim], data_offset=0),
        data=types.float_sequence(values),
    )


def _text(value: object) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.6g}"
    return str(value)
