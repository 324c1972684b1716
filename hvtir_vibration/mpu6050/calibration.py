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

"""Accelerometer and gyroscope bias from a still sensor, and its YAML file.

Still, an accelerometer reads gravity's reaction, 1 g along world up; the configured
:class:`~hvtir_vibration.mounting.Mounting` says where up is in the sensor frame, so the
accelerometer bias is the mean reading less ``g * up_in_sensor`` and the gyroscope bias is
the mean reading.  A sensitivity error on the up axis is folded into that axis's bias (it
cannot be told apart from one orientation).  Estimation is refused when the spread of the
samples says the sensor moved, or when the mean is too far from 1 g up for the mounting to
be right: a bias larger than the datasheet allows is a wrong orientation, not a bias.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.errors import ConfigError
from hvtir_vibration.mounting import Mounting
from hvtir_vibration.mpu6050.arrays import vector3
from hvtir_vibration.mpu6050.driver import Mpu6050
from hvtir_vibration.mpu6050.errors import CalibrationError
from hvtir_vibration.mpu6050.ranges import STANDARD_GRAVITY_MPS2
from hvtir_vibration.paths import write_whole
from hvtir_vibration.yamlfile import read_yaml

FORMAT_KEY = "mpu6050_calibration"
FORMAT_VERSION = 1


@dataclass(frozen=True)
class StillnessLimits:
    """What counts as still, per axis.

    The defaults sit well above the datasheet noise (about 0.03 m/s² and 6e-4 rad/s RMS at
    DLPF_CFG 3) and far below a vibrating platform; the bias bound is twice the worst
    zero-g tolerance (±80 mg).
    """

    max_accel_std_mps2: float = 0.1
    max_gyro_std_rads: float = 0.01
    max_accel_bias_mps2: float = 1.6


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class Calibration:
    """Biases to subtract from readings (sensor frame) and the mounting they assume.

    ``gyro_bias_rads`` is None where it was not measured (no gyro in the FIFO): saved as 0, it
    read as calibrated once the gyro was published, its bias (up to 20 °/s) left in.
    """

    accel_bias_mps2: FloatArray
    gyro_bias_rads: FloatArray | None
    mounting: Mounting
    sample_count: int

    def __post_init__(self) -> None:
        object.__setattr__(self, "accel_bias_mps2",
                           vector3(self.accel_bias_mps2, "calibration accel_bias_mps2", CalibrationError))
        if self.gyro_bias_rads is not None:
            object.__setattr__(self, "gyro_bias_rads",
                               vector3(self.gyro_bias_rads, "calibration gyro_bias_rads", CalibrationError))

    def correct_accel(self, accel_mps2: FloatArray) -> FloatArray:
        return np.asarray(accel_mps2, dtype=np.float64) - self.accel_bias_mps2

    def correct_gyro(self, gyro_rads: FloatArray) -> FloatArray:
        """The readings less the bias; as read where the bias was not measured."""
        gyro = np.asarray(gyro_rads, dtype=np.float64)
        return gyro if self.gyro_bias_rads is None else gyro - self.gyro_bias_rads


def estimate_bias(
    accel_mps2: FloatArray,
    gyro_rads: FloatArray | None,
    mounting: Mounting,
    limits: StillnessLimits | None = None,
) -> Calibration:
    """Biases from N still samples (N, 3) of each sensor (no gyro: its bias unmeasured); refuses a
    moving or mis-mounted one."""
    limits = limits or StillnessLimits()
    accel = np.asarray(accel_mps2, dtype=float).reshape(-1, 3)
    measured_gyro = gyro_rads is not None
    gyro = np.asarray(gyro_rads if measured_gyro else np.zeros_like(accel), dtype=float).reshape(-1, 3)
    if len(accel) < 2 or len(accel) != len(gyro):
        raise CalibrationError(
            "calibration needs the same number (>= 2) of accelerometer and gyro samples, "
            f"got {len(accel)} and {len(gyro)}"
        )
    accel_std, gyro_std = accel.std(axis=0), gyro.std(axis=0)
    if np.any(accel_std > limits.max_accel_std_mps2) or np.any(gyro_std > limits.max_gyro_std_rads):
        raise CalibrationError(
            "sensor is not still: per-axis spread is "
            f"{np.array2string(accel_std, precision=3)} m/s² (limit {limits.max_accel_std_mps2}) and "
            f"{np.array2string(gyro_std, precision=4)} rad/s (limit {limits.max_gyro_std_rads})"
        )
    mean = accel.mean(axis=0)
    accel_bias = mean - STANDARD_GRAVITY_MPS2 * mounting.up_in_sensor
    if np.linalg.norm(accel_bias) > limits.max_accel_bias_mps2:
        angle = np.degrees(np.arccos(np.clip(mean @ mounting.up_in_sensor / np.linalg.norm(mean), -1.0, 1.0)))
        raise CalibrationError(
            f"mean specific force {np.array2string(mean, precision=2)} m/s² is {angle:.0f}° from the "
            f"configured up {np.array2string(mounting.up_in_sensor, precision=2)} (sensor frame): "
            "wrong mounting or tilted sensor"
        )
    return Calibration(accel_bias, gyro.mean(axis=0) if measured_gyro else None, mounting, len(accel))


def calibrate(
    driver: Mpu6050,
    mounting: Mounting,
    sample_count: int = 500,
    limits: StillnessLimits | None = None,
) -> Calibration:
    """Read ``sample_count`` consecutive samples from ``driver`` and estimate the biases."""
    samples = [driver.read_sample() for _ in range(int(sample_count))]
    return estimate_bias(
        np.array([s.accel_mps2 for s in samples]), np.array([s.gyro_rads for s in samples]), mounting, limits
    )


def save_calibration(path: str | Path, calibration: Calibration) -> None:
    document = {
        FORMAT_KEY: FORMAT_VERSION,
        "mounting_rotation": calibration.mounting.rotation.tolist(),
        "accel_bias_mps2": calibration.accel_bias_mps2.tolist(),
        "gyro_bias_rads": None if calibration.gyro_bias_rads is None else calibration.gyro_bias_rads.tolist(),
        "sample_count": calibration.sample_count,
    }
    write_whole(Path(path), yaml.safe_dump(document, sort_keys=False))  # a failed save keeps the last calibration


def load_calibration(path: str | Path) -> Calibration:
    path = Path(path)
    document = read_yaml(path, "calibration", CalibrationError)
    if not isinstance(document, dict) or document.get(FORMAT_KEY) != FORMAT_VERSION:
        raise CalibrationError(
            f"{path} is not an MPU6050 calibration (needs '{FORMAT_KEY}: {FORMAT_VERSION}')"
        )
    try:
        return Calibration(
            accel_bias_mps2=document["accel_bias_mps2"],
            gyro_bias_rads=document["gyro_bias_rads"],
            mounting=Mounting.parse(document["mounting_rotation"]),
            sample_count=int(document["sample_count"]),
        )
    except KeyError as missing:
        raise CalibrationError(f"calibration {path} lacks the key {missing}") from None
    except (TypeError, ValueError, ConfigError) as error:  # ConfigError: a mounting that is no rotation
        raise CalibrationError(f"calibration {path} has a malformed value: {error}") from None
