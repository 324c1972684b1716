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

"""What an MPU6050 reports for a true specific force and angular rate (datasheet model).

Errors come from the product specification (PS-MPU-6000A rev 3.4, tables 6.1/6.2):
white noise of 400 µg/√Hz (accelerometer) and 0.005 °/s/√Hz (gyroscope), a constant bias
and sensitivity error per axis, the DLPF (through the shared
:class:`~hvtir_vibration.dlpf.LowPass` stand-in), quantisation to one LSB of the selected
range and saturation of the 16-bit output.  The emulator feeds this chain tick by tick; the
synthetic bag generator calls :func:`simulate_readings` on a whole signal.  Both draw noise
from a caller-seeded ``numpy.random.Generator``, one (6,) draw per sample, so a signal fed
in one call or in chunks gives the same output bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hvtir_vibration.arrays import CountArray, FloatArray
from hvtir_vibration.dlpf import LowPass, dlpf_setting
from hvtir_vibration.mpu6050.arrays import vector3
from hvtir_vibration.mpu6050.errors import Mpu6050ConfigError
from hvtir_vibration.mpu6050.ranges import (
    STANDARD_GRAVITY_MPS2,
    accel_mps2_per_lsb,
    gyro_rads_per_lsb,
    to_counts,
)
from hvtir_vibration.mpu6050.registers import TEMP_LSB_PER_DEGC, TEMP_OFFSET_DEGC

#: Initial tolerances from the product specification, used by :meth:`SensorModel.typical`.
ACCEL_ZERO_G_TOLERANCE_MPS2 = np.array([0.050, 0.050, 0.080]) * STANDARD_GRAVITY_MPS2
GYRO_ZERO_RATE_TOLERANCE_RADS = math.radians(20.0)
SENSITIVITY_TOLERANCE = 0.03
#: The largest offset the datasheet allows on a still sensor's vertical axis (m/s²): the
#: widest zero-g tolerance plus the sensitivity error at 1 g.  A bias beyond it means a
#: wrong mounting or a "still" interval that was not still, more likely than a bad chip.
VERTICAL_OFFSET_TOLERANCE_MPS2 = (float(np.max(ACCEL_ZERO_G_TOLERANCE_MPS2))
                                  + SENSITIVITY_TOLERANCE * STANDARD_GRAVITY_MPS2)

_VECTOR_FIELDS = ("accel_bias_mps2", "gyro_bias_rads", "accel_scale_error", "gyro_scale_error")


def _zeros() -> FloatArray:
    return np.zeros(3)


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class SensorModel:
    """Error parameters of one chip; a ``scale_error`` of 0.02 reads 2 % high."""

    accel_noise_density_g_rthz: float = 400e-6
    gyro_noise_density_dps_rthz: float = 0.005
    accel_bias_mps2: FloatArray = field(default_factory=_zeros)
    gyro_bias_rads: FloatArray = field(default_factory=_zeros)
    accel_scale_error: FloatArray = field(default_factory=_zeros)
    gyro_scale_error: FloatArray = field(default_factory=_zeros)
    temperature_c: float = 25.0
    #: False passes the signal unfiltered: for known-answer tests of the register level.
    dlpf: bool = True

    def __post_init__(self) -> None:
        for name in _VECTOR_FIELDS:
            value = vector3(getattr(self, name), f"sensor model {name}", Mpu6050ConfigError)
            object.__setattr__(self, name, value)
        for name in ("accel_noise_density_g_rthz", "gyro_noise_density_dps_rthz"):
            if not float(getattr(self, name)) >= 0.0:
                raise Mpu6050ConfigError(f"sensor model {name} must be >= 0, got {getattr(self, name)!r}")

    @classmethod
    def ideal(cls) -> SensorModel:
        """No noise, bias, sensitivity error or filter: only quantisation and saturation."""
        return cls(accel_noise_density_g_rthz=0.0, gyro_noise_density_dps_rthz=0.0, dlpf=False)

    @classmethod
    def typical(cls, rng: np.random.Generator) -> SensorModel:
        """A chip drawn uniformly within the datasheet's initial bias and sensitivity tolerances."""
        return cls(
            accel_bias_mps2=rng.uniform(-1.0, 1.0, 3) * ACCEL_ZERO_G_TOLERANCE_MPS2,
            gyro_bias_rads=rng.uniform(-1.0, 1.0, 3) * GYRO_ZERO_RATE_TOLERANCE_RADS,
            accel_scale_error=rng.uniform(-1.0, 1.0, 3) * SENSITIVITY_TOLERANCE,
            gyro_scale_error=rng.uniform(-1.0, 1.0, 3) * SENSITIVITY_TOLERANCE,
        )


