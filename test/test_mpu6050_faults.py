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

"""I2C faults and chip resets are recovered, counted, and never hand out bad samples."""

import errno

import numpy as np
import pytest

from hvtir_vibration.mpu6050 import (
    ManualClock,
    Mpu6050,
    Mpu6050BusError,
    Mpu6050Emulator,
    SensorModel,
    at_rest,
)

G = 9.80665
UP = np.array([0.0, 0.0, G])


class Rig:
    """Driver and emulated chip on one hand-advanced clock; counts what reached the caller."""

    def __init__(self, *, factory=True):
        self.clock = ManualClock()
        self.chip = Mpu6050Emulator(at_rest(), clock=self.clock, sensor_model=SensorModel.ideal())
        self.opened = 0
        self.driver = Mpu6050(
            None if factory else self.chip,
            bus_factory=self._open if factory else None,
            clock=self.clock,
            sleep=self.clock.sleep,
        )
        self.started_s = self.clock()
        self.delivered = 0
        self.lost = 0

    def _open(self):
        self.opened += 1
        return self.chip.open()

    def read(self, every_s=0.01, times=1):
        for _ in range(times):
            self.clock.advance(every_s)
            batch = self.driver.read_fifo()
            np.testing.assert_allclose(batch.accel_mps2, np.tile(UP, (len(batch), 1)), atol=1e-3)
            assert np.all(np.diff(batch.stamp_s) > 0)
            self.delivered += len(batch)
            self.lost += batch.lost_samples

    def accounted_for(self):
        """Delivered plus reported lost equals what the nominal sample clock produced."""
        return self.delivered + self.lost == pytest.approx((self.clock() - self.started_s) / 1e-3, abs=3)


@pytest.mark.parametrize(
    ("code", "counter"), [(errno.EREMOTEIO, "nacks"), (errno.EIO, "io_errors"), (errno.ETIMEDOUT, "timeouts")]
)
def test_a_transient_fault_is_retried_counted_and_loses_nothing(code, counter):
    rig = Rig()
    rig.read(times=5)
    rig.chip.inject_fault(code, count=2)  # the INT_STATUS read of the next read_fifo, twice
    rig.read(times=5)
    diagnostics = rig.driver.diagnostics
    assert getattr(diagnostics, counter) == 2
    assert diagnostics.retries == 2
    assert (diagnostics.lost_samples, diagnostics.bus_reopens) == (0, 0)
    assert rig.accounted_for()


def test_a_persistent_fault_reopens_the_bus():
    rig = Rig()
    rig.read()
    rig.chip.inject_fault(errno.EIO, count=5)  # more than the 1 + 3 tries of one round
    rig.read(times=5)
    diagnostics = rig.driver.diagnostics
    assert (diagnostics.io_errors, diagnostics.bus_reopens, rig.opened) == (5, 1, 2)
    assert rig.accounted_for()


def test_a_bus_that_stays_down_raises_naming_device_and_errno():
    rig = Rig(factory=False)
    rig.chip.inject_fault(errno.ETIMEDOUT, count=4)  # all 1 + 3 tries
    with pytest.raises(Mpu6050BusError, match=r"0x68.*errno 110.*no bus_factory"):
        rig.read()
    assert rig.driver.diagnostics.timeouts == 4
    rig.read(times=3)  # the caller may go on once the bus is back; the gap is reported
    assert rig.accounted_for()


class _CountedBus:
    """An emulated chip's bus that counts how many of its kind are open."""

    open_now = 0

    def __init__(self, chip):
        self._bus = chip.open()
        _CountedBus.open_now += 1

    def __getattr__(self, name):
        return getattr(self._bus, name)

    def close(self):
        _CountedBus.open_now -= 1
        self._bus.close()


def test_a_chip_that_cannot_be_initialised_leaves_no_bus_open():
    """A poller reopens an absent chip every second: each failed try must close what it opened."""
    clock = ManualClock()
    chip = Mpu6050Emulator(at_rest(), clock=clock, sensor_model=SensorModel.ideal())
    for _ in range(3):
        chip.inject_fault(errno.EREMOTEIO, count=100)  # no answer at all: every retry and reopen fails
        with pytest.raises(Mpu6050BusError):
            Mpu6050(None, bus_factory=lambda: _CountedBus(chip), clock=clock, sleep=clock.sleep)
    assert _CountedBus.open_now == 0


def test_a_fault_during_the_fifo_drain_resynchronises_instead_of_guessing():
    rig = Rig()
    rig.read(times=3)
    rig.chip.inject_fault(errno.EREMOTEIO, after=1)  # FIFO_COUNT passes, the drain fails
    rig.read(times=5)
    diagnostics = rig.driver.diagnostics
    assert (diagnostics.nacks, diagnostics.fifo_resyncs, diagnostics.fifo_overflows) == (1, 1, 0)
    assert 9 <= diagnostics.lost_samples <= 11  # the 10 samples whose read failed
    assert rig.accounted_for()


def test_a_chip_that_reset_itself_is_found_and_initialised_again():
    rig = Rig()
    rig.read(times=3)
    rig.chip.reset_spontaneously()
    rig.read(times=30)  # found after 50 ms without data, then its reset's 100 ms and start-up's 60 ms
    diagnostics = rig.driver.diagnostics
    assert diagnostics.chip_resets == 1
    assert rig.chip.register(0x6B) == 0x01  # awake on the PLL again
    assert rig.accounted_for()


