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

"""Metrics of MODEL.md §8 on constructed windows whose answers are known by hand."""
import json
import math

import numpy as np
import pytest
from scipy.special import ndtri

from hvtir_vibration.compare import CompareError, pair_metrics
from hvtir_vibration.compare.metrics import normal_plot_r


def stamps(n, dt=1e-3):
    return np.arange(n) * dt


def metrics(pred, meas, **kwargs):
    pred, meas = np.asarray(pred, dtype=float), np.asarray(meas, dtype=float)
    return pair_metrics(pred, meas, stamps(pred.size), **kwargs)


def test_paper_max_ratio_from_signed_peaks():
    pred = [1.0, -15.98, 3.0, 15.0, 0.0]
    meas = [0.5, 2.0, 18.16, -17.0, 1.0]
    m = metrics(pred, meas)
    assert m.max_pred == -15.98
    assert m.max_meas == 18.16
    assert m.max_ratio == pytest.approx((18.16 - 15.98) / 15.98, rel=1e-12)
    assert m.max_ratio == pytest.approx(0.1364, abs=5e-5)


def test_paper_iqr_ratio():
    # quartiles of 0, 1/4, ..., 1 are 1/4 and 3/4, so IQR = half the scale
    base = np.linspace(0.0, 1.0, 5)
    m = metrics(6.46 * base, 7.64 * base)
    assert m.iqr_pred == pytest.approx(3.23, rel=1e-12)
    assert m.iqr_meas == pytest.approx(3.82, rel=1e-12)
    assert m.iqr_ratio == pytest.approx(0.59 / 3.23, rel=1e-12)
    assert m.iqr_ratio == pytest.approx(0.18266, abs=1e-5)


def test_quartiles_of_a_small_list_by_linear_interpolation():
    # sorted 1 2 3 5 7 10: Q1 at rank 1.25 -> 2.25, Q3 at rank 3.75 -> 5 + 0.75 * 2 = 6.5
    values = [7.0, 1.0, 3.0, 10.0, 5.0, 2.0]
    m = metrics(values, values)
    assert (m.q1_pred, m.q3_pred, m.iqr_pred) == pytest.approx((2.25, 6.5, 4.25), rel=1e-12)
    assert (m.q1_meas, m.q3_meas) == (m.q1_pred, m.q3_pred)
    assert m.iqr_ratio == 0.0


def test_rmse_and_range_normalised_rmse():
    pred = np.array([-1.0, 0.0, 1.0, 0.0, -1.0, 0.0])
    meas = pred + 0.3 * np.array([1, -1, 1, -1, 1, -1])
    m = metrics(pred, meas)
    assert m.rmse == pytest.approx(0.3, rel=1e-12)
    assert m.nrmse == pytest.approx(0.3 / 2.0, rel=1e-12)  # range of pred is 2


def test_pearson_r_of_affine_and_negated_copies():
    rng = np.random.default_rng(1)
    pred = rng.normal(size=200)
    assert metrics(pred, 3.0 * pred + 2.0).pearson_r == pytest.approx(1.0, abs=1e-12)
    assert metrics(pred, -pred).pearson_r == pytest.approx(-1.0, abs=1e-12)
    assert abs(metrics(pred, rng.normal(size=200)).pearson_r) < 0.2


def filliben_normal_quantiles(n):
    """Normal quantiles of Filliben's order-statistic medians, built by hand."""
    medians = (np.arange(1, n + 1) - 0.3175) / (n + 0.365)
    medians[-1] = 0.5 ** (1.0 / n)
    medians[0] = 1.0 - medians[-1]
    return ndtri(medians)


def test_normal_plot_r_is_one_for_exact_normal_quantiles_and_lower_for_skewed_data():
    normal = filliben_normal_quantiles(101)
    skewed = np.exp(2.0 * normal)
    rng = np.random.default_rng(2)
    m = metrics(rng.permutation(4.0 * normal - 1.0), skewed)
    assert m.qq_r_pred == pytest.approx(1.0, abs=1e-12)
    assert m.qq_r_meas < 0.8


def test_nan_samples_are_skipped_and_counted():
    rng = np.random.default_rng(3)
    pred, meas = rng.normal(size=50), rng.normal(size=50)
    t = stamps(50)
    bad_pred, bad_meas = pred.copy(), meas.copy()
    bad_pred[[3, 10]] = np.nan
    bad_meas[[10, 20]] = np.inf
    keep = np.ones(50, dtype=bool)
    keep[[3, 10, 20]] = False
    with_nan = pair_metrics(bad_pred, bad_meas, t)
    clean = pair_metrics(pred[keep], meas[keep], t[keep])
    assert with_nan.skipped == 3 and with_nan.n == 47
    assert with_nan.rmse == clean.rmse and with_nan.iqr_meas == clean.iqr_meas
    assert with_nan.qq_r_pred == clean.qq_r_pred and with_nan.pearson_r == clean.pearson_r
    assert (with_nan.t0_s, with_nan.t1_s) == (t[0], t[-1])


def test_undefined_ratios_are_nan_and_none_in_json():
    m = metrics([0.0, 0.0, 0.0, 0.0], [1.0, -2.0, 0.5, 0.0])
    assert math.isnan(m.max_ratio) and math.isnan(m.iqr_ratio) and math.isnan(m.nrmse)
    assert math.isnan(m.pearson_r) and math.isnan(m.qq_r_pred)
    d = json.loads(json.dumps(m.to_dict(), allow_nan=False))
    assert d["max_ratio"] is None and d["max_meas"] == -2.0 and d["n"] == 4


def test_lag_is_reported():
    assert metrics([1.0, 2.0, 3.0], [1.0, 2.0, 4.0], lag_s=0.004).lag_s == 0.004


@pytest.mark.parametrize(
    ("pred", "meas", "t", "message"),
    [
        ([1.0, 2.0, 3.0], [1.0, 2.0], stamps(3), "meas must have one value per time stamp"),
        ([1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [0.0, 0.1, 0.1], "strictly increasing"),
        ([1.0, np.nan, 3.0], [1.0, 2.0, 3.0], stamps(3), "2 finite sample pairs"),
        ([], [], [], "non-empty"),
    ],
)
def test_bad_windows_raise_with_a_clear_message(pred, meas, t, message):
    with pytest.raises(CompareError, match=message):
        pair_metrics(np.asarray(pred), np.asarray(meas), np.asarray(t))


@pytest.mark.parametrize("n", [3, 10, 1001])
def test_normal_plot_r_is_scipys_probplot_r(n):
    from scipy import stats

    x = np.random.default_rng(n).gamma(2.0, size=n)
    assert normal_plot_r(x) == pytest.approx(stats.probplot(x, dist="norm")[1][2], abs=1e-12)
