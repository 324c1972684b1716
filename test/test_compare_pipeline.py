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

"""Comparing named pairs end to end: interpolation, lag compensation, low-pass, window."""
import math

import numpy as np
import pytest

from hvtir_vibration.compare import CompareError, Comparator, Series
from hvtir_vibration.errors import ConfigError


def landing_vibration(t):
    """Synthetic landing-like vibration: a decaying 12 Hz and 31 Hz ring after t = 1 s."""
    s = np.clip(t - 1.0, 0.0, None)
    decaying = 15.98 * np.exp(-2.0 * s) * np.sin(2 * np.pi * 12.0 * s)
    return np.where(t > 1.0, decaying + 3.0 * np.sin(2 * np.pi * 31.0 * s), 0.0)


def pair(lag_s, gain=1.0):
    t_pred = np.arange(0.0, 4.0, 1.0 / 2000.0)  # model at 2 kHz
    t_meas = np.arange(0.0, 4.0, 1.0 / 1000.0) + 0.00037  # sensor at 1 kHz, offset stamps
    return Series(t_pred, landing_vibration(t_pred)), Series(t_meas, gain * landing_vibration(t_meas - lag_s))


def test_named_pairs_with_a_known_lag_and_gain():
    pairs = {"gripper_e": pair(0.012, gain=1.1), "line_e": pair(-0.004)}
    results = Comparator(window_s=(0.9, 3.0), max_lag_s=0.05).compare(pairs)
    assert set(results) == {"gripper_e", "line_e"}
    gripper, line = results["gripper_e"], results["line_e"]
    assert gripper.lag_s == pytest.approx(0.012, abs=1e-9) and line.lag_s == pytest.approx(-0.004, abs=1e-9)
    assert gripper.max_ratio == pytest.approx(0.1, abs=1e-3)
    assert gripper.iqr_ratio == pytest.approx(0.1, abs=1e-3)
    assert gripper.pearson_r == pytest.approx(1.0, abs=1e-5)
    assert line.rmse < 1e-2 * line.iqr_meas
    assert gripper.t0_s >= 0.9 and gripper.t1_s <= 3.0 and gripper.skipped == 0


def test_without_lag_search_the_lag_shows_as_a_worse_match():
    pred, meas = pair(0.012)
    as_stamped = Comparator(window_s=(0.9, 3.0)).compare_pair(pred, meas)
    compensated = Comparator(window_s=(0.9, 3.0), max_lag_s=0.05).compare_pair(pred, meas)
    assert as_stamped.lag_s == 0.0 and compensated.rmse < 0.05 * as_stamped.rmse


def test_the_same_low_pass_on_both_sides_keeps_identical_signals_identical():
    pred, meas = pair(0.0)
    metrics = Comparator(lowpass_hz=20.0).compare_pair(pred, meas)
    assert metrics.rmse < 1e-3
    assert metrics.max_meas == pytest.approx(metrics.max_pred, rel=1e-3)
    unfiltered = Comparator().compare_pair(pred, meas)
    assert abs(metrics.max_meas) < abs(unfiltered.max_meas)  # the 31 Hz part is attenuated


def test_measured_times_beyond_the_prediction_are_skipped_and_counted():
    pred, meas = pair(0.0)
    short = Series(pred.stamp_s[pred.stamp_s <= 3.0], pred.values[pred.stamp_s <= 3.0])
    metrics = Comparator().compare_pair(short, meas)
    assert metrics.skipped == int(np.count_nonzero(meas.stamp_s > 3.0))


def test_align_exposes_the_compared_signals():
    pred, meas = pair(0.01)
    aligned = Comparator(max_lag_s=0.02).align(pred, meas)
    assert aligned.stamp_s is meas.stamp_s and aligned.lag_s == pytest.approx(0.01, abs=1e-9)
    assert aligned.lag_correlation == pytest.approx(1.0, abs=1e-5)
    assert math.isnan(Comparator().align(pred, meas).lag_correlation)


def test_bad_settings_and_empty_windows_raise():
    with pytest.raises(ConfigError, match="window_s"):
        Comparator(window_s=(2.0, 1.0))
    with pytest.raises(ConfigError, match="max_lag_s"):
        Comparator(max_lag_s=-0.1)
    with pytest.raises(CompareError, match="no samples in the window"):
        Comparator(window_s=(10.0, 11.0)).compare_pair(*pair(0.0))
    with pytest.raises(CompareError, match="strictly increasing"):
        Series(np.array([0.0, 0.0]), np.array([1.0, 2.0]))