def test_a_reset_that_came_with_bus_faults_is_found_at_the_next_read():
    rig = Rig()
    rig.read(times=3)
    rig.chip.inject_fault(errno.EIO)
    rig.chip.reset_spontaneously()
    rig.read()
    rig.read()
    assert rig.driver.diagnostics.chip_resets == 1
    rig.read(times=20)  # past the reset's 100 ms and the start-up's 60 ms, after which a read counts what was lost
    assert rig.accounted_for()


def test_read_sample_wakes_a_chip_it_finds_reset_after_a_fault():
    """The reset found after a retried NACK was started, then the chip, NACKing for 100 ms, was
    read anyway: a bus error for a reset the driver recovers from (calibrate loops read_sample)."""
    rig = Rig()
    rig.driver.configure(fifo=False)
    rig.chip.inject_fault(errno.EREMOTEIO)
    rig.driver.read_sample()
    rig.chip.reset_spontaneously()
    rig.clock.advance(0.001)
    np.testing.assert_allclose(rig.driver.read_sample().accel_mps2, UP, atol=1e-3)
    assert rig.driver.diagnostics.chip_resets == 1


@pytest.mark.parametrize("when", ["the FIFO's reset", "the wake's configuration"])
def test_a_fault_part_way_through_setting_the_chip_up_is_mended_at_the_next_read(when):
    """A write that failed part-way left the chip awake with its FIFO off or half set up: the driver
    took it to stream and said "no FIFO data although the chip is awake" for ever, the bus back."""
    clock = ManualClock()
    chip = Mpu6050Emulator(at_rest(), clock=clock, sensor_model=SensorModel.ideal())
    driver = Mpu6050(chip, clock=clock, sleep=clock.sleep, wait_for_reset=when == "the FIFO's reset")
    driver.configure(fifo=True)
    if when == "the FIFO's reset":
        clock.advance(0.2)  # a late poll: the FIFO overflows and is reset, whose last write fails
        chip.inject_fault(errno.EIO, count=4, after=8)
    else:
        clock.advance(0.1)
        driver.read_fifo()  # wakes it, to be configured after the start-up
        clock.advance(0.06)
        chip.inject_fault(errno.EIO, count=4)  # the configuration's first write
    with pytest.raises(Mpu6050BusError, match="failed 4 times"):
        driver.read_fifo()
    delivered = 0
    for _ in range(5):
        clock.advance(0.05)
        delivered += len(driver.read_fifo())
    assert delivered >= 195  # 250 ms, less the first read's
    assert chip.register(0x23) != 0  # FIFO_EN: its sources are on


def test_read_sample_survives_a_chip_reset():
    rig = Rig()
    rig.driver.configure(fifo=False)
    rig.chip.reset_spontaneously()
    sample = rig.driver.read_sample()
    np.testing.assert_allclose(sample.accel_mps2, UP, atol=1e-3)
    assert rig.driver.diagnostics.chip_resets == 1


@pytest.mark.parametrize("first_read_s", [0.05, 0.15])
def test_a_fault_retried_while_opening_is_not_taken_for_a_reset_at_the_first_read(first_read_s):
    """Not sleeping the reset, a NACK retried during the open left the fault unchecked: the first
    read asked a chip still resetting for PWR_MGMT_1 (the sensor went down) or, past its 100 ms,
    found it asleep and reset it again."""
    clock = ManualClock()
    chip = Mpu6050Emulator(at_rest(), clock=clock, sensor_model=SensorModel.ideal())
    chip.inject_fault(count=1)  # the first transfer, WHO_AM_I, NACKs once and is retried
    driver = Mpu6050(chip, clock=clock, sleep=clock.sleep, wait_for_reset=False)
    driver.configure(fifo=True)
    clock.advance(first_read_s)
    driver.read_fifo()
    counts = []
    for _ in range(5):
        clock.advance(0.05)
        counts.append(len(driver.read_fifo()))
    assert driver.diagnostics.chip_resets == 0 and all(49 <= n <= 51 for n in counts[-2:])  # streaming


class _Smbus2Bus:
    """An emulated chip's bus that, once closed, fails as a closed smbus2.SMBus does: TypeError (its fd None)."""

    def __init__(self, chip):
        self._bus = chip.open()
        self.closed = False

    def __getattr__(self, name):
        if self.closed:
            raise TypeError("argument must be an int, or have a fileno() method.")
        return getattr(self._bus, name)

    def close(self):
        self.closed = True


def test_a_bus_that_cannot_be_reopened_for_a_while_is_opened_again_later():
    """A USB adapter re-enumerating: /dev/i2c-N is gone for the reopen. The link kept the closed
    SMBus, whose TypeError no retry took for a fault: every later read failed, and the bus reader died."""
    clock = ManualClock()
    chip = Mpu6050Emulator(at_rest(), clock=clock, sensor_model=SensorModel.ideal())
    present = [True]

    def open_bus():
        if not present[0]:
            raise FileNotFoundError(errno.ENOENT, "No such file or directory: '/dev/i2c-1'")
        return _Smbus2Bus(chip)

    driver = Mpu6050(None, bus_factory=open_bus, clock=clock, sleep=clock.sleep)
    clock.advance(0.01)
    assert len(driver.read_fifo()) > 0
    chip.inject_fault(errno.EIO, count=4)  # the first round's 1 + 3 tries
    present[0] = False
    clock.advance(0.01)
    with pytest.raises(Mpu6050BusError, match="cannot open the I2C bus"):
        driver.read_fifo()
    present[0] = True
    clock.advance(0.01)
    driver.read_fifo()  # opens the bus again
    clock.advance(0.01)
    assert len(driver.read_fifo()) > 0
    assert driver.diagnostics.bus_reopens == 1  # the one that succeeded
