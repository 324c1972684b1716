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

"""The IMU node's logic on emulated chips: stamps, measured truth, faults and reopen, calibration."""
import errno
from dataclasses import replace

import numpy as np
import pytest

from hvtir_vibration.live.health import Level
from hvtir_vibration.live.imu_poller import CalibrationRun, SensorPoller
from hvtir_vibration.model.offsets import apply_offsets
from hvtir_vibration.live.model_stepper import ModelStepper
from hvtir_vibration.live.simulated_imu import TruthModel, driver_factories, emulated_buses
from hvtir_vibration.live.specs.imu_node import imu_node_settings
from hvtir_vibration.model import VibrationModel, load_config
from hvtir_vibration.mpu6050 import CalibrationError, FifoBatch, Mpu6050Error, load_calibration
from hvtir_vibration.mpu6050.registers import GYRO_STARTUP_S, RESET_SETTLE_S

T0 = 1_700_000_000_000_000_000
POLL_NS = 10_000_000


class Rig:
    """Simulated sensors on a hand-advanced ROS clock."""

    def __init__(self, tmp_path, offsets=("rotors.unbalance_amplitude*=1.2",), **values):
        settings = imu_node_settings({"source": "simulated", **values})
        self.sensors = [replace(s, calibration_file=tmp_path / f"{s.name}.yaml") for s in settings.sensors]
        config = apply_offsets(load_config(settings.model_config_path), offsets)
        self.now = T0
        self.truth = TruthModel(ModelStepper(VibrationModel(config, dt=1e-3), command_timeout_s=1.0), T0)
        buses, self.chips = emulated_buses(self.sensors, self.truth, self.clock_s, self.sleep, seed=3)
        factories = driver_factories(self.sensors, buses, self.clock_s, self.sleep)
        self.pollers = [SensorPoller(s, factories[s.name], reopen_interval_s=0.5) for s in self.sensors]

    def open_all(self):
        """Open every sensor and read each after its reset's 100 ms (waking it) and after its
        start-up's 60 ms (configuring it): they stream from now."""
        for poller in self.pollers:
            poller.open(self.now)
        for wait_s in (RESET_SETTLE_S, GYRO_STARTUP_S):
            self.now += int(wait_s * 1e9)
            for poller in self.pollers:
                assert poller.poll(lambda: self.now, self.to_ros_ns) is None  # nothing streamed yet

    def clock_s(self):
        return self.truth.clock_s(self.now)

    def sleep(self, seconds):
        self.now += int(seconds * 1e9)

    def to_ros_ns(self, stamp_s):
        return T0 + np.round(np.asarray(stamp_s) * 1e9).astype(np.int64)

    def run(self, polls, poller_index=0):
        """Poll every sensor ``polls`` times; batches of one sensor, and the truth at their stamps."""
        batches, truth = [], []
        point = self.sensors[poller_index].simulated_point
        for _ in range(polls):
            self.now += POLL_NS
            for i, poller in enumerate(self.pollers):
                batch = poller.poll(lambda: self.now, self.to_ros_ns)
                if batch is not None and i == poller_index:
                    batches.append(batch)
                    truth.append(self.truth.vertical_specific_force(point, (batch.stamps_ns - T0) / 1e9))
        self.last_truth = np.concatenate(truth) if truth else np.empty(0)
        return batches


def test_simulated_sensors_stream_the_offset_model_at_1khz(tmp_path):
    rig = Rig(tmp_path)
    rig.run(50)  # settle: the drivers' resets and the first FIFO resync
    batches = rig.run(200)
    stamps = np.concatenate([b.stamps_ns for b in batches])
    steps = np.diff(stamps)
    assert np.all(steps > 0)
    assert abs(np.median(steps) - 1_000_000) < 20_000  # the chip clock, not the poll clock
    accel = np.vstack([b.accel_mps2 for b in batches])
    truth = rig.last_truth
    assert truth.std() > 0.01  # the model's unbalance shakes the gripper
    # the typical chip's bias (<= 0.08 g) and scale error (<= 3 %) separate the two, noise and the
    # DLPF blur them, but both swing with the model's unbalance
    assert abs(np.mean(accel[:, 2]) - np.mean(truth)) < 0.08 * 9.81 + 0.03 * 9.81
    assert np.corrcoef(accel[5:, 2], truth[:-5])[0, 1] > 0.5
    assert rig.pollers[0].status(rig.now).level in (Level.OK, Level.WARN)


def test_a_sensor_whose_bus_reader_stopped_is_an_error_and_closing_releases_its_driver(tmp_path):
    """It said "streaming" at 0 Hz once its reader had died; at shutdown its bus stayed open."""
    rig = Rig(tmp_path)
    rig.run(20)
    poller = rig.pollers[0]
    assert poller.status(rig.now).level in (Level.OK, Level.WARN)
    status = poller.status(rig.now, reader_stopped="RuntimeError: boom")
    assert status.level is Level.ERROR and "its bus reader stopped: RuntimeError: boom" in status.message
    driver = poller.driver
    poller.close()
    assert poller.driver is None
    with pytest.raises(Mpu6050Error):  # closed: later reads raise
        driver.read_fifo()


