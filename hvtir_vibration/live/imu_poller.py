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

"""The IMU node's per-sensor logic: open (and reopen) the driver, poll the FIFO, calibrate, health.

One :class:`SensorPoller` per MPU6050.  Any driver error is caught, counted and shown in
the sensor's status; the poller then reopens the sensor every ``reopen_interval_s``, so a
loose cable never stops the node or the other sensors.  Samples keep their sample-clock
stamps from the driver (seconds of the driver's clock), mapped to ROS time by the caller's
``to_ros_ns``.  The calibration service collects still samples from the same FIFO stream
(a blocking read would overflow the FIFO) and estimates the biases when enough arrived.
"""
from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from hvtir_vibration import topics
from hvtir_vibration.arrays import FloatArray, IntArray
from hvtir_vibration.conversions import NS_PER_S, SensorMount, seconds_to_ns
from hvtir_vibration.live.health import Level, RateMeter, SinceLastReport, SpreadMeter, Status
from hvtir_vibration.mounting import Mounting
from hvtir_vibration.mpu6050 import (
    Calibration,
    FifoBatch,
    Mpu6050,
    Mpu6050Config,
    Mpu6050Error,
    estimate_bias,
    load_calibration,
    save_calibration,
)
from hvtir_vibration.mpu6050.registers import FIFO_SIZE_BYTES


@dataclass(frozen=True)
class SensorSettings:
    """One sensor as configured by the node's parameters."""

    name: str
    bus: int
    address: int
    frame_id: str
    chip: Mpu6050Config
    mounting: Mounting
    calibration_file: Path
    accel_stddev_mps2: float
    gyro_stddev_rads: float
    simulated_point: str  # the model point the sensor sits at (what the simulated source measures there)

    @property
    def mount(self) -> SensorMount:
        """Its frame on the link of its model point, for /tf_static."""
        return SensorMount(topics.mount_link(self.simulated_point), self.frame_id, self.mounting)


def configured_driver(open_chip: Callable[[], Mpu6050], sensor: SensorSettings) -> Mpu6050:
    """A driver from ``open_chip`` (made with ``wait_for_reset=False``) configured as ``sensor`` says;
    closed again if that fails (its bus, reopened at the next try, was left open otherwise).

    A poller's drivers do not sleep their chip's reset: the bus reader that opens one goes on
    reading the other chips on the bus meanwhile (blocked 100 ms, with gyro in their 85 ms FIFOs
    they lost a hundred samples at every reopen), and the chip wakes at its first read 100 ms on.
    """
    driver = open_chip()
    c = sensor.chip
    try:
        driver.configure(c.accel_range_g, c.gyro_range_dps, c.dlpf_cfg, c.sample_rate_hz, c.fifo, c.fifo_gyro)
    except BaseException:
        driver.close()
        raise
    return driver


#: A calibration made for a mounting whose up is further than this (rad) from the sensor's is not applied.
MOUNTING_TOLERANCE_RAD = float(np.radians(1.0))


@dataclass(frozen=True)
class SensorBatch:
    """Calibrated samples of one poll: stamps (K,) ns, accel (K, 3) m/s², gyro (K, 3) rad/s or None."""

    stamps_ns: IntArray
    accel_mps2: FloatArray
    gyro_rads: FloatArray | None

    def __len__(self) -> int:
        return len(self.stamps_ns)


