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

"""Measured specific force -> vertical vibration: mounting, gravity, still bias, low-pass."""
import math

import numpy as np
import pytest

from hvtir_vibration.compare import CompareError, MeasuredVibration, StillBias, low_pass, predicted_vibration
from hvtir_vibration.mounting import Mounting

G = 9.81


def test_sensor_with_minus_x_up_sees_minus_ax_as_vertical():
    # at rest the upward specific force +g reads a_x = -g; accelerating up at 2 m/s² reads -(g+2)
    accel = np.array([[-G, 0.3, -0.2], [-(G + 2.0), 0.0, 0.0], [-(G - 1.5), 5.0, 5.0]])
    vibration = MeasuredVibration(Mounting.up_axis("-x"))(np.arange(3) * 0.01, accel)
    assert vibration == pytest.approx([0.0, 2.0, -1.5], abs=1e-12)


def test_tilted_mounting_projects_on_the_world_vertical():
    angle = math.radians(30.0)
    c, s = math.cos(angle), math.sin(angle)
    world_from_sensor = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    world_specific_force = np.array([[0.4, -0.1, G + 3.0], [0.0, 0.0, G]])
    sensor = world_specific_force @ world_from_sensor  # rows: R^T f
    vibration = MeasuredVibration(Mounting(world_from_sensor))(np.array([0.0, 0.001]), sensor)
    assert vibration == pytest.approx([3.0, 0.0], abs=1e-12)
    assert sensor[1, 2] == pytest.approx(G * c)  # the z axis alone would read less than g


def test_bias_over_the_still_interval_is_removed():
    t = np.arange(0.0, 2.0, 0.001)
    true = np.where(t > 1.0, np.sin(2 * np.pi * 7.0 * t), 0.0)
    accel = np.zeros((t.size, 3))
    accel[:, 2] = G + 0.37 + true  # a 0.37 m/s² offset on z
    accel[500, 2] = np.nan  # a bad sample inside the still interval must not spoil the bias
    meas = MeasuredVibration(Mounting.up_axis("+z"), still_interval_s=(0.1, 0.9))
    assert meas.bias_mps2(t, accel) == pytest.approx(0.37, abs=1e-12)
    vibration = meas(t, accel)
    assert np.delete(vibration, 500) == pytest.approx(np.delete(true, 500), abs=1e-12)
    assert math.isnan(vibration[500])


def test_streaming_still_bias_matches_the_batch_bias():
    rng = np.random.default_rng(4)
    t = np.arange(0.0, 1.5, 0.001)
    v = 0.2 + 0.05 * rng.normal(size=t.size)
    estimator = StillBias((0.2, 1.0))
    for chunk in np.array_split(np.arange(t.size), 37):
        assert not estimator.ready or t[chunk[0]] > 1.0
        estimator.push(t[chunk], v[chunk])
    window = (t >= 0.2) & (t <= 1.0)
    assert estimator.bias_mps2 == pytest.approx(v[window].mean(), abs=1e-12)


def test_still_bias_is_refused_before_the_interval_ends():
    estimator = StillBias((0.0, 1.0))
    estimator.push(0.5, 0.1)
    with pytest.raises(CompareError, match="has not ended"):
        estimator.bias_mps2


def test_still_interval_outside_the_data_raises():
    meas = MeasuredVibration(Mounting.up_axis("+z"), still_interval_s=(5.0, 6.0))
    with pytest.raises(CompareError, match="holds no finite samples"):
        meas(np.array([0.0, 1.0]), np.array([[0.0, 0.0, G], [0.0, 0.0, G]]))


def test_mismatched_accel_shape_raises():
    meas = MeasuredVibration(Mounting.up_axis("+z"))
    with pytest.raises(CompareError, match=r"shape \(K, 3\)"):
        meas(np.array([0.0, 1.0]), np.zeros((2, 2)))
    with pytest.raises(CompareError, match="3 samples but stamp_s has 2"):
        meas(np.array([0.0, 1.0]), np.zeros((3, 3)))


def test_predicted_specific_force_at_rest_is_zero_vibration():
    assert predicted_vibration(np.array([G, G + 1.0])) == pytest.approx([0.0, 1.0])


def test_low_pass_passes_dc_attenuates_a_high_tone_and_steps_over_nan():
    t = np.arange(0.0, 1.0, 0.001)
    dc = low_pass(t, np.full(t.size, 2.5), 20.0)
    assert dc == pytest.approx(2.5, abs=1e-12)
    tone = low_pass(t, np.sin(2 * np.pi * 200.0 * t), 20.0)
    assert np.max(np.abs(tone[500:])) < 0.02  # 2nd order: (20/200)² = 0.01 well above cut-off
    x = np.sin(2 * np.pi * 5.0 * t)
    x[300] = np.nan
    filtered = low_pass(t, x, 20.0)
    assert math.isnan(filtered[300])
    assert np.delete(filtered, 300) == pytest.approx(low_pass(np.delete(t, 300), np.delete(x, 300), 20.0), abs=1e-12)
