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

"""Sensor samples on the model's grid: a chip's clock is not the grid, and samples go missing.

A value interpolated between two samples, at a weight w from the first, mixes their noise:
of a sample's own new noise it keeps (1 - w)² + w², ½ midway.  That new noise is almost all
of the observer's innovation (1σ 0.002 m/s² of the reading's 0.033 on the lab config: the
rest the filter predicts), so its NIS read that share of its true value: 0.51 for readings a
half step off the grid on a landing drawn from its own model, against 1.01 on it, and
0.50-0.87 at the gripper live.  :func:`as_interpolated` puts the share into the NIS and the
innovation's 1σ; the filter still weighs the smoothed value as a sample.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from hvtir_vibration.arrays import FloatArray, IntArray
from hvtir_vibration.observe.kalman import ObserverSamples

#: A grid time with no sample this close on both sides (s) is a missing sample: at 1 kHz,
#: one sample lost leaves a 2 ms gap.
MAX_GAP_S = 0.0015


@dataclass(frozen=True)
class GridReadings:
    """A sensor's values at grid times (K,), NaN where no sample is near, and of each the share
    of a sample's own noise it keeps, (1 - w)² + w² for the interpolation weight w (1: a sample)."""

    values: FloatArray
    noise_share: FloatArray


def side_by_side(readings: Sequence[GridReadings], count: int) -> GridReadings:
    """Each sensor's readings at the same ``count`` grid times as columns: values and shares (count, q)."""
    shape = (count, len(readings))
    return GridReadings(np.column_stack([r.values for r in readings]).reshape(shape),
                        np.column_stack([r.noise_share for r in readings]).reshape(shape))


def as_interpolated(estimates: ObserverSamples, noise_share: FloatArray) -> ObserverSamples:
    """``estimates`` with each innovation's predicted variance scaled by the ``noise_share`` (K, q) of its
    reading (module doc): the NIS divided by it, the innovation's 1σ times its root."""
    share = np.asarray(noise_share, dtype=float).reshape(estimates.nis.shape)
    return replace(estimates, nis=estimates.nis / share,
                   innovation_sigma_mps2=estimates.innovation_sigma_mps2 * np.sqrt(share))


class SampleBuffer:
    """One sensor's recent vertical specific force (m/s²) by stamp, sorted, for interpolation."""

    def __init__(self) -> None:
        self.stamps = np.zeros(0, dtype=np.int64)
        self.values = np.zeros(0)

    def add(self, stamps_ns: IntArray, values: FloatArray) -> None:
        stamps = np.concatenate([self.stamps, np.asarray(stamps_ns, dtype=np.int64)])
        values = np.concatenate([self.values, np.asarray(values, dtype=float)])
        order = np.argsort(stamps, kind="stable")
        self.stamps, self.values = stamps[order], values[order]

    @property
    def oldest_ns(self) -> int | None:
        """Stamp (ns) of the earliest sample kept, None before the first."""
        return int(self.stamps[0]) if self.stamps.size else None

    @property
    def newest_ns(self) -> int | None:
        """Stamp (ns) of the latest sample, None before the first."""
        return int(self.stamps[-1]) if self.stamps.size else None

    def on_grid(self, grid_ns: IntArray, max_gap_ns: int) -> GridReadings:
        """Values at ``grid_ns``, linear between the samples around each; NaN where none is near."""
        if self.stamps.size == 0:
            return GridReadings(np.full(grid_ns.shape, np.nan), np.ones(grid_ns.shape))
        # searchsorted gives 0..size: the neighbours' indices, clamped (np.clip took 16 µs against
        # 4.7 on 40 grid times, on 2026-12-18's VM)
        # the sample at or before each grid time, and the one after: a sample on the grid is that
        # reading whatever its neighbours (taken as the one after, it needed the one before it near)
        after = np.searchsorted(self.stamps, grid_ns, side="right")
        before = np.maximum(after - 1, 0)
        after = np.minimum(after, self.stamps.size - 1)
        t0, t1 = self.stamps[before], self.stamps[after]
        near = (t0 == grid_ns) | ((grid_ns - t0 <= max_gap_ns) & (t1 - grid_ns <= max_gap_ns)
                                  & (t0 <= grid_ns) & (grid_ns <= t1))
        span = np.maximum(t1 - t0, 1)
        weight = np.where(t1 > t0, (grid_ns - t0) / span, 0.0)
        values = self.values[before] + weight * (self.values[after] - self.values[before])
        return GridReadings(np.where(near, values, np.nan), (1.0 - weight) ** 2 + weight ** 2)

    def forget_after(self, stamp_ns: int) -> int:
        """Drop the samples stamped after ``stamp_ns``; how many."""
        keep = int(np.searchsorted(self.stamps, stamp_ns, side="right"))
        dropped = self.stamps.size - keep
        self.stamps, self.values = self.stamps[:keep], self.values[:keep]
        return dropped

    def forget_before(self, stamp_ns: int) -> None:
        """Drop samples no later grid time can need (the last one before ``stamp_ns`` stays)."""
        keep = max(int(np.searchsorted(self.stamps, stamp_ns, side="left")) - 1, 0)
        self.stamps, self.values = self.stamps[keep:], self.values[keep:]
