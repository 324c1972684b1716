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

"""Error metrics between a predicted and a measured vibration window (MODEL.md §8).

All metrics are of the same unit as the inputs (m/s² for vibration) unless they are
ratios or correlations.  A ratio or correlation whose denominator is zero (a flat
prediction, a constant signal) is ``nan``: the window is still reported, and nan says
"undefined here" rather than a made-up 0 or inf.  ``to_dict`` writes nan as ``None`` so the
result is strict JSON.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from functools import lru_cache

import numpy as np
from scipy import stats

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.compare.errors import CompareError
from hvtir_vibration.compare.series import checked_stamps, checked_values

#: Fewest finite sample pairs a window needs: a normal probability plot fits a line.
MIN_SAMPLES = 3


@dataclass(frozen=True)
class PairMetrics:
    """Predicted (``*_pred``) against measured (``*_meas``) vibration over one window.

    - ``max_*``: the sample of largest magnitude, signed (first one on a tie).
    - ``max_ratio`` = (|max_meas| − |max_pred|) / |max_pred|; nan if max_pred == 0.
    - ``q1_*``, ``q3_*``: 25th / 75th percentiles, linear interpolation; ``iqr_*`` = q3 − q1.
    - ``iqr_ratio`` = (iqr_meas − iqr_pred) / iqr_pred; nan if iqr_pred == 0.
    - ``rmse`` = sqrt(mean((meas − pred)²)).
    - ``nrmse`` = rmse / (max(pred) − min(pred)): normalised by the prediction's
      peak-to-peak range, like the ratios by the prediction; nan for a flat prediction.
    - ``pearson_r``: correlation of pred and meas; nan if either is constant.
    - ``lag_s``: shift applied to the prediction before comparing; > 0 means the
      measurement lags the prediction (0 when no lag search was made).
    - ``qq_r_*``: correlation of each signal's normal probability plot (scipy's
      ``probplot`` r, 1 for exactly normal quantiles); nan for a constant signal.
    - ``n``: finite sample pairs used; ``skipped``: pairs left out because pred or meas
      was not finite; ``t0_s``, ``t1_s``: first and last time stamp of the window.
    """

    max_pred: float
    max_meas: float
    max_ratio: float
    q1_pred: float
    q3_pred: float
    iqr_pred: float
    q1_meas: float
    q3_meas: float
    iqr_meas: float
    iqr_ratio: float
    rmse: float
    nrmse: float
    pearson_r: float
    lag_s: float
    qq_r_pred: float
    qq_r_meas: float
    n: int
    skipped: int
    t0_s: float
    t1_s: float

    def to_dict(self) -> dict[str, float | int | None]:
        """Plain JSON-ready values; undefined (nan) metrics become ``None``."""
        return {k: (v if isinstance(v, int) else finite_or_none(v)) for k, v in asdict(self).items()}


def finite_or_none(value: float) -> float | None:
    """``value`` for a JSON report, None where it is undefined (nan) or infinite: strict JSON has neither."""
    return value if math.isfinite(value) else None


def signed_peak(x: FloatArray) -> float:
    """The sample of largest magnitude, with its sign."""
    return float(x[np.argmax(np.abs(x))])


def relative_change(reference: float, other: float) -> float:
    """(other − reference) / reference, nan when the reference is 0."""
    return (other - reference) / reference if reference != 0.0 else math.nan


def quartiles(x: FloatArray) -> tuple[float, float]:
    q1, q3 = np.quantile(x, [0.25, 0.75], method="linear")
    return float(q1), float(q3)


def _dot(a: FloatArray, b: FloatArray) -> float:
    # einsum, not BLAS: OpenBLAS splits a dot product of 10 000 samples over its threads,
    # which on a busy two-core robot computer stalled the live comparator for milliseconds
    return float(np.einsum("i,i->", a, b))


def pearson_r(a: FloatArray, b: FloatArray) -> float:
    """Pearson correlation; nan if either signal is constant."""
    da = a - a.mean()
    db = b - b.mean()
    scale = math.sqrt(_dot(da, da) * _dot(db, db))
    if scale == 0.0:
        return math.nan
    return min(1.0, max(-1.0, _dot(da, db) / scale))


@lru_cache(maxsize=8)
def _normal_order_medians(n: int) -> FloatArray:
    """The normal quantiles of Filliben's order statistic medians, as ``scipy.stats.probplot`` uses.

    Kept for a few sample counts: a live sliding window asks for nearly the same n every
    second, and the ``ppf`` of 10 000 points was most of probplot's millisecond.
    """
    medians = (np.arange(1, n + 1) - 0.3175) / (n + 0.365)
    medians[-1] = 0.5 ** (1.0 / n)
    medians[0] = 1.0 - medians[-1]
    quantiles: FloatArray = stats.norm.ppf(medians)
    quantiles.flags.writeable = False
    return quantiles


def normal_plot_r(x: FloatArray) -> float:
    """Correlation of the normal probability (Q-Q) plot of ``x``: ``scipy.stats.probplot(x, "norm")``'s r.

    nan if ``x`` is constant.
    """
    if np.ptp(x) == 0.0:
        return math.nan
    return pearson_r(_normal_order_medians(len(x)), np.sort(x))


def pair_metrics(pred: FloatArray, meas: FloatArray, stamp_s: FloatArray, *, lag_s: float = 0.0) -> PairMetrics:
    """Metrics of aligned ``pred`` and ``meas`` samples at ``stamp_s`` (s).

    Pairs where either value is not finite are skipped and counted in ``skipped``.
    Raises :class:`CompareError` for mismatched lengths, bad stamps, or fewer than
    ``MIN_SAMPLES`` finite pairs.
    """
    t = checked_stamps(stamp_s)
    p = checked_values(pred, t.size, "pred")
    m = checked_values(meas, t.size, "meas")
    finite = np.isfinite(p) & np.isfinite(m)
    n = int(np.count_nonzero(finite))
    if n < MIN_SAMPLES:
        raise CompareError(
            f"the window {t[0]!r}..{t[-1]!r} s has {n} finite sample pairs, at least {MIN_SAMPLES} are needed"
        )
    p, m = p[finite], m[finite]
    max_p, max_m = signed_peak(p), signed_peak(m)
    q1_p, q3_p = quartiles(p)
    q1_m, q3_m = quartiles(m)
    rmse = math.sqrt(float(np.mean((m - p) ** 2)))
    span_p = float(np.ptp(p))
    return PairMetrics(
        max_pred=max_p,
        max_meas=max_m,
        max_ratio=relative_change(abs(max_p), abs(max_m)),
        q1_pred=q1_p,
        q3_pred=q3_p,
        iqr_pred=q3_p - q1_p,
        q1_meas=q1_m,
        q3_meas=q3_m,
        iqr_meas=q3_m - q1_m,
        iqr_ratio=relative_change(q3_p - q1_p, q3_m - q1_m),
        rmse=rmse,
        nrmse=rmse / span_p if span_p > 0.0 else math.nan,
        pearson_r=pearson_r(p, m),
        lag_s=float(lag_s),
        qq_r_pred=normal_plot_r(p),
        qq_r_meas=normal_plot_r(m),
        n=n,
        skipped=t.size - n,
        t0_s=float(t[0]),
        t1_s=float(t[-1]),
    )


#: The interquartile range of a normal distribution, in standard deviations.
NORMAL_IQR_PER_SIGMA = 1.349


def below_noise(metrics: PairMetrics, noise_stddev_mps2: float) -> bool:
    """Whether the prediction's vibration is buried in the sensor noise: its IQR no more than that of
    the noise (1.349 sigma).  Its ratios then say nothing (:func:`without_ratios`), live or replayed."""
    return not metrics.iqr_pred > NORMAL_IQR_PER_SIGMA * noise_stddev_mps2


def without_ratios(metrics: PairMetrics) -> PairMetrics:
    """``metrics`` with the numbers relative to the prediction (ratios, nrmse, r) undefined (nan).

    For a window where the prediction is buried in the sensor noise: there a ratio compares
    noise with a near-zero denominator (it read 71 340 % live) and r correlates noise with
    noise, while peaks, quartiles and RMSE still say how much the sensor moved.
    """
    return replace(metrics, max_ratio=math.nan, iqr_ratio=math.nan, nrmse=math.nan, pearson_r=math.nan)