class FlakyDriver:
    """Fails to open twice, then reads empty FIFOs: for the reopen logic alone."""

    def __init__(self):
        self.opens = 0

    def __call__(self):
        self.opens += 1
        if self.opens <= 2:
            raise OSError(errno.EREMOTEIO, "Remote I/O error")
        return self

    def restart_fifo(self):
        pass

    def read_fifo(self):
        raise Mpu6050Error("bus fault during the FIFO read")

    def close(self):
        pass


def test_a_failing_sensor_is_reported_and_reopened_without_stopping(tmp_path):
    rig = Rig(tmp_path)
    flaky = FlakyDriver()
    poller = SensorPoller(rig.sensors[0], flaky, reopen_interval_s=0.5)
    assert poller.poll(lambda: T0, rig.to_ros_ns) is None
    status = poller.status(T0)
    assert status.level is Level.ERROR and "cannot open" in status.message
    poller.poll(lambda: T0 + 100_000_000, rig.to_ros_ns)
    assert flaky.opens == 1  # waits for the reopen interval
    poller.poll(lambda: T0 + 600_000_000, rig.to_ros_ns)
    poller.poll(lambda: T0 + 1_200_000_000, rig.to_ros_ns)
    assert flaky.opens == 3 and poller.errors == 3  # opened, then the read failed
    assert "read failed" in poller.status(T0 + 1_200_000_000).message


class HeldUpDriver:
    """A FIFO read that takes 20 ms (a loaded machine: the bus, the interpreter) and delivers the
    ten samples the chip took up to its end, as a real read does."""

    def __init__(self, clock):
        self.clock = clock

    def __call__(self):
        return self

    def restart_fifo(self):
        pass

    def read_fifo(self):
        self.clock.now += 20_000_000
        end_s = (self.clock.now - T0) / 1e9
        stamps = end_s - 1e-3 * np.arange(9, -1, -1) - 5e-4
        return FifoBatch(stamps, np.zeros((10, 3)), None)


def test_sample_age_counts_from_when_a_held_up_read_hands_its_samples_on(tmp_path):
    """Measured from the poll's start, the age of samples taken during a slow read came out negative
    (-17 ms at p50 in bringup on a loaded VM): the delay the node sees is from stamp to publish."""
    rig = Rig(tmp_path)
    poller = SensorPoller(rig.sensors[0], HeldUpDriver(rig))
    batch = poller.poll(lambda: rig.now, rig.to_ros_ns)
    assert batch is not None and len(batch) == 10
    ages = poller.delay.report("age")
    assert ages["age max (ms)"] == pytest.approx(9.5) and ages["age p50 (ms)"] == pytest.approx(5.0)


def test_status_says_how_full_the_polls_found_the_fifo_and_how_long_it_holds(tmp_path):
    """How near an overflow the polls come is the headroom a robot's operator needs to see
    before samples are lost, not after."""
    rig = Rig(tmp_path)
    poller = rig.pollers[0]
    rig.run(50)
    poller.status(rig.now)  # a report starts a new period
    rig.run(20)  # polls every 10 ms: 10 or 11 packets of 6 bytes each (the chip's clock is its own)
    values = poller.status(rig.now).values
    assert values["FIFO span (ms)"] == pytest.approx(170.0)
    assert values["FIFO fill at read max (%)"] == pytest.approx(100 * 63 / 1024, abs=100 * 6 / 1024)
    rig.now += 100_000_000  # the next poll held up 100 ms: 100 or 101 packets
    poller.poll(lambda: rig.now, rig.to_ros_ns)
    values = poller.status(rig.now).values
    assert values["FIFO fill at read max (%)"] == pytest.approx(100 * 603 / 1024, abs=100 * 6 / 1024)
    assert values["FIFO fill at read max since start (%)"] >= values["FIFO fill at read max (%)"]
    assert poller.status(rig.now).values["FIFO fill at read (%)"] == "none"  # no read since the last report


def test_calibration_from_the_stream_is_applied_and_saved(tmp_path):
    rig = Rig(tmp_path, offsets=("rotors.unbalance_amplitude*=0.0",))  # a robot without vibration
    rig.run(50)
    poller = rig.pollers[0]
    run = CalibrationRun(300)
    poller.calibration_run = run
    rig.run(40)
    assert run.complete
    calibration = poller.finish_calibration(run)
    assert load_calibration(poller.settings.calibration_file).sample_count == 300
    poller.calibration_run = None
    accel = np.vstack([b.accel_mps2 for b in rig.run(50)])
    # corrected: the still sensor now reads the model's static specific force on z and ~0 across
    assert np.abs(accel[:, :2].mean(axis=0)).max() < 0.01
    assert np.linalg.norm(calibration.accel_bias_mps2) > 0.05  # the typical chip had a real bias


