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

"""MPU6050 over I2C: the driver, a register-level emulator and the datasheet sensor model.

ROS-free: the IMU node wraps :class:`Mpu6050`; tests and dry runs put an
:class:`Mpu6050Emulator` (or an :class:`EmulatedBus` of several) where the ``smbus2.SMBus``
goes; the synthetic bag generator calls :func:`simulate_readings` directly.
"""

from hvtir_vibration.mpu6050.bus_round import FifoRound
from hvtir_vibration.mpu6050.calibration import (
    Calibration,
    StillnessLimits,
    calibrate,
    estimate_bias,
    load_calibration,
    save_calibration,
)
from hvtir_vibration.mpu6050.clock import ManualClock
from hvtir_vibration.mpu6050.config import Mpu6050Config
from hvtir_vibration.mpu6050.driver import Mpu6050
from hvtir_vibration.mpu6050.emulator import EmulatedBus, Mpu6050Emulator, Truth, at_rest
from hvtir_vibration.mpu6050.errors import (
    CalibrationError,
    Mpu6050BusError,
    Mpu6050ConfigError,
    Mpu6050Error,
    NoDataError,
    WrongDeviceError,
)
from hvtir_vibration.mpu6050.link import LinkFaults, SmbusLike
from hvtir_vibration.mpu6050.samples import FifoBatch, ImuSample, Mpu6050Diagnostics
from hvtir_vibration.mpu6050.sensor_model import (
    ChipSettings,
    Readings,
    SensorModel,
    SignalChain,
    simulate_readings,
)
from hvtir_vibration.mpu6050.timestamps import SampleClock

__all__ = [
    "Calibration",
    "CalibrationError",
    "ChipSettings",
    "EmulatedBus",
    "FifoBatch",
    "FifoRound",
    "ImuSample",
    "LinkFaults",
    "ManualClock",
    "Mpu6050",
    "Mpu6050BusError",
    "Mpu6050Config",
    "Mpu6050ConfigError",
    "Mpu6050Diagnostics",
    "Mpu6050Emulator",
    "Mpu6050Error",
    "NoDataError",
    "Readings",
    "SampleClock",
    "SensorModel",
    "SignalChain",
    "SmbusLike",
    "StillnessLimits",
    "Truth",
    "WrongDeviceError",
    "at_rest",
    "calibrate",
    "estimate_bias",
    "load_calibration",
    "save_calibration",
    "simulate_readings",
]
