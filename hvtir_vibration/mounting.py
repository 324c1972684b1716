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

"""How a sensor is mounted: the rotation from its frame to the world (REP 103: z up).

Shared by the MPU6050 calibration (which way is "up" while still), the emulator (turning a
true vertical specific force into what each axis reads) and the comparator (projecting a
measured specific force on the vertical).  Conversions are pure functions of the rotation.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.errors import ConfigError

_AXES = {"x": 0, "y": 1, "z": 2}
#: How far from 1 tf2 lets a transform's squared quaternion norm be (BufferCore::setTransform).
QUATERNION_NORM2_TOLERANCE = 0.01


def _rotation_taking(a: FloatArray, b: FloatArray) -> FloatArray:
    """The smallest rotation R with R @ a == b, for unit vectors a and b."""
    v = np.cross(a, b)
    c = float(a @ b)
    if c < -1.0 + 1e-12:  # opposite: half a turn about any axis normal to a
        normal = np.eye(3)[np.argmin(np.abs(a))]
        axis = np.cross(a, normal)
        axis /= np.linalg.norm(axis)
        return 2.0 * np.outer(axis, axis) - np.eye(3)
    vx: FloatArray = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + vx + vx @ vx / (1.0 + c)


@dataclass(frozen=True)
class Mounting:
    """``rotation`` is R_world_from_sensor: world = rotation @ sensor."""

    rotation: FloatArray

    def __post_init__(self) -> None:
        r = np.asarray(self.rotation, dtype=float)
        if r.shape != (3, 3) or not np.all(np.isfinite(r)):
            raise ConfigError(f"mounting rotation must be a finite 3x3 matrix, got {self.rotation!r}")
        if not np.allclose(r @ r.T, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
            raise ConfigError("mounting rotation must be a proper rotation (orthonormal, det +1)")
        object.__setattr__(self, "rotation", r)

    @classmethod
    def up_axis(cls, axis: str) -> Mounting:
        """A sensor whose axis ``axis`` ("+z", "-x", …) points up."""
        text = str(axis).strip().lower()
        sign = -1.0 if text.startswith("-") else 1.0
        name = text.lstrip("+-")
        if name not in _AXES or len(text) - len(name) > 1:
            raise ConfigError(f"up axis must be one of +x -x +y -y +z -z, got {axis!r}")
        sensor_up = np.zeros(3)
        sensor_up[_AXES[name]] = sign
        return cls(_rotation_taking(sensor_up, np.array([0.0, 0.0, 1.0])))

    @classmethod
    def parse(cls, value: str | Sequence[Sequence[float]]) -> Mounting:
        """From an up-axis string or a 3x3 rotation matrix (rows of R_world_from_sensor)."""
        if isinstance(value, str):
            return cls.up_axis(value)
        try:
            return cls(np.asarray(value, dtype=float))
        except (TypeError, ValueError):
            raise ConfigError(f"mounting must be an up axis like '+z' or a 3x3 matrix, got {value!r}") from None

    @classmethod
    def from_quaternion(cls, x: float, y: float, z: float, w: float) -> Mounting:
        """From a geometry_msgs/Quaternion of the sensor frame in its z-up parent (a /tf_static transform).

        Normalised where tf2 takes it, its squared norm within QUATERNION_NORM2_TOLERANCE of 1: a
        quaternion written with two decimals (0, 0, 0.70, 0.71) is a transform tf2 uses.
        """
        q = np.array([x, y, z, w], dtype=float)
        norm2 = float(q @ q)
        if not (np.isfinite(norm2) and abs(norm2 - 1.0) <= QUATERNION_NORM2_TOLERANCE):
            raise ConfigError(f"mounting quaternion must be a finite unit quaternion, got {[x, y, z, w]}")
        return cls(Rotation.from_quat(q / math.sqrt(norm2)).as_matrix())

    def quaternion(self) -> tuple[float, float, float, float]:
        """(x, y, z, w) of the rotation, w >= 0: the sensor frame's orientation in its z-up parent."""
        q = Rotation.from_matrix(self.rotation).as_quat()
        q = -q if q[3] < 0 else q  # as_quat(canonical=True) wants scipy 1.11; setup.py allows 1.10
        return float(q[0]), float(q[1]), float(q[2]), float(q[3])

    def describe(self) -> str:
        """The text ``-x up`` for a sensor axis pointing up, else the up direction in the sensor frame."""
        up = self.up_in_sensor
        axis = int(np.argmax(np.abs(up)))
        if abs(abs(up[axis]) - 1.0) < 1e-6:
            return f"{'+' if up[axis] > 0 else '-'}{'xyz'[axis]} up"
        return "up along ({:.3f}, {:.3f}, {:.3f})".format(*up)

    def up_angle_to(self, other: Mounting) -> float:
        """rad between the two mountings' up directions in the sensor frame."""
        return float(np.arccos(np.clip(self.up_in_sensor @ other.up_in_sensor, -1.0, 1.0)))

    @property
    def up_in_sensor(self) -> FloatArray:
        """World up (+z) as a unit vector in the sensor frame."""
        return self.rotation[2, :].copy()

    def vertical(self, sensor_vectors: FloatArray) -> FloatArray:
        """World-vertical component of sensor-frame vectors, shape (..., 3) -> (...)."""
        return np.asarray(sensor_vectors, dtype=np.float64) @ self.up_in_sensor

    def to_sensor(self, world_vectors: FloatArray) -> FloatArray:
        """World-frame vectors (..., 3) expressed in the sensor frame."""
        return np.asarray(world_vectors, dtype=np.float64) @ self.rotation

    def to_world(self, sensor_vectors: FloatArray) -> FloatArray:
        return np.asarray(sensor_vectors, dtype=np.float64) @ self.rotation.T
