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

"""Bias from a still sensor, relative to its mounting; moving or mis-mounted ones refused."""

import resource

import numpy as np
import pytest
import yaml

from hvtir_vibration.mounting import Mounting
from hvtir_vibration.mpu6050 import (
    CalibrationError,
    ManualClock,
    Mpu6050,
    Mpu6050Emulator,
    SensorModel,
    at_rest,
    calibrate,
    load_calibration,
    save_calibration,
)

ACCEL_BIAS = np.array([0.30, -0.20, 0.45])
GYRO_BIAS = np.array([0.020, -0.012, 0.031])
SAMPLES = 1000  # 1 s at 1 kHz
# Four standard deviations of a 1 s mean of white noise at the datasheet densities
# (sigma = density / sqrt(2 T)), plus one LSB for the gyro's quantisation.
ACCEL_TOLERANCE = 4 * 400e-6 * 9.80665 / np.sqrt(2.0)
GYRO_TOLERANCE = 4 * np.radians(0.005) / np.sqrt(2.0) + np.radians(1 / 131)


def still_driver(up="+z", truth=None):
    clock = ManualClock()
    model = SensorModel(accel_bias_mps2=ACCEL_BIAS, gyro_bias_rads=GYRO_BIAS)
    chip = Mpu6050Emulator(truth or at_rest(Mounting.up_axis(up)), clock=clock, sensor_model=model, seed=2)
    driver = Mpu6050(chip, clock=clock, sleep=clock.sleep)
    driver.configure(fifo=False)
    return driver


@pytest.mark.parametrize("up", ["+z", "-x", "+y"])
def test_bias_estimate_lands_on_the_injected_bias(up):
    calibration = calibrate(still_driver(up), Mounting.up_axis(up), sample_count=SAMPLES)
    np.testing.assert_allclose(calibration.accel_bias_mps2, ACCEL_BIAS, atol=ACCEL_TOLERANCE)
    np.testing.assert_allclose(calibration.gyro_bias_rads, GYRO_BIAS, atol=GYRO_TOLERANCE)


def test_a_vibrating_sensor_is_refused():
    def shaking(t):
        force = np.zeros((len(t), 3))
        force[:, 2] = 9.80665 + 2.0 * np.sin(2 * np.pi * 30.0 * t)
        return force, np.zeros((len(t), 3))

    with pytest.raises(CalibrationError, match="not still"):
        calibrate(still_driver(truth=shaking), Mounting.up_axis("+z"))


def test_a_wrong_mounting_is_refused_naming_the_angle():
    with pytest.raises(CalibrationError, match=r"8[0-9]° from the configured up"):
        calibrate(still_driver("+z"), Mounting.up_axis("+x"), sample_count=50)


def test_yaml_round_trip_and_bad_files(tmp_path):
    calibration = calibrate(still_driver("-x"), Mounting.up_axis("-x"), sample_count=100)
    path = tmp_path / "imu_gripper.yaml"
    save_calibration(path, calibration)
    loaded = load_calibration(path)
    np.testing.assert_array_equal(loaded.accel_bias_mps2, calibration.accel_bias_mps2)
    np.testing.assert_array_equal(loaded.gyro_bias_rads, calibration.gyro_bias_rads)
    np.testing.assert_allclose(loaded.mounting.rotation, calibration.mounting.rotation)
    assert loaded.sample_count == 100
    save_calibration(path, calibration)
    text = path.read_text()
    path.write_text(yaml.safe_dump({**yaml.safe_load(text), "mounting_rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}))
    with pytest.raises(CalibrationError, match=f"{path.name}.*proper rotation"):  # a poller falls back on uncalibrated
        load_calibration(path)
    path.write_text(text.replace("gyro_bias_rads", "gyro_bias"))
    with pytest.raises(CalibrationError, match="gyro_bias_rads"):
        load_calibration(path)
    path.write_text("just: text\n")
    with pytest.raises(CalibrationError, match="not an MPU6050 calibration"):
        load_calibration(path)
    with pytest.raises(CalibrationError, match="cannot read"):
        load_calibration(tmp_path / "missing.yaml")


def test_a_save_that_fails_part_way_keeps_the_last_calibration(tmp_path):
    """A full disk (a file-size limit here) during the calibrate service: the file was truncated
    first, and the robot started uncalibrated next time."""
    path = tmp_path / "imu_gripper.yaml"
    old = calibrate(still_driver("+z"), Mounting.up_axis("+z"), sample_count=100)
    save_calibration(path, old)
    new = calibrate(still_driver("-x"), Mounting.up_axis("-x"), sample_count=100)
    limit = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_FSIZE, (100, limit[1]))  # Python ignores SIGXFSZ: the write fails
    try:
        with pytest.raises(OSError):
            save_calibration(path, new)
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, limit)
    np.testing.assert_array_equal(load_calibration(path).accel_bias_mps2, old.accel_bias_mps2)
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no half-written file left beside it


def test_a_calibration_saved_through_a_symlink_updates_the_file_it_names(tmp_path):
    """Written aside and moved in place, the link became a plain file and its target, on the
    robot's persistent storage, kept the old calibration (a review's finding)."""
    stored = tmp_path / "persistent" / "imu_gripper.yaml"
    stored.parent.mkdir()
    link = tmp_path / "imu_gripper.yaml"
    link.symlink_to(stored)
    save_calibration(link, calibrate(still_driver("+z"), Mounting.up_axis("+z"), sample_count=100))
    new = calibrate(still_driver("-x"), Mounting.up_axis("-x"), sample_count=100)
    save_calibration(link, new)
    assert link.is_symlink()
    np.testing.assert_array_equal(load_calibration(stored).accel_bias_mps2, new.accel_bias_mps2)
