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

"""The normalised innovation squared: a live test of whether the model still explains a sensor."""
from __future__ import annotations

import functools
import math

import numpy as np
from scipy.stats import chi2

from hvtir_vibration.arrays import FloatArray


def squared_neighbour_correlation(noise_share: FloatArray) -> FloatArray:
    """Of each reading interpolated onto the grid (``observe.grid``), the squared correlation of its
    innovation with the next one's: both mix the same sample's noise, at a weight w from it
    w(1 - w) / ((1 - w)² + w²) = (1 - share) / (2 share), ½ midway; squared, that of their NIS."""
    share = np.asarray(noise_share, dtype=float)
    correlation: FloatArray = (1.0 - share) / (2.0 * share)
    return correlation ** 2


def nis_band(samples: int, neighbour_correlation_sq: float = 0.0) -> tuple[float, float]:
    """The 95 % band of the mean of ``samples`` one-degree-of-freedom NIS values of a consistent filter.

    Values correlated with their neighbours (squared correlation ``neighbour_correlation_sq``, as
    interpolated readings are) vary their mean as 1 + 2 of it times as much: the band is that
    of fewer, independent ones.  Taken as independent, readings half a step off the grid left
    15 % of one-second means of a landing drawn from the observer's own model outside the 95 %
    band, against 5 % on the grid (a review's script, 2026-12-25).
    """
    return _band(max(int(samples), 1), round(float(neighbour_correlation_sq), 3))


@functools.lru_cache(maxsize=1024)
def _band(samples: int, neighbour_correlation_sq: float) -> tuple[float, float]:
    # cached: a window's count is its size once full, and scipy's chi2.ppf costs ~0.13 ms a call,
    # which observer_node's diagnostics paid twelve times a period on the executor's thread
    n = samples / (1.0 + 2.0 * neighbour_correlation_sq)
    return float(chi2.ppf(0.025, n) / n), float(chi2.ppf(0.975, n) / n)


def nis_verdict(mean: float, band: tuple[float, float]) -> str:
    """What a NIS mean says against its band, in words."""
    low, high = band
    if not math.isfinite(mean):
        return "no innovation in the window: no reading fell on the model's grid"
    if mean > high:
        return "above its band: the model no longer explains this sensor"
    if mean < low:
        return "below its band: the filter expects more disturbance than there is"
    return "in band"


class NisWindow:
    """One sensor's normalised innovation squared over the last ``window_s``, with its 95 % band.

    For a filter whose model explains the measurement, each NIS is chi-square with one
    degree of freedom, so the mean of n of them lies in chi2(n)'s 2.5–97.5 % quantiles over
    n nineteen times in twenty (innovations of a consistent filter are white).  Above the
    band the model no longer explains the measurement; below it, the filter expects more
    disturbance than there is.
    """

    def __init__(self, window_s: float, dt_s: float):
        self.size = max(int(round(window_s / dt_s)), 1)
        self._values = np.zeros(0)
        self._correlation_sq = np.zeros(0)  # each value's with the next (squared_neighbour_correlation)

    def add(self, nis: FloatArray, noise_share: FloatArray | None = None) -> None:
        """NIS values, and of each reading the share of a sample's noise it keeps (None: every one a sample)."""
        values = np.asarray(nis, dtype=float)
        kept = np.isfinite(values)
        correlation_sq = (np.zeros(values.shape) if noise_share is None
                          else squared_neighbour_correlation(noise_share))
        self._values = np.concatenate([self._values, values[kept]])[-self.size:]
        self._correlation_sq = np.concatenate([self._correlation_sq, correlation_sq[kept]])[-self.size:]

    @property
    def count(self) -> int:
        return int(self._values.size)

    def mean(self) -> float:
        return float(self._values.mean()) if self._values.size else float("nan")

    def band(self) -> tuple[float, float]:
        correlation_sq = float(self._correlation_sq.mean()) if self._correlation_sq.size else 0.0
        return nis_band(self.count, correlation_sq)

    def in_band(self) -> bool | None:
        """None until the window is full."""
        if self.count < self.size:
            return None
        low, high = self.band()
        return low <= self.mean() <= high