class CalibrationRun:
    """Still samples gathered from the polls until ``sample_count`` arrived."""

    def __init__(self, sample_count: int):
        self.sample_count = int(sample_count)
        self._accel: list[FloatArray] = []
        self._gyro: list[FloatArray] = []  # none where the FIFO holds no gyro
        self._gathered = 0

    @property
    def complete(self) -> bool:
        return self._gathered >= self.sample_count

    def add(self, accel_mps2: FloatArray, gyro_rads: FloatArray | None) -> None:
        if self.complete:
            return
        self._accel.append(np.asarray(accel_mps2, dtype=float))
        if gyro_rads is not None:
            self._gyro.append(np.asarray(gyro_rads, dtype=float))
        self._gathered += len(accel_mps2)

    def estimate(self, mounting: Mounting) -> Calibration:
        """The biases; without gyro in the FIFO the gyro's is unmeasured (None)."""
        accel = np.vstack(self._accel)[: self.sample_count]
        gyro = np.vstack(self._gyro)[: self.sample_count] if self._gyro else None
        return estimate_bias(accel, gyro, mounting)


class SensorPoller:
    """Polls one MPU6050; ``open_driver`` builds a configured driver (hardware or emulated)."""

    def __init__(self, settings: SensorSettings, open_driver: Callable[[], Mpu6050], *, reopen_interval_s: float = 1.0):
        self.settings = settings
        self._open_driver = open_driver
        self._reopen_interval_s = float(reopen_interval_s)
        self.driver: Mpu6050 | None = None
        self.calibration: Calibration | None = None
        self.calibration_note = "uncalibrated"
        self.last_error = ""
        self.errors = 0
        self.published = 0
        self.lost_samples = 0
        self._lost_since = SinceLastReport()
        self._ahead_since = SinceLastReport()  # the driver's stamps_ahead_of_reads
        self._next_open_ns = 0
        self._opened_unread = False  # a driver opened since the last poll: its FIFO holds a backlog
        self.rate = RateMeter()
        #: age of each sample (s of ROS time) when its poll hands it on: what the FIFO adds
        self.delay = SpreadMeter()
        #: how full (a fraction of its 1024 bytes) each read found the FIFO: how near an overflow
        #: the polls come, on a robot whatever holds the bus reader up (the bus, the interpreter)
        self.fifo_fill = SpreadMeter("%", 100.0)
        self.last_stamp_ns: int | None = None
        self.calibration_run: CalibrationRun | None = None
        #: its bookkeeping's: the bus reader updates it after each transfer, the node reads the status
        #: (held across the transfers, it held the node's thread for a whole poll on every report)
        self.lock = threading.Lock()
        self._load_calibration()

    def _load_calibration(self) -> None:
        path = self.settings.calibration_file
        if not path.is_file():
            self.calibration_note = f"uncalibrated (no {path})"
            return
        try:
            calibration = load_calibration(path)
        except Mpu6050Error as exc:
            self.calibration_note = f"uncalibrated: {exc}"
            return
        mounting = self.settings.mounting
        if calibration.mounting.up_angle_to(mounting) > MOUNTING_TOLERANCE_RAD:
            # its accel bias holds the up axis's sensitivity error: applied to another mounting it
            # moved the vertical by 0.28 m/s² (a review's measurement, +z to -z)
            self.calibration_note = (f"uncalibrated: {path} was made {calibration.mounting.describe()}, "
                                     f"the sensor is mounted {mounting.describe()}: calibrate it again")
            return
        self.calibration = calibration
        self.calibration_note = f"calibrated from {path}"
        if self.settings.chip.fifo_gyro and calibration.gyro_bias_rads is None:
            self.calibration_note += " (accel only: its gyro bias was not measured, calibrate it again)"

    @property
    def calibrated(self) -> bool:
        """A calibration for every reading the sensor publishes."""
        return self.calibration is not None and (
            self.calibration.gyro_bias_rads is not None or not self.settings.chip.fifo_gyro)

    def open(self, now_ns: int) -> Mpu6050 | None:
        """Open and configure the sensor unless it is open (or its reopen is not due); None if it is down.

        Each open resets a chip, which its first read 100 ms on wakes, its FIFO started then
        (``configured_driver``).
        """
        if self.driver is None and now_ns >= self._next_open_ns:
            try:
                driver = self._open_driver()
            except (Mpu6050Error, OSError) as exc:
                self._fail(now_ns, f"cannot open: {exc}")
            else:
                with self.lock:
                    self.driver, self.last_error, self._opened_unread = driver, "", True
        return self.driver

    def close(self) -> None:
        """Release the sensor's driver and its bus (at shutdown; its reader stopped first)."""
        with self.lock:
            driver, self.driver = self.driver, None
        _close_quietly(driver)

    def _fail(self, now_ns: int, message: str) -> None:
        with self.lock:
            self.errors += 1
            self.last_error = message
            self._next_open_ns = now_ns + seconds_to_ns(self._reopen_interval_s)
            driver, self.driver = self.driver, None
        _close_quietly(driver)

    def poll(self, clock_ns: Callable[[], int], to_ros_ns: Callable[[FloatArray], IntArray]) -> SensorBatch | None:
        """Every new FIFO sample, calibrated and stamped in ROS time; None when none or on a fault.

        One sensor on its own; a :class:`~hvtir_vibration.live.bus_reader.BusReader` reads the
        sensors of a bus together, with :meth:`ready_driver` and :meth:`take` around the read.
        """
        now_ns = clock_ns()
        driver = self.ready_driver(now_ns)
        if driver is None:
            return None
        try:
            outcome: FifoBatch | Exception = driver.read_fifo()
        except (Mpu6050Error, OSError) as exc:
            outcome = exc
        return self.take(outcome, now_ns, clock_ns, to_ros_ns)

    def ready_driver(self, now_ns: int) -> Mpu6050 | None:
        """The driver to read at ``now_ns`` (ns), its FIFO restarted if just opened; None while down."""
        driver = self.open(now_ns)
        if driver is None or not self._opened_unread:
            return driver
        self._opened_unread = False
        try:
            driver.restart_fifo()
        except (Mpu6050Error, OSError) as exc:
            self._fail(now_ns, f"read failed: {exc}")
            return None
        return driver

    def take(self, outcome: FifoBatch | Exception, now_ns: int, clock_ns: Callable[[], int],
             to_ros_ns: Callable[[FloatArray], IntArray]) -> SensorBatch | None:
        """The samples of a read that began at ``now_ns`` (ns), or None; a read's error closes the driver.

        ``clock_ns`` is read again here: a read held up on a loaded machine, behind the bus or
        the interpreter, delivers samples taken after it began, and their age at publish
        counts from when they are handed on.
        """
        if isinstance(outcome, Exception):
            self._fail(now_ns, f"read failed: {outcome}")
            return None
        batch = outcome
        with self.lock:  # the bookkeeping the node's thread reads; the transfers need no lock
            self.lost_samples += batch.lost_samples
            if batch.fifo_bytes is not None:
                self.fifo_fill.add(batch.fifo_bytes / FIFO_SIZE_BYTES)
            if len(batch) == 0:
                return None
            accel, gyro = np.asarray(batch.accel_mps2), batch.gyro_rads
            if self.calibration_run is not None:
                self.calibration_run.add(accel, gyro)
            if self.calibration is not None:
                accel = self.calibration.correct_accel(accel)
                gyro = None if gyro is None else self.calibration.correct_gyro(gyro)
            stamps = np.asarray(to_ros_ns(np.asarray(batch.stamp_s)), dtype=np.int64)
            handed_ns = clock_ns()
            self.published += len(stamps)
            self.rate.add(handed_ns, len(stamps))
            self.delay.add((handed_ns - stamps) / NS_PER_S)
            self.last_stamp_ns = int(stamps[-1])
        return SensorBatch(stamps, accel, gyro)

    def hand_over_failed(self, error: Exception, outcome: FifoBatch | Exception, batch: SensorBatch | None) -> None:
        """The samples of a read (``outcome``) that could not be handed on (``error``): lost, and said so.
        ``batch``: what :meth:`take` made of it and counted as published, if it got that far."""
        samples = len(batch) if batch is not None else len(outcome) if isinstance(outcome, FifoBatch) else 0
        with self.lock:
            self.errors += 1
            self.last_error = f"samples not handed on: {type(error).__name__}: {error}"
            self.lost_samples += samples
            self.published -= samples if batch is not None else 0

    def read_temperature_c(self) -> float | None:
        """The die temperature (°C), read without waiting (the bus reader's other chips go on filling
        their FIFOs); None if the sensor is down or waking."""
        driver = self.driver
        if driver is None:
            return None
        try:
            return driver.read_temperature_c()
        except (Mpu6050Error, OSError) as exc:
            with self.lock:
                self.last_error = f"temperature read failed: {exc}"
            return None

    # -- calibration ---------------------------------------------------------------------
    def finish_calibration(self, run: CalibrationRun) -> Calibration:
        """Estimate from a completed run, apply and save; raises Mpu6050Error (CalibrationError) if refused."""
        calibration = run.estimate(self.settings.mounting)
        path = self.settings.calibration_file
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            save_calibration(path, calibration)
        except OSError as exc:
            raise Mpu6050Error(f"calibration estimated but not saved to {path}: {exc.strerror or exc}") from None
        self.calibration = calibration
        self.calibration_note = f"calibrated now ({calibration.sample_count} samples), saved to {path}"
        return calibration

    # -- health --------------------------------------------------------------------------
    def status(self, now_ns: int, reader_stopped: str = "", node: str = "imu_node") -> Status:
        """The sensor's status, named ``<node>: <sensor>`` (a node's name, as diagnostic_updater names
        its tasks); ``reader_stopped``: what ended its bus reader, if it has ended (the sensor said
        "streaming" at 0 Hz then)."""
        s = self.settings
        values: dict[str, object] = {
            "bus": s.bus,
            "address": f"0x{s.address:02x}",
            "rate (Hz)": self.rate.rate_hz(now_ns),
            "published": self.published,
            "lost samples": self.lost_samples,
            "errors": self.errors,
            "calibration": self.calibration_note,
            **self.delay.report("sample age at publish"),
            **self.fifo_fill.report("FIFO fill at read"),
        }
        driver = self.driver
        # how long the open chip's FIFO holds samples at its settings
        values["FIFO span (ms)"] = "none" if driver is None else driver.config.fifo_span_s * 1e3
        ahead = 0
        if driver is not None:
            diagnostics = driver.diagnostics
            values.update(asdict(diagnostics))
            ahead = diagnostics.stamps_ahead_of_reads
        name = f"{node}: {s.name}"
        hardware_id = f"mpu6050 i2c-{s.bus} 0x{s.address:02x}"
        lost_now, ahead_now = self._lost_since.take(self.lost_samples), self._ahead_since.take(ahead)
        if reader_stopped:
            return Status(Level.ERROR, name, f"not read: its bus reader stopped: {reader_stopped}", hardware_id,
                          values)
        if driver is None:
            return Status(Level.ERROR, name, f"sensor down: {self.last_error}", hardware_id, values)
        if self.published == 0:
            return Status(Level.STALE, name, "no samples yet", hardware_id, values)
        if lost_now:
            return Status(Level.WARN, name, f"{lost_now} samples lost since the last report", hardware_id, values)
        if ahead_now > 0:
            return Status(Level.WARN, name, f"stamps ahead of their reads in {ahead_now} reads since the last report: "
                          "the chip's clock runs further off its rate than the stamps follow", hardware_id, values)
        if not self.calibrated:
            return Status(Level.WARN, name, self.calibration_note, hardware_id, values)
        return Status(Level.OK, name, "streaming", hardware_id, values)


def _close_quietly(driver: Mpu6050 | None) -> None:
    """Close ``driver`` if there is one; a bus already gone fails to close, and the reopen will tell."""
    if driver is not None:
        try:
            driver.close()
        except (Mpu6050Error, OSError):
            pass
