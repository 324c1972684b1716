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

"""Errors of the MPU6050 driver, all under one :class:`Mpu6050Error`.

They derive from the project's :class:`~hvtir_vibration.errors.HvtirError`, so the CLI
prints them on one line and the IMU node logs them and keeps running.
"""

from __future__ import annotations

from hvtir_vibration.errors import ConfigError, HvtirError


class Mpu6050Error(HvtirError):
    """Anything the MPU6050 driver could not do, with a message saying what and why."""


class Mpu6050ConfigError(Mpu6050Error, ConfigError):
    """A range, filter, rate or option that the chip cannot be set to."""


class WrongDeviceError(Mpu6050Error):
    """WHO_AM_I names another part (or none): the driver refuses to talk to it."""


class Mpu6050BusError(Mpu6050Error):
    """The I2C bus kept failing after retries and a reopen."""


class NoDataError(Mpu6050Error):
    """The chip is awake but produced no new sample in time."""


class CalibrationError(Mpu6050Error):
    """Bias estimation was refused (sensor moving, wrong mounting) or a file is invalid."""
