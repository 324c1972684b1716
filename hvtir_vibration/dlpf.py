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

"""The MPU6050 digital low-pass filter (DLPF_CFG) and a streaming stand-in for it.

The register map (RM-MPU-6000A rev 4.2, register 26 CONFIG) gives, per DLPF_CFG, the
accelerometer and gyroscope bandwidth and delay; the filter itself is undocumented.  A
second-order Butterworth low-pass at the listed bandwidth is used as its stand-in: its
low-frequency group delay (sqrt(2) / (2 pi f_c)) is within a few milliseconds of the listed
delays for the settings that matter here (44 Hz and up).  The model's virtual IMU, the
chip emulator and the comparator all filter through this one class, so that prediction
and measurement are compared like with like.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.errors import ConfigError


@dataclass(frozen=True)
class DlpfSetting:
    accel_bandwidth_hz: float
    accel_delay_s: float
    gyro_bandwidth_hz: float
    gyro_delay_s: float
    gyro_output_rate_hz: float


#: DLPF_CFG 0..6 -> bandwidths and delays from the register map, register 26.
DLPF_SETTINGS: dict[int, DlpfSetting] = {
    0: DlpfSetting(260.0, 0.0, 256.0, 0.98e-3, 8000.0),
    1: DlpfSetting(184.0, 2.0e-3, 188.0, 1.9e-3, 1000.0),
    2: DlpfSetting(94.0, 3.0e-3, 98.0, 2.8e-3, 1000.0),
    3: DlpfSetting(44.0, 4.9e-3, 42.0, 4.8e-3, 1000.0),
    4: DlpfSetting(21.0, 8.5e-3, 20.0, 8.3e-3, 1000.0),
    5: DlpfSetting(10.0, 13.8e-3, 10.0, 13.4e-3, 1000.0),
    6: DlpfSetting(5.0, 19.0e-3, 5.0, 18.6e-3, 1000.0),
}


def dlpf_setting(dlpf_cfg: int) -> DlpfSetting:
    try:
        return DLPF_SETTINGS[int(dlpf_cfg)]
    except (KeyError, ValueError, TypeError):
        raise ConfigError(f"dlpf_cfg must be an integer 0..6, got {dlpf_cfg!r}") from None


@dataclass(frozen=True)
class BiquadStateSpace:
    """One channel of a :class:`LowPass` as z[k+1] = f z[k] + g e[k], y[k] = h z[k] + j e[k].

    z is lfilter's transposed direct form II state, so an observer carrying it filters
    exactly as the model's virtual IMU does.
    """

    f: FloatArray  # (2, 2)
    g: FloatArray  # (2,)
    h: FloatArray  # (2,)
    j: float


class LowPass:
    """Streaming 2nd-order Butterworth low-pass over ``channels`` parallel signals.

    Feeding a signal in one call or in many chunks gives the same output (the filter
    state is carried), which is what lets live nodes and offline replay agree.
    """

    def __init__(self, bandwidth_hz: float, sample_rate_hz: float, channels: int = 1):
        nyquist = 0.5 * sample_rate_hz
        if not 0.0 < bandwidth_hz < nyquist:
            raise ConfigError(
                f"low-pass bandwidth {bandwidth_hz:g} Hz must lie between 0 and the Nyquist "
                f"frequency {nyquist:.6g} Hz of the {sample_rate_hz:.6g} Hz sample rate"
            )
        self.bandwidth_hz = float(bandwidth_hz)
        self.sample_rate_hz = float(sample_rate_hz)
        self.channels = int(channels)
        # One biquad: lfilter's direct form is as exact as second-order sections at order 2,
        # and its per-call cost (~5 µs) is a fifth of sosfilt's, which a live node pays per tick.
        self._b, self._a = signal.butter(2, bandwidth_hz, fs=sample_rate_hz)
        self._zi_unit: FloatArray = signal.lfilter_zi(self._b, self._a)  # (2,) for a unit step
        self._zi: FloatArray | None = None

    @classmethod
    def for_dlpf(cls, dlpf_cfg: int, sample_rate_hz: float, channels: int = 1) -> LowPass:
        return cls(dlpf_setting(dlpf_cfg).accel_bandwidth_hz, sample_rate_hz, channels)

    def state_space(self) -> BiquadStateSpace:
        b0, b1, b2 = self._b
        _, a1, a2 = self._a  # lfilter's a[0] is 1
        return BiquadStateSpace(
            f=np.array([[-a1, 1.0], [-a2, 0.0]]), g=np.array([b1 - a1 * b0, b2 - a2 * b0]),
            h=np.array([1.0, 0.0]), j=float(b0),
        )

    def steady_state(self, value: float) -> FloatArray:
        """(2,) the state in which a constant ``value`` passes unchanged."""
        return self._zi_unit * float(value)

    def reset(self, initial: FloatArray | float) -> None:
        """Start in steady state at ``initial`` (per channel), so a constant passes unchanged."""
        initial = np.broadcast_to(np.asarray(initial, dtype=float), (self.channels,))
        self._zi = self._zi_unit[:, None] * initial[None, :]

    @property
    def state(self) -> FloatArray | None:
        """The filter's memory (a copy), None before the first sample; assign it back to resume there."""
        return None if self._zi is None else self._zi.copy()

    @state.setter
    def state(self, zi: FloatArray | None) -> None:
        self._zi = None if zi is None else np.array(zi, dtype=float)

    def apply(self, samples: FloatArray) -> FloatArray:
        """Filter ``samples`` of shape (K, channels); the first call starts at samples[0]."""
        samples = np.asarray(samples, dtype=float).reshape(-1, self.channels)
        if samples.shape[0] == 0:
            return samples.copy()
        if self._zi is None:
            self.reset(samples[0])
        out: FloatArray
        out, self._zi = signal.lfilter(self._b, self._a, samples, axis=0, zi=self._zi)
        return out