@dataclass(frozen=True)
class ChipSettings:
    """The register settings the signal chain depends on."""

    accel_range_g: int = 2
    gyro_range_dps: int = 250
    dlpf_cfg: int = 3


class SignalChain:
    """Streaming chain: true signal sampled at ``sample_rate_hz`` -> 16-bit output counts.

    Filter state and the noise stream carry over between calls.
    """

    def __init__(
        self,
        model: SensorModel,
        settings: ChipSettings,
        sample_rate_hz: float,
        rng: np.random.Generator,
    ):
        self.model = model
        self.settings = settings
        self.accel_mps2_per_lsb = accel_mps2_per_lsb(settings.accel_range_g)
        self.gyro_rads_per_lsb = gyro_rads_per_lsb(settings.gyro_range_dps)
        self._rng = rng
        # White noise of density D has a standard deviation of D * sqrt(fs / 2) per sample;
        # filtered by the DLPF it keeps density D inside the passband, as the chip's does.
        root_half_rate = math.sqrt(0.5 * sample_rate_hz)
        self._accel_sigma_mps2 = model.accel_noise_density_g_rthz * STANDARD_GRAVITY_MPS2 * root_half_rate
        self._gyro_sigma_rads = math.radians(model.gyro_noise_density_dps_rthz) * root_half_rate
        self._accel_filter: LowPass | None = None
        self._gyro_filter: LowPass | None = None
        if model.dlpf:
            setting = dlpf_setting(settings.dlpf_cfg)
            self._accel_filter = LowPass(setting.accel_bandwidth_hz, sample_rate_hz, 3)
            self._gyro_filter = LowPass(setting.gyro_bandwidth_hz, sample_rate_hz, 3)

    def counts(
        self, specific_force_mps2: FloatArray, angular_rate_rads: FloatArray
    ) -> tuple[CountArray, CountArray]:
        """Accelerometer and gyroscope output counts, both int16 of shape (K, 3)."""
        force = np.asarray(specific_force_mps2, dtype=float).reshape(-1, 3)
        rate = np.asarray(angular_rate_rads, dtype=float).reshape(-1, 3)
        if force.shape != rate.shape:
            raise Mpu6050ConfigError(
                f"specific force {force.shape} and angular rate {rate.shape} "
                "must have the same number of samples"
            )
        m = self.model
        noise = self._rng.standard_normal((force.shape[0], 6))
        accel = (
            force * (1.0 + m.accel_scale_error) + m.accel_bias_mps2 + noise[:, :3] * self._accel_sigma_mps2
        )
        gyro = rate * (1.0 + m.gyro_scale_error) + m.gyro_bias_rads + noise[:, 3:] * self._gyro_sigma_rads
        if self._accel_filter is not None and self._gyro_filter is not None:
            accel = self._accel_filter.apply(accel)
            gyro = self._gyro_filter.apply(gyro)
        return to_counts(accel, self.accel_mps2_per_lsb), to_counts(gyro, self.gyro_rads_per_lsb)

    def temperature_count(self) -> int:
        return int(
            np.clip(round((self.model.temperature_c - TEMP_OFFSET_DEGC) * TEMP_LSB_PER_DEGC), -32768, 32767)
        )


@dataclass(frozen=True)
class Readings:
    """What the chip reports: counts, and the same scaled to SI as the driver scales them."""

    accel_counts: CountArray
    gyro_counts: CountArray
    accel_mps2: FloatArray
    gyro_rads: FloatArray


def simulate_readings(
    specific_force_mps2: FloatArray,
    angular_rate_rads: FloatArray,
    rng: np.random.Generator | int,
    *,
    model: SensorModel | None = None,
    settings: ChipSettings | None = None,
    sample_rate_hz: float = 1000.0,
) -> Readings:
    """The chip's output for a true signal (K, 3) sampled at ``sample_rate_hz`` (sensor frame).

    ``rng`` is a Generator or a seed; the same seed gives the same readings bit for bit.
    """
    chain = SignalChain(
        model or SensorModel(), settings or ChipSettings(), sample_rate_hz, np.random.default_rng(rng)
    )
    accel_counts, gyro_counts = chain.counts(specific_force_mps2, angular_rate_rads)
    return Readings(
        accel_counts=accel_counts,
        gyro_counts=gyro_counts,
        accel_mps2=(accel_counts * chain.accel_mps2_per_lsb).astype(np.float64, copy=False),
        gyro_rads=(gyro_counts * chain.gyro_rads_per_lsb).astype(np.float64, copy=False),
    )
