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

"""Putting the prediction on the measurement's time base, and finding the lag between them.

Sign convention, used everywhere in ``compare``: a lag L > 0 means the measurement lags
the prediction, meas(t) ≈ pred(t − L).  Compensating it evaluates the prediction at
t − L, i.e. ``interpolate(t_pred + L, pred, t_meas)``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hvtir_vibration.arrays import FloatArray, IntArray
from hvtir_vibration.compare.errors import CompareError
from hvtir_vibration.compare.metrics import pearson_r
from hvtir_vibration.compare.series import checked_stamps, checked_values, sample_spacing_s
from hvtir_vibration.errors import ConfigError


#: A step between prediction samples longer than this many of its usual (median) steps is a gap.
GAP_STEPS = 2.5


def interpolate(t_pred_s: FloatArray, pred: FloatArray, t_meas_s: FloatArray) -> FloatArray:
    """The prediction linearly interpolated at the measured times ``t_meas_s``.

    Measured times outside the prediction's span, or inside a gap of it (a step GAP_STEPS times
    its usual one: live, a model that restarted or a stream that stalled), get nan: no
    extrapolation, and no straight line drawn across a gap (1.5 s of it gave r 0.79 for 1.000,
    every sample counted as paired), so the metrics skip and count them instead of comparing
    against an invented value.
    """
    t_p = checked_stamps(t_pred_s, "t_pred_s")
    p = checked_values(pred, t_p.size, "pred")
    t_m = checked_stamps(t_meas_s, "t_meas_s")
    values: FloatArray = np.interp(t_m, t_p, p, left=math.nan, right=math.nan)
    if t_p.size > 2:
        steps = np.diff(t_p)
        after = np.clip(np.searchsorted(t_p, t_m, side="right"), 1, t_p.size - 1)
        on_sample = (t_m == t_p[after - 1]) | (t_m == t_p[after])  # a gap's edge is a sample of its own
        across = (steps[after - 1] > GAP_STEPS * np.median(steps)) & ~on_sample
        values[across] = math.nan
    return values


@dataclass(frozen=True)
class LagEstimate:
    """Best lag ``lag_s`` (> 0: measurement lags prediction) and its normalised correlation."""

    lag_s: float
    correlation: float


def _lags_nearest_first(max_lag: int) -> IntArray:
    """0, 1, −1, 2, −2, …: the argmax then prefers the smallest lag on a tie."""
    k = np.arange(1, max_lag + 1)
    return np.concatenate(([0], np.column_stack((k, -k)).ravel()))


def _overlap_r(pred: FloatArray, meas: FloatArray, lag: int) -> float:
    """Pearson r of pred[i] against meas[i + lag] over their finite overlap."""
    n = pred.size
    a = pred[: n - lag] if lag >= 0 else pred[-lag:]
    b = meas[lag:] if lag >= 0 else meas[: n + lag]
    finite = np.isfinite(a) & np.isfinite(b)
    if np.count_nonzero(finite) < 3:
        return math.nan
    return pearson_r(a[finite], b[finite])


def best_lag(stamp_s: FloatArray, pred: FloatArray, meas: FloatArray, max_lag_s: float) -> LagEstimate:
    """The lag within ±``max_lag_s`` (s) that maximises the normalised cross-correlation.

    ``pred`` and ``meas`` are aligned at ``stamp_s`` (see :func:`interpolate`).  Both are
    first resampled on a uniform grid at the median sample spacing, so that a lag of k
    samples is k spacings even with jittery stamps or a dropped message; the lag is found
    to that spacing.  Each candidate lag is scored by the Pearson r of the overlapping
    parts (exact normalisation per lag, so shorter overlaps are not favoured).
    """
    t = checked_stamps(stamp_s)
    p = checked_values(pred, t.size, "pred")
    m = checked_values(meas, t.size, "meas")
    if not (math.isfinite(max_lag_s) and max_lag_s >= 0.0):
        raise ConfigError(f"max_lag_s must be a finite time >= 0 s, got {max_lag_s!r}")
    dt = sample_spacing_s(t)
    grid = t[0] + dt * np.arange(int(round((t[-1] - t[0]) / dt)) + 1)
    p = np.interp(grid, t, p)
    m = np.interp(grid, t, m)
    max_lag = int(math.floor(max_lag_s / dt + 1e-9))
    if max_lag > grid.size // 2:
        raise CompareError(
            f"max_lag_s {max_lag_s} s is more than half the {grid[-1] - grid[0]:.6g} s being aligned; "
            "the overlap at the largest lags would be too short to trust"
        )
    lags = _lags_nearest_first(max_lag)
    r = np.array([_overlap_r(p, m, int(k)) for k in lags])
    if np.all(np.isnan(r)):
        raise CompareError("no lag gives a defined correlation (a constant or all-nan signal)")
    best = int(np.nanargmax(r))
    return LagEstimate(lag_s=float(lags[best]) * dt, correlation=float(r[best]))
