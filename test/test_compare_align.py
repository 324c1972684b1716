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

"""Interpolation onto the measured times and the cross-correlation lag search."""
import math

import numpy as np
import pytest

from hvtir_vibration.compare import CompareError, best_lag, interpolate

RNG = np.random.default_rng(11)
FREQUENCIES_HZ = RNG.uniform(1.0, 150.0, size=40)
PHASES = RNG.uniform(0.0, 2.0 * np.pi, size=40)


def broadband(t):
    """Synthetic broadband vibration: 40 tones of random frequency and phase, 1..150 Hz."""
    return np.sin(2.0 * np.pi * FREQUENCIES_HZ[None, :] * np.asarray(t)[:, None] + PHASES).sum(axis=1)


def test_interpolate_is_linear_inside_and_nan_outside_the_prediction():
    t_pred = np.array([0.0, 1.0, 2.0])
    pred = np.array([0.0, 10.0, 30.0])
    out = interpolate(t_pred, pred, np.array([-0.5, 0.25, 1.5, 2.0, 2.5]))
    assert out[1:4] == pytest.approx([2.5, 20.0, 30.0])
    assert math.isnan(out[0]) and math.isnan(out[4])


def test_interpolate_draws_no_line_across_a_gap_in_the_prediction():
    """Live, a model that restarted skips a stretch: measured samples there were compared with a
    straight line between its edges (r 0.79 for 1.000 over a 1.5 s gap, each counted as paired)."""
    t_pred = np.concatenate([np.arange(0, 11) * 1e-3, 0.5 + np.arange(0, 11) * 1e-3])
    pred = np.sin(t_pred)
    out = interpolate(t_pred, pred, np.array([0.0055, 0.010, 0.2, 0.4999, 0.5, 0.5055]))
    assert out[0] == pytest.approx(np.interp(0.0055, t_pred, pred))
    assert out[1] == pytest.approx(np.sin(0.010))  # on the gap's edge: a sample of its own
    assert np.isnan(out[2:4]).all()
    assert out[4] == pytest.approx(np.sin(0.5)) and np.isfinite(out[5])
    # a gap's far edge that is the prediction's last sample is one too
    ends = interpolate(t_pred[:12], pred[:12], np.array([0.2, 0.5]))
    assert np.isnan(ends[0]) and ends[1] == pytest.approx(np.sin(0.5))


@pytest.mark.parametrize("shift_samples", [7, -12, 0])
def test_best_lag_finds_a_known_shift_with_sign(shift_samples):
    dt = 1e-3
    t = np.arange(2000) * dt
    true_lag = shift_samples * dt
    pred = broadband(t)
    meas = broadband(t - true_lag)  # measurement lags the prediction by true_lag
    estimate = best_lag(t, pred, meas, max_lag_s=0.05)
    assert estimate.lag_s == pytest.approx(true_lag, abs=1e-12)
    assert estimate.correlation == pytest.approx(1.0, abs=1e-9)


def test_best_lag_with_jittered_stamps_noise_and_a_gap():
    dt = 1e-3
    rng = np.random.default_rng(5)
    t = np.arange(3000) * dt + rng.uniform(-0.2, 0.2, 3000) * dt
    t = np.delete(t, np.arange(1500, 1504))  # four dropped messages
    pred = broadband(t)
    meas = 0.8 * broadband(t - 0.021) + 0.3 * rng.normal(size=t.size)
    estimate = best_lag(t, pred, meas, max_lag_s=0.04)
    assert estimate.lag_s == pytest.approx(0.021, abs=dt)
    assert 0.8 < estimate.correlation < 1.0


def test_best_lag_ignores_nan_samples():
    t = np.arange(1000) * 1e-3
    meas = broadband(t - 0.005)
    meas[100:110] = np.nan
    assert best_lag(t, broadband(t), meas, max_lag_s=0.02).lag_s == pytest.approx(0.005, abs=1e-12)


def test_best_lag_refuses_a_search_wider_than_half_the_record():
    t = np.arange(100) * 1e-3
    with pytest.raises(CompareError, match="more than half"):
        best_lag(t, broadband(t), broadband(t), max_lag_s=0.06)