def _calibrated(rig):
    """``rig``'s first sensor calibrated from its stream, still; its calibration."""
    rig.run(50)
    run = CalibrationRun(100)
    rig.pollers[0].calibration_run = run
    rig.run(20)
    calibration = rig.pollers[0].finish_calibration(run)
    rig.pollers[0].calibration_run = None
    return calibration


def test_a_calibration_without_gyro_leaves_the_gyro_uncalibrated(tmp_path):
    """Saved as 0, an unmeasured gyro bias read as calibrated once the gyro was published."""
    still = ("rotors.unbalance_amplitude*=0.0",)
    assert _calibrated(Rig(tmp_path, offsets=still)).gyro_bias_rads is None  # accel-only FIFO
    assert load_calibration(tmp_path / "gripper.yaml").gyro_bias_rads is None
    poller = Rig(tmp_path, offsets=still, publish_gyro=True).pollers[0]
    assert poller.calibration is not None and not poller.calibrated
    assert "gyro bias was not measured" in poller.calibration_note
    with_gyro = Rig(tmp_path, offsets=still, publish_gyro=True)
    assert _calibrated(with_gyro).gyro_bias_rads is not None
    assert Rig(tmp_path, offsets=still, publish_gyro=True).pollers[0].calibrated


def test_a_calibration_for_another_mounting_is_not_applied(tmp_path):
    """Its accel bias holds the up axis's sensitivity error: applied after a remount it moved the
    vertical by 0.28 m/s²."""
    _calibrated(Rig(tmp_path, offsets=("rotors.unbalance_amplitude*=0.0",)))
    remounted = Rig(tmp_path, **{"gripper.mounting": "-z"}).pollers[0]
    assert remounted.calibration is None
    assert "+z up" in remounted.calibration_note and "-z up" in remounted.calibration_note


def test_calibration_is_refused_for_a_wrong_mounting(tmp_path):
    rig = Rig(tmp_path, offsets=("rotors.unbalance_amplitude*=0.0",), **{"gripper.mounting": "+x"})
    # the emulated chip sits with +x up, as configured; tell the estimator it is +z instead
    poller = rig.pollers[0]
    poller.settings = replace(poller.settings, mounting=rig.sensors[1].mounting)
    rig.run(50)
    run = CalibrationRun(100)
    poller.calibration_run = run
    rig.run(20)
    with pytest.raises(CalibrationError, match="wrong mounting"):
        poller.finish_calibration(run)
    assert poller.calibration is None


def test_sensors_opened_one_after_another_lose_nothing_when_streaming_starts(tmp_path):
    """Each open resets its chip without sleeping the reset's 100 ms (three opens slept 300 ms, and
    a reopen held the bus reader that long); each chip's first read 100 ms on wakes it, its first
    read 60 ms later, after its start-up, configures it."""
    rig = Rig(tmp_path)
    for poller in rig.pollers:
        poller.open(rig.now)
    assert rig.now == T0 and all(p.driver is not None and p.driver.waking for p in rig.pollers)
    rig.run(300)
    assert [p.lost_samples for p in rig.pollers] == [0, 0, 0]
    assert all(p.published >= 2830 for p in rig.pollers)  # 3 s, less the reset's 0.1 s and the start-up's 0.06


def test_a_calibrated_gyro_is_published_less_its_bias(tmp_path):
    """Estimated and saved, the gyro bias was never checked as taken off what is published."""
    rig = Rig(tmp_path, offsets=("rotors.unbalance_amplitude*=0.0",), publish_gyro=True)
    calibration = _calibrated(rig)
    assert calibration.gyro_bias_rads is not None and np.linalg.norm(calibration.gyro_bias_rads) > 0.005
    gyro = np.vstack([b.gyro_rads for b in rig.run(50)])
    assert np.abs(gyro.mean(axis=0)).max() < 0.1 * np.abs(calibration.gyro_bias_rads).max()


def test_a_sensors_status_warns_while_uncalibrated_and_of_samples_lost_since_the_last_report(tmp_path):
    """Only "OK or WARN" was asserted: each WARN could be removed with every test passing."""
    rig = Rig(tmp_path, offsets=("rotors.unbalance_amplitude*=0.0",))
    rig.run(20)
    poller = rig.pollers[0]
    status = poller.status(rig.now)
    assert status.level is Level.WARN and status.message == poller.calibration_note
    _calibrated(rig)
    poller.status(rig.now)  # a report: what the start lost is behind it
    rig.run(10)
    status = poller.status(rig.now)
    assert (status.level, status.message) == (Level.OK, "streaming")
    rig.now += 300_000_000  # the next poll held up 300 ms, past the FIFO's 170 ms
    poller.poll(lambda: rig.now, rig.to_ros_ns)
    status = poller.status(rig.now)
    assert status.level is Level.WARN and "samples lost since the last report" in status.message
    rig.run(10)
    assert poller.status(rig.now).level is Level.OK  # lost since the last report: none
