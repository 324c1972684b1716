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

"""Comparing named prediction/measurement pairs in one call (offline replay and reports).

Per pair: the prediction is interpolated onto the measured times; optionally the best
lag within ±max_lag_s is searched over the window and compensated; optionally both
signals go through the same low-pass on the measured time base (over the whole record,
so the filter has settled when the window opens); then the window is cut and measured.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from hvtir_vibration.arrays import BoolArray, FloatArray
from hvtir_vibration.compare.align import best_lag, interpolate
from hvtir_vibration.compare.metrics import PairMetrics, pair_metrics
from hvtir_vibration.compare.series import Series, checked_window, occupied_window_mask
from hvtir_vibration.compare.vibration import low_pass
from hvtir_vibration.errors import ConfigError


@dataclass(frozen=True)
class AlignedPair:
    """Prediction and measurement on the measured times, after lag and low-pass.

    ``lag_s`` > 0: the measurement lags the prediction; ``lag_correlation`` is the peak
    normalised cross-correlation (nan when no lag search was made).
    """

    stamp_s: FloatArray
    pred: FloatArray
    meas: FloatArray
    lag_s: float
    lag_correlation: float


@dataclass(frozen=True)
class Comparator:
    """How pairs are compared.

    ``window_s``: the landing window (t0, t1) in the series' time base (``None``: all of
    the measurement); ``max_lag_s``: search a lag within ± this (``None``: compare as
    stamped); ``lowpass_hz``: bandwidth of the low-pass applied to both (``None``: none).
    """

    window_s: tuple[float, float] | None = None
    max_lag_s: float | None = None
    lowpass_hz: float | None = None

    def __post_init__(self) -> None:
        if self.window_s is not None:
            object.__setattr__(self, "window_s", checked_window(self.window_s))
        if self.max_lag_s is not None and not (math.isfinite(self.max_lag_s) and self.max_lag_s >= 0.0):
            raise ConfigError(f"max_lag_s must be a finite time >= 0 s, got {self.max_lag_s!r}")
        if self.lowpass_hz is not None and not (math.isfinite(self.lowpass_hz) and self.lowpass_hz > 0.0):
            raise ConfigError(f"lowpass_hz must be a positive bandwidth, got {self.lowpass_hz!r}")

    def align(self, pred: Series, meas: Series) -> AlignedPair:
        """``pred`` on ``meas``'s time base, lag-compensated and filtered, over the whole record."""
        t = meas.stamp_s
        lag_s, lag_r = 0.0, math.nan
        if self.max_lag_s is not None:
            keep = self._window(t)
            as_stamped = interpolate(pred.stamp_s, pred.values, t)
            estimate = best_lag(t[keep], as_stamped[keep], meas.values[keep], self.max_lag_s)
            lag_s, lag_r = estimate.lag_s, estimate.correlation
        p = interpolate(pred.stamp_s + lag_s, pred.values, t)
        m = meas.values
        if self.lowpass_hz is not None:
            p, m = low_pass(t, p, self.lowpass_hz), low_pass(t, m, self.lowpass_hz)
        return AlignedPair(t, p, m, lag_s, lag_r)

    def compare_pair(self, pred: Series, meas: Series) -> PairMetrics:
        """Metrics of one pair over the landing window."""
        aligned = self.align(pred, meas)
        keep = self._window(aligned.stamp_s)
        return pair_metrics(aligned.pred[keep], aligned.meas[keep], aligned.stamp_s[keep], lag_s=aligned.lag_s)

    def _window(self, stamp_s: FloatArray) -> BoolArray:
        if self.window_s is None:
            return np.ones(stamp_s.size, dtype=bool)
        return occupied_window_mask(stamp_s, self.window_s)

    def compare(self, pairs: Mapping[str, tuple[Series, Series]]) -> dict[str, PairMetrics]:
        """Metrics of several named (prediction, measurement) pairs, e.g. "gripper_e", "line_e"."""
        return {name: self.compare_pair(pred, meas) for name, (pred, meas) in pairs.items()}
