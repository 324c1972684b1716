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

"""Vertical vibration from an accelerometer's specific force, and the common low-pass.

An accelerometer reads specific force f = a − g_vec, i.e. +g upwards at rest.  Its
vertical vibration is the world-vertical component of f minus g (acceleration without
gravity, MODEL.md §5), optionally less a bias: the mean of that vibration over an
interval in which the sensor is known to be still (where the true vibration is 0).
The prediction's virtual IMU reads the same specific force, so both sides go through
the same subtraction.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.compare.errors import CompareError
from hvtir_vibration.compare.series import checked_stamps, checked_window, sample_spacing_s, window_mask
from hvtir_vibration.dlpf import LowPass
from hvtir_vibration.errors import ConfigError
from hvtir_vibration.mounting import Mounting

#: g of MODEL.md §4 (m/s²).
GRAVITY_MPS2 = 9.81


def predicted_vibration(specific_force_mps2: FloatArray, gravity_mps2: float = GRAVITY_MPS2) -> FloatArray:
    """A virtual IMU's vertical specific force (m/s², +g at rest) as vibration (m/s²)."""
    return np.asarray(specific_force_mps2, dtype=np.float64) - gravity_mps2


def mean_in_interval(stamp_s: FloatArray, vibration: FloatArray, interval_s: tuple[float, float]) -> float:
    """The bias of ``vibration`` (m/s²): its mean over the finite samples stamped inside ``interval_s``."""
    values = vibration[window_mask(stamp_s, interval_s) & np.isfinite(vibration)]
    if values.size == 0:
        raise CompareError(
            f"the still interval {interval_s[0]:g}..{interval_s[1]:g} s holds no finite samples "
            f"(the data spans {stamp_s[0]:.6g}..{stamp_s[-1]:.6g} s)"
        )
    return float(values.mean())


@dataclass(frozen=True)
class MeasuredVibration:
    """Turns accelerometer samples into vertical vibration (m/s²).

    ``mounting`` says how the sensor sits (which axis is up, or a rotation);
    ``still_interval_s`` = (t0, t1), in the samples' time base, is an interval in which
    the sensor is still: the mean vibration there is taken as bias and removed.
    """

    mounting: Mounting
    gravity_mps2: float = GRAVITY_MPS2
    still_interval_s: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.gravity_mps2) and self.gravity_mps2 > 0.0):
            raise ConfigError(f"gravity_mps2 must be a positive acceleration, got {self.gravity_mps2!r}")
        if self.still_interval_s is not None:
            object.__setattr__(self, "still_interval_s", checked_window(self.still_interval_s, "still_interval_s"))

    def uncorrected(self, accel_mps2: FloatArray) -> FloatArray:
        """Vertical specific force minus g, before any bias removal: (K, 3) -> (K,)."""
        a = np.asarray(accel_mps2, dtype=float)
        if a.ndim != 2 or a.shape[1] != 3:
            raise CompareError(f"accel_mps2 must have shape (K, 3), got {a.shape}")
        return self.mounting.vertical(a) - self.gravity_mps2

    def bias_mps2(self, stamp_s: FloatArray, accel_mps2: FloatArray) -> float:
        """Mean uncorrected vibration over the still interval (0 without one)."""
        if self.still_interval_s is None:
            return 0.0
        t = checked_stamps(stamp_s)
        return mean_in_interval(t, self._uncorrected_at(t, accel_mps2), self.still_interval_s)

    def __call__(self, stamp_s: FloatArray, accel_mps2: FloatArray) -> FloatArray:
        """Vertical vibration (K,) m/s² of samples ``accel_mps2`` (K, 3) at ``stamp_s`` (K,) s."""
        t = checked_stamps(stamp_s)
        v = self._uncorrected_at(t, accel_mps2)
        if self.still_interval_s is None:
            return v
        return v - mean_in_interval(t, v, self.still_interval_s)

    def _uncorrected_at(self, stamp_s: FloatArray, accel_mps2: FloatArray) -> FloatArray:
        v = self.uncorrected(accel_mps2)
        if v.size != stamp_s.size:
            raise CompareError(f"accel_mps2 has {v.size} samples but stamp_s has {stamp_s.size}")
        return v


class StillBias:
    """The bias of :class:`MeasuredVibration` estimated sample by sample, for a live node.

    Feed uncorrected vibration; once a sample later than the interval's end has arrived,
    ``bias_mps2`` is the mean of the finite samples inside it (the same number the batch
    form gives, up to summation order).  Memory is two numbers.
    """

    def __init__(self, still_interval_s: tuple[float, float]):
        self.still_interval_s = checked_window(still_interval_s, "still_interval_s")
        self._sum = 0.0
        self._count = 0
        self._closed = False

    def push(self, stamp_s: FloatArray | float, vibration: FloatArray | float) -> None:
        t = np.atleast_1d(np.asarray(stamp_s, dtype=float))
        v = np.atleast_1d(np.asarray(vibration, dtype=float))
        if t.shape != v.shape:
            raise CompareError(f"stamp_s {t.shape} and vibration {v.shape} must have the same shape")
        inside = window_mask(t, self.still_interval_s) & np.isfinite(v)
        self._sum += float(v[inside].sum())
        self._count += int(np.count_nonzero(inside))
        self._closed = self._closed or bool(np.any(t > self.still_interval_s[1]))

    @property
    def ready(self) -> bool:
        """Whether the interval is over (a later sample arrived)."""
        return self._closed

    @property
    def samples(self) -> int:
        """The finite samples inside the interval so far."""
        return self._count

    @property
    def bias_mps2(self) -> float:
        if not self._closed:
            raise CompareError(f"the still interval ends at {self.still_interval_s[1]!r} s and has not ended yet")
        if self._count == 0:
            raise CompareError(
                f"the still interval {self.still_interval_s[0]!r}..{self.still_interval_s[1]!r} s "
                "held no finite samples"
            )
        return self._sum / self._count


def low_pass(stamp_s: FloatArray, values: FloatArray, bandwidth_hz: float) -> FloatArray:
    """``values`` through the project's low-pass (:class:`~hvtir_vibration.dlpf.LowPass`).

    The sample rate is 1 / the median spacing of ``stamp_s``.  Only the finite samples are
    filtered, in order; non-finite ones stay nan (so they are still skipped and counted)
    instead of poisoning the filter state for everything after them.
    """
    t = checked_stamps(stamp_s)
    v = np.asarray(values, dtype=float)
    if v.shape != t.shape:
        raise CompareError(f"values {v.shape} and stamp_s {t.shape} must have the same shape")
    out = np.full_like(v, math.nan)
    finite = np.isfinite(v)
    if np.any(finite):
        lowpass = LowPass(bandwidth_hz, 1.0 / sample_spacing_s(t))
        out[finite] = lowpass.apply(v[finite])[:, 0]
    return out
