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

"""Sliding-window metrics fed sample by sample or in chunks, for the live comparator node.

Exact quartiles and the normal-plot correlation need every sample of a window, so the
window keeps its samples and reports by calling :func:`pair_metrics` on them: the
numbers are the batch numbers on the same data, whatever the chunking.  The window is
the samples with t >= t_latest − W, in a fixed ring of ceil(W · max_rate_hz) + 1 samples
(24 bytes each).  Give the highest rate to expect, jitter included; samples that would
overflow the ring are lost from the window and counted in ``overrun`` (and the window's
``t0_s`` shows where it really starts).
"""
from __future__ import annotations

import math

import numpy as np

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.compare.errors import CompareError
from hvtir_vibration.compare.metrics import PairMetrics, pair_metrics
from hvtir_vibration.compare.series import checked_stamps, checked_values
from hvtir_vibration.errors import ConfigError

_Samples = tuple[FloatArray, FloatArray, FloatArray]  # stamp_s, pred, meas


class _Ring:
    """The most recent ``capacity`` samples, oldest first."""

    def __init__(self, capacity: int):
        self._data = np.empty((3, capacity))
        self._start = 0
        self._size = 0

    def _runs(self) -> tuple[FloatArray, FloatArray]:
        """The samples (3, ·) in order as the ring's two contiguous runs, without a copy."""
        capacity = self._data.shape[1]
        end = self._start + self._size
        return self._data[:, self._start:min(end, capacity)], self._data[:, :max(0, end - capacity)]

    def drop_before(self, t_min_s: float) -> None:
        # searched in place: gathering the ring in order first cost a push 12 001-sample copies
        first, second = self._runs()
        dropped = int(np.searchsorted(first[0], t_min_s, side="left"))
        if dropped == first.shape[1]:
            dropped += int(np.searchsorted(second[0], t_min_s, side="left"))
        self._start = (self._start + dropped) % self._data.shape[1]
        self._size -= dropped

    def extend(self, samples: FloatArray) -> int:
        """Append samples (3, k); returns how many samples were pushed out by the capacity."""
        capacity = self._data.shape[1]
        too_many: int = max(0, samples.shape[1] - capacity)
        samples = samples[:, too_many:]
        k = samples.shape[1]
        self._data[:, (self._start + self._size + np.arange(k)) % capacity] = samples
        overwritten: int = max(0, self._size + k - capacity)
        self._start = (self._start + overwritten) % capacity
        self._size += k - overwritten
        return too_many + overwritten

    def samples(self) -> _Samples:
        t, p, m = np.concatenate(self._runs(), axis=1)
        return t, p, m


class StreamingComparator:
    """Sliding-window :class:`PairMetrics` of one pred/meas pair.

    Feed aligned samples (prediction already on the measured times and lag-compensated)
    with :meth:`push`.  ``lag_s`` is only reported in the metrics.  Counters:
    ``skipped``, the pairs pushed with a non-finite pred or meas (kept, and left out of
    every metric); ``overrun``, the samples lost from the sliding window because they
    came faster than ``max_rate_hz``.
    """

    def __init__(
        self,
        sliding_window_s: float,
        max_rate_hz: float,
        *,
        lag_s: float = 0.0,
    ):
        if not (math.isfinite(sliding_window_s) and sliding_window_s > 0.0):
            raise ConfigError(f"sliding_window_s must be a positive time, got {sliding_window_s!r}")
        if not (math.isfinite(max_rate_hz) and max_rate_hz > 0.0):
            raise ConfigError(f"max_rate_hz must be a positive rate, got {max_rate_hz!r}")
        self.sliding_window_s = float(sliding_window_s)
        self.lag_s = float(lag_s)
        self._sliding = _Ring(math.ceil(self.sliding_window_s * max_rate_hz) + 1)
        self._last_stamp_s = -math.inf
        self.skipped = 0
        self.overrun = 0

    def push(self, stamp_s: FloatArray | float, pred: FloatArray | float, meas: FloatArray | float) -> None:
        """Add one sample (scalars) or a chunk (1-D arrays) with times after all earlier ones."""
        t = np.atleast_1d(np.asarray(stamp_s, dtype=float))
        if t.size == 0:
            return
        t = checked_stamps(t)
        if t[0] <= self._last_stamp_s:
            raise CompareError(f"stamp {t[0]!r} s does not follow the previous stamp {self._last_stamp_s!r} s")
        samples = np.vstack(
            (t, checked_values(np.atleast_1d(pred), t.size, "pred"),
             checked_values(np.atleast_1d(meas), t.size, "meas"))
        )
        t_min = t[-1] - self.sliding_window_s
        self._sliding.drop_before(t_min)
        self.overrun += self._sliding.extend(samples[:, t >= t_min])
        self.skipped += int(np.count_nonzero(~np.all(np.isfinite(samples[1:]), axis=0)))
        self._last_stamp_s = float(t[-1])

    def sliding_metrics(self) -> PairMetrics:
        """Metrics over the samples with t >= latest stamp − sliding_window_s."""
        t, p, m = self._sliding.samples()
        if t.size == 0:
            raise CompareError("the sliding window has no samples yet")
        return pair_metrics(p, m, t, lag_s=self.lag_s)
