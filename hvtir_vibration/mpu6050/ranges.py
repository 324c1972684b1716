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

"""Full-scale ranges and their sensitivities (register map, registers 27 and 28).

The driver, the emulator and the sensor model all convert with these functions, so the
three agree on what one LSB is.
"""

from __future__ import annotations

import math

import numpy as np

from hvtir_vibration.arrays import CountArray, FloatArray
from hvtir_vibration.mpu6050.errors import Mpu6050ConfigError

STANDARD_GRAVITY_MPS2 = 9.80665

#: Accelerometer range (g) -> sensitivity (LSB/g); AFS_SEL is the index in this order.
_ACCEL: dict[int, float] = {2: 16384.0, 4: 8192.0, 8: 4096.0, 16: 2048.0}
#: Gyroscope range (°/s) -> sensitivity (LSB per °/s); FS_SEL is the index in this order.
_GYRO: dict[int, float] = {250: 131.0, 500: 65.5, 1000: 32.8, 2000: 16.4}


def _select(table: dict[int, float], value: float, what: str) -> int:
    try:
        key = int(value) if float(value).is_integer() else None
    except (TypeError, ValueError):
        key = None
    if key not in table:
        raise Mpu6050ConfigError(f"{what} must be one of {sorted(table)}, got {value!r}")
    return key


def accel_range_bits(range_g: float) -> int:
    """ACCEL_CONFIG value (AFS_SEL in bits 4:3) for ``range_g``."""
    return sorted(_ACCEL).index(_select(_ACCEL, range_g, "accel_range_g")) << 3


def gyro_range_bits(range_dps: float) -> int:
    """GYRO_CONFIG value (FS_SEL in bits 4:3) for ``range_dps``."""
    return sorted(_GYRO).index(_select(_GYRO, range_dps, "gyro_range_dps")) << 3


def accel_range_from_bits(config: int) -> int:
    return sorted(_ACCEL)[(config >> 3) & 0x3]


def gyro_range_from_bits(config: int) -> int:
    return sorted(_GYRO)[(config >> 3) & 0x3]


def accel_mps2_per_lsb(range_g: float) -> float:
    return STANDARD_GRAVITY_MPS2 / _ACCEL[_select(_ACCEL, range_g, "accel_range_g")]


def gyro_rads_per_lsb(range_dps: float) -> float:
    return math.radians(1.0) / _GYRO[_select(_GYRO, range_dps, "gyro_range_dps")]


def to_counts(values: FloatArray, unit_per_lsb: float) -> CountArray:
    """Quantise to the nearest LSB and saturate like the 16-bit ADC."""
    counts = np.rint(np.asarray(values, dtype=np.float64) / unit_per_lsb)
    return np.clip(counts, -32768, 32767).astype(np.int16)
