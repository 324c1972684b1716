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

"""What the driver returns: one sample, a FIFO batch, and its fault counters."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.mpu6050.arrays import read_only
from hvtir_vibration.mpu6050.link import LinkFaults


@dataclass(frozen=True)
class ImuSample:
    """One sample from the data registers: m/s², rad/s and °C in the sensor frame.

    ``stamp_s`` is the driver clock just before the burst read; the sample was taken at most
    one sample period earlier (plus the DLPF's delay, see ``hvtir_vibration.dlpf``).
    """

    stamp_s: float
    accel_mps2: FloatArray
    gyro_rads: FloatArray
    temperature_c: float

    def __post_init__(self) -> None:
        read_only(self.accel_mps2)
        read_only(self.gyro_rads)


@dataclass(frozen=True)
class FifoBatch:
    """The complete FIFO packets since the previous read, stamped on the sample clock.

    ``lost_samples`` counts the samples the chip took since the previous batch that are not
    in this one (FIFO overflow, a FIFO read cut by a bus fault, a chip reset).  ``gyro_rads``
    is None when the FIFO holds the accelerometer only.  ``fifo_bytes`` is what the FIFO held
    when the read latched its count (None if the read stopped before it): how near an
    overflow the poll came.
    """

    stamp_s: FloatArray
    accel_mps2: FloatArray
    gyro_rads: FloatArray | None
    lost_samples: int = 0
    fifo_bytes: int | None = None

    def __post_init__(self) -> None:
        read_only(self.stamp_s)
        read_only(self.accel_mps2)
        read_only(self.gyro_rads)

    def __len__(self) -> int:
        return len(self.stamp_s)


@dataclass(frozen=True)
class DriverEvents:
    """What faults cost the sample stream, counted by the driver."""

    chip_resets: int = 0
    fifo_overflows: int = 0
    fifo_resyncs: int = 0
    lost_samples: int = 0
    #: reads whose newest stamp came more than a period after the read that delivered it: the chip's
    #: clock is further off its rate than the stamps follow (``SampleClock.tolerance``), and they drift
    stamps_ahead_of_reads: int = 0


@dataclass(frozen=True)
class Mpu6050Diagnostics(DriverEvents, LinkFaults):
    """Every fault the driver met (bus and chip) and what it cost, since it was created."""

    @classmethod
    def of(cls, link: LinkFaults, events: DriverEvents) -> Mpu6050Diagnostics:
        return cls(**asdict(link), **asdict(events))
