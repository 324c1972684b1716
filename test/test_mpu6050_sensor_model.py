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

"""The datasheet model: noise density, bias, sensitivity, DLPF, quantisation, saturation."""

import math

import numpy as np
import pytest
from scipy import signal

from hvtir_vibration.mpu6050 import (
    ChipSettings,
    Mpu6050ConfigError,
    SensorModel,
    SignalChain,
    simulate_readings,
)
from hvtir_vibration.mpu6050.sensor_model import ACCEL_ZERO_G_TOLERANCE_MPS2, GYRO_ZERO_RATE_TOLERANCE_RADS

G = 9.80665
RATE_HZ = 1000.0


def still(count):
    return np.tile([0.0, 0.0, G], (count, 1)), np.zeros((count, 3))


def test_noise_density_matches_the_datasheet_inside_the_passband():
    readings = simulate_readings(*still(120_000), rng=1, settings=ChipSettings(accel_range_g=2, dlpf_cfg=3))
    frequency, accel_psd = signal.welch(readings.accel_mps2[:, 0], fs=RATE_HZ, nperseg=4096)
    _, gyro_psd = signal.welch(readings.gyro_rads[:, 1], fs=RATE_HZ, nperseg=4096)
    band = (frequency > 2.0) & (frequency < 20.0)  # well inside the 44 Hz DLPF
    accel_density = math.sqrt(np.mean(accel_psd[band]))
    gyro_density = math.sqrt(np.mean(gyro_psd[band]))
    assert accel_density == pytest.approx(400e-6 * G, rel=0.08)  # 400 µg/√Hz
    assert gyro_density == pytest.approx(math.radians(0.005), rel=0.08)  # 0.005 °/s/√Hz


def test_bias_and_sensitivity_error_shift_and_scale_the_truth():
    model = SensorModel(
        accel_noise_density_g_rthz=0.0,
        gyro_noise_density_dps_rthz=0.0,
        accel_bias_mps2=[0.2, -0.1, 0.3],
        gyro_bias_rads=[0.01, 0.0, -0.02],
        accel_scale_error=[0.0, 0.0, 0.02],
        gyro_scale_error=[0.03, 0.0, 0.0],
    )
    force, rate = np.tile([1.0, 2.0, G], (200, 1)), np.tile([0.5, 0.0, 0.1], (200, 1))
    readings = simulate_readings(force, rate, rng=0, model=model)
    np.testing.assert_allclose(readings.accel_mps2[-1], [1.2, 1.9, G * 1.02 + 0.3], atol=6e-4)
    np.testing.assert_allclose(readings.gyro_rads[-1], [0.5 * 1.03 + 0.01, 0.0, 0.08], atol=1.4e-4)


@pytest.mark.parametrize(("dlpf_cfg", "bandwidth_hz"), [(1, 184.0), (3, 44.0), (5, 10.0)])
def test_the_dlpf_attenuates_like_a_second_order_low_pass(dlpf_cfg, bandwidth_hz):
    t = np.arange(4000) / RATE_HZ
    frequency_hz = bandwidth_hz
    force = np.column_stack([5.0 * np.sin(2 * np.pi * frequency_hz * t), 0 * t, 0 * t])
    model = SensorModel(accel_noise_density_g_rthz=0.0, gyro_noise_density_dps_rthz=0.0)
    readings = simulate_readings(
        force, np.zeros_like(force), rng=0, model=model, settings=ChipSettings(dlpf_cfg=dlpf_cfg)
    )
    amplitude = np.std(readings.accel_mps2[2000:, 0]) * math.sqrt(2)
    assert amplitude / 5.0 == pytest.approx(1 / math.sqrt(2), rel=0.03)  # -3 dB at the bandwidth
    assert np.max(np.abs(readings.accel_mps2[2000:, 0])) < 5.0 / math.sqrt(2) * 1.05


def test_quantisation_to_one_lsb_and_saturation_at_the_range():
    lsb = G / 16384
    force = np.array([[1.4 * lsb, -2.6 * lsb, 2.5 * G], [0.0, -3.0 * G, 0.0]])
    readings = simulate_readings(force, np.zeros_like(force), rng=0, model=SensorModel.ideal())
    np.testing.assert_array_equal(readings.accel_counts, [[1, -3, 32767], [0, -32768, 0]])
    assert readings.accel_counts.dtype == np.int16


def test_same_seed_same_bits_whether_fed_whole_or_in_chunks():
    t = np.arange(3000) / RATE_HZ
    force = np.column_stack([np.sin(2 * np.pi * 30 * t), 0 * t, G + 0 * t])
    rate = np.column_stack([0 * t, 0.2 * np.cos(2 * np.pi * 25 * t), 0 * t])
    model = SensorModel.typical(np.random.default_rng(4))
    whole = simulate_readings(force, rate, rng=np.random.default_rng(9), model=model)
    again = simulate_readings(force, rate, rng=9, model=model)
    chain = SignalChain(model, ChipSettings(), RATE_HZ, np.random.default_rng(9))
    pieces = [chain.counts(force[a:b], rate[a:b]) for a, b in [(0, 1), (1, 700), (700, 2999), (2999, 3000)]]
    np.testing.assert_array_equal(whole.accel_counts, again.accel_counts)
    np.testing.assert_array_equal(whole.accel_counts, np.concatenate([p[0] for p in pieces]))
    np.testing.assert_array_equal(whole.gyro_counts, np.concatenate([p[1] for p in pieces]))
    other = simulate_readings(force, rate, rng=10, model=model)
    assert not np.array_equal(whole.accel_counts, other.accel_counts)


def test_typical_chips_stay_within_the_datasheet_tolerances():
    rng = np.random.default_rng(0)
    for _ in range(50):
        model = SensorModel.typical(rng)
        assert np.all(np.abs(model.accel_bias_mps2) <= ACCEL_ZERO_G_TOLERANCE_MPS2)
        assert np.all(np.abs(model.gyro_bias_rads) <= GYRO_ZERO_RATE_TOLERANCE_RADS)
        assert np.all(np.abs(model.accel_scale_error) <= 0.03)


def test_bad_parameters_are_named():
    with pytest.raises(Mpu6050ConfigError, match="accel_bias_mps2"):
        SensorModel(accel_bias_mps2=[1.0, 2.0])
    with pytest.raises(Mpu6050ConfigError, match="gyro_noise_density"):
        SensorModel(gyro_noise_density_dps_rthz=-1.0)
    with pytest.raises(Mpu6050ConfigError, match="same number of samples"):
        simulate_readings(np.zeros((5, 3)), np.zeros((4, 3)), rng=0)
