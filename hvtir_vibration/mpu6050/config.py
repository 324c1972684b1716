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

"""The settings one MPU6050 runs with, validated against what the chip can do."""

from __future__ import annotations

from dataclasses import dataclass

from hvtir_vibration.dlpf import DLPF_SETTINGS
from hvtir_vibration.mpu6050.errors import Mpu6050ConfigError
from hvtir_vibration.mpu6050.ranges import accel_range_bits, gyro_range_bits
from hvtir_vibration.mpu6050.registers import (
    ACCEL_OUTPUT_RATE_HZ,
    BYTES_PER_AXIS_TRIPLE,
    FIFO_SIZE_BYTES,
    GYRO_OUTPUT_RATE_UNFILTERED_HZ,
    FifoEnable,
)

#: A requested rate is accepted when SMPLRT_DIV reaches it this closely.
_RATE_MATCH = 1e-3


@dataclass(frozen=True)
class Mpu6050Config:
    """Ranges (g, °/s), DLPF_CFG, output rate (Hz) and what goes into the FIFO."""

    accel_range_g: int = 2
    gyro_range_dps: int = 250
    dlpf_cfg: int = 3
    sample_rate_hz: float = 1000.0
    fifo: bool = True
    fifo_gyro: bool = False

    def __post_init__(self) -> None:
        accel_range_bits(self.accel_range_g)
        gyro_range_bits(self.gyro_range_dps)
        if self.dlpf_cfg not in DLPF_SETTINGS:
            raise Mpu6050ConfigError(f"dlpf_cfg must be an integer 0..6, got {self.dlpf_cfg!r}")
        if self.fifo_gyro and not self.fifo:
            raise Mpu6050ConfigError("fifo_gyro=True needs fifo=True")
        _divider_for(self.sample_rate_hz, self.internal_rate_hz, self.dlpf_cfg)

    @property
    def internal_rate_hz(self) -> float:
        """The rate SMPLRT_DIV divides: the gyro's 8 kHz without DLPF, else 1 kHz."""
        return GYRO_OUTPUT_RATE_UNFILTERED_HZ if self.dlpf_cfg == 0 else ACCEL_OUTPUT_RATE_HZ

    @property
    def rate_divider(self) -> int:
        """SMPLRT_DIV for ``sample_rate_hz``."""
        return _divider_for(self.sample_rate_hz, self.internal_rate_hz, self.dlpf_cfg)

    @property
    def sample_period_s(self) -> float:
        return (self.rate_divider + 1) / self.internal_rate_hz

    @property
    def fifo_sources(self) -> FifoEnable:
        return FifoEnable.ACCEL | FifoEnable.GYRO if self.fifo_gyro else FifoEnable.ACCEL

    @property
    def fifo_packet_bytes(self) -> int:
        return BYTES_PER_AXIS_TRIPLE * (2 if self.fifo_gyro else 1)

    @property
    def fifo_span_s(self) -> float:
        """How long the FIFO holds samples before it overflows (s): a poll held up longer loses some."""
        return FIFO_SIZE_BYTES // self.fifo_packet_bytes * self.sample_period_s


def _divider_for(sample_rate_hz: float, base_hz: float, dlpf_cfg: int) -> int:
    try:
        rate = float(sample_rate_hz)
    except (TypeError, ValueError):
        raise Mpu6050ConfigError(f"sample_rate_hz must be a number, got {sample_rate_hz!r}") from None
    # The accelerometer updates at 1 kHz whatever the divider: faster output would
    # repeat accelerometer samples (and the FIFO could not be drained over I2C anyway).
    if not base_hz / 256.0 <= rate <= ACCEL_OUTPUT_RATE_HZ:
        raise Mpu6050ConfigError(
            f"sample_rate_hz must lie in [{base_hz / 256.0:g}, {ACCEL_OUTPUT_RATE_HZ:g}] Hz "
            f"with dlpf_cfg {dlpf_cfg}, got {sample_rate_hz!r}"
        )
    divider = round(base_hz / rate) - 1
    if abs(base_hz / (divider + 1) / rate - 1.0) > _RATE_MATCH:
        nearby = sorted({base_hz / (d + 1) for d in (divider - 1, divider, divider + 1) if 0 <= d <= 255})
        raise Mpu6050ConfigError(
            f"sample_rate_hz {rate:g} is not {base_hz:g} Hz / (1 + SMPLRT_DIV); "
            f"nearest are {', '.join(f'{r:.4g}' for r in nearby)} Hz"
        )
    return divider
