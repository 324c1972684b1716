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

"""The driver against the emulator: init, configuration, scaling, bursts, FIFO, devices."""

import math

import numpy as np
import pytest

from hvtir_vibration.mpu6050 import (
    EmulatedBus,
    ManualClock,
    Mpu6050,
    Mpu6050Config,
    Mpu6050ConfigError,
    Mpu6050Emulator,
    Mpu6050Error,
    SensorModel,
    WrongDeviceError,
    at_rest,
)
from hvtir_vibration.mpu6050.registers import Register

G = 9.80665


class RecordingBus:
    """Passes every call to ``inner`` and remembers it as (method, args)."""

    def __init__(self, inner):
        self.inner = inner
        self.calls = []

    def __getattr__(self, name):
        method = getattr(self.inner, name)

        def record(*args):
            self.calls.append((name, args))
            return method(*args)

        return record

    def writes(self):
        return [(args[1], args[2]) for name, args in self.calls if name == "write_byte_data"]


def constant(force_mps2, rate_rads=(0.0, 0.0, 0.0)):
    def truth(t):
        return np.tile(force_mps2, (len(t), 1)), np.tile(rate_rads, (len(t), 1))

    return truth


def rig(truth=None, model=None, **chip_options):
    clock = ManualClock()
    chip = Mpu6050Emulator(
        truth or at_rest(), clock=clock, sensor_model=model or SensorModel.ideal(), **chip_options
    )
    return clock, chip, Mpu6050(chip, clock=clock, sleep=clock.sleep)


def test_init_resets_waits_wakes_on_the_pll_checks_identity_then_configures():
    clock = ManualClock()
    bus = RecordingBus(Mpu6050Emulator(at_rest(), clock=clock))
    slept = []

    def sleep(seconds):
        slept.append((len(bus.calls), seconds))
        clock.sleep(seconds)

    Mpu6050(bus, clock=clock, sleep=sleep)
    R = Register
    assert bus.writes() == [
        (R.PWR_MGMT_1, 0x80),  # DEVICE_RESET
        (R.PWR_MGMT_1, 0x01),  # awake, clocked from the X-gyro PLL
        (R.CONFIG, 3),
        (R.GYRO_CONFIG, 0x00),
        (R.ACCEL_CONFIG, 0x00),
        (R.SMPLRT_DIV, 0),
        # the FIFO reset sequence
        (R.INT_ENABLE, 0x00),
        (R.FIFO_EN, 0x00),
        (R.USER_CTRL, 0x00),
        (R.USER_CTRL, 0x04),
        (R.INT_ENABLE, 0x11),
        (R.USER_CTRL, 0x40),
        (R.FIFO_EN, 0x08),
    ]
    names = [(name, args[1]) for name, args in bus.calls]
    reset_at = names.index(("write_byte_data", R.PWR_MGMT_1))
    assert names[reset_at - 1] == ("read_i2c_block_data", R.WHO_AM_I)  # identified before any write
    # 100 ms right after DEVICE_RESET; once awake, identified again, then 60 ms for the sensors
    # to start up before the first setting
    assert slept == [(reset_at + 1, 0.1), (reset_at + 3, 0.06)]
    assert names[reset_at + 2] == ("read_i2c_block_data", R.WHO_AM_I)
    assert names[reset_at + 3] == ("write_byte_data", R.CONFIG)


def test_no_sample_of_the_sensors_start_up_is_delivered():
    """The emulated chip reads 0 for its start-up after a wake, as unsettled silicon reads anything."""
    clock, chip, driver = rig(constant([0.0, 0.0, G], [0.1, 0.0, 0.0]))
    driver.configure(fifo_gyro=True)
    clock.advance(0.0205)
    batch = driver.read_fifo()
    assert len(batch) == 20
    np.testing.assert_allclose(batch.accel_mps2, np.tile([0, 0, G], (20, 1)), atol=1e-3)
    np.testing.assert_allclose(batch.gyro_rads, np.tile([0.1, 0, 0], (20, 1)), atol=1e-3)
    sample = driver.read_sample()
    assert sample.accel_mps2[2] == pytest.approx(G, abs=1e-3) and sample.gyro_rads[0] == pytest.approx(0.1, abs=1e-3)


def test_a_driver_that_does_not_wait_streams_after_the_reset_and_the_start_up():
    clock = ManualClock()
    chip = Mpu6050Emulator(at_rest(), clock=clock, sensor_model=SensorModel.ideal())
    driver = Mpu6050(chip, clock=clock, sleep=clock.sleep, wait_for_reset=False)
    assert driver.waking and clock() == 0.0
    for at_s in (0.0995, 0.1005, 0.1595):  # resetting; awake, starting up; still starting up
        clock.advance(at_s - clock())
        assert len(driver.read_fifo()) == 0 and driver.waking
    clock.advance(0.001)  # 160.5 ms: configured, the FIFO started
    assert len(driver.read_fifo()) == 0 and not driver.waking
    clock.advance(0.010)
    batch = driver.read_fifo()
    assert len(batch) == 10 and batch.lost_samples == 0
    np.testing.assert_allclose(batch.accel_mps2, np.tile([0, 0, G], (10, 1)), atol=1e-3)


@pytest.mark.parametrize(
    ("options", "registers"),
    [
        ({"accel_range_g": 8, "gyro_range_dps": 1000, "dlpf_cfg": 0, "sample_rate_hz": 500.0}, (0, 0x10, 0x10, 15)),
        ({"accel_range_g": 16, "gyro_range_dps": 2000, "dlpf_cfg": 3, "sample_rate_hz": 200.0}, (3, 0x18, 0x18, 4)),
        ({"accel_range_g": 4, "gyro_range_dps": 500, "dlpf_cfg": 6, "sample_rate_hz": 1000.0}, (6, 0x08, 0x08, 0)),
    ],
)
def test_configure_writes_ranges_filter_and_divider(options, registers):
    clock, chip, driver = rig()
    driver.configure(**options)
    written = tuple(
        chip.register(r)
        for r in (Register.CONFIG, Register.GYRO_CONFIG, Register.ACCEL_CONFIG, Register.SMPLRT_DIV)
    )
    assert written == registers


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"sample_rate_hz": 300.0}, "333.3"),
        ({"sample_rate_hz": 2000.0, "dlpf_cfg": 0}, r"\[31.25, 1000\]"),
        ({"accel_range_g": 3}, "accel_range_g"),
        ({"gyro_range_dps": 300}, "gyro_range_dps"),
        ({"dlpf_cfg": 7}, "dlpf_cfg"),
        ({"fifo": False, "fifo_gyro": True}, "fifo_gyro"),
    ],
)
def test_configure_refuses_what_the_chip_cannot_do(options, message):
    clock, chip, driver = rig()
    with pytest.raises(Mpu6050ConfigError, match=message):
        driver.configure(**options)


@pytest.mark.parametrize("accel_range_g", [2, 4, 8, 16])
@pytest.mark.parametrize("gyro_range_dps", [250, 500, 1000, 2000])
def test_every_range_scales_to_si_units(accel_range_g, gyro_range_dps):
    fraction = np.array([0.5, -0.25, 0.125])
    force, rate = fraction * accel_range_g * G, np.radians(fraction * gyro_range_dps)
    clock, chip, driver = rig(constant(force, rate))
    driver.configure(accel_range_g=accel_range_g, gyro_range_dps=gyro_range_dps, fifo_gyro=True)
    clock.advance(0.0105)
    batch = driver.read_fifo()
    sample = driver.read_sample()
    for accel, gyro in ((batch.accel_mps2, batch.gyro_rads), (sample.accel_mps2, sample.gyro_rads)):
        np.testing.assert_allclose(
            accel, np.broadcast_to(force, np.shape(accel)), atol=accel_range_g * G / 32768
        )
        np.testing.assert_allclose(
            gyro, np.broadcast_to(rate, np.shape(gyro)), atol=math.radians(gyro_range_dps) / 32768
        )
    assert sample.temperature_c == pytest.approx(25.0, abs=1 / 340)


def test_readings_saturate_at_the_configured_range():
    clock, chip, driver = rig(constant([3 * G, -3 * G, 0.0], [0.0, 0.0, math.radians(600)]))
    driver.configure(accel_range_g=2, gyro_range_dps=500, fifo=False)
    sample = driver.read_sample()
    np.testing.assert_allclose(sample.accel_mps2[:2], [2 * G, -2 * G], rtol=1e-4)
    assert sample.gyro_rads[2] == pytest.approx(math.radians(32767 / 65.5), rel=1e-6)  # datasheet LSB/(°/s)


def test_read_sample_is_one_burst_and_never_torn_or_repeated():
    counts = np.array([0x01FF, 0x0200, -0x0101])  # consecutive samples differ in both bytes

    def truth(t):
        x = counts[(np.round(t * 1000).astype(int)) % 3] * G / 16384
        return np.column_stack([x, x, x]), np.zeros((len(t), 3))

    clock = ManualClock()
    bus = RecordingBus(Mpu6050Emulator(truth, clock=clock, sensor_model=SensorModel.ideal()))
    driver = Mpu6050(bus, clock=clock, sleep=clock.sleep)
    driver.configure(fifo=False)
    del bus.calls[:]
    seen = [driver.read_sample() for _ in range(30)]
    bursts = [args for name, args in bus.calls if name == "read_i2c_block_data"]
    assert all(args[1:] == (Register.INT_STATUS, 15) for args in bursts)
    assert {name for name, _ in bus.calls} == {"read_i2c_block_data"}
    raw = [round(s.accel_mps2[0] * 16384 / G) for s in seen]
    assert set(raw) <= set(counts.tolist())
    assert all(a != b for a, b in zip(raw, raw[1:], strict=False))  # each read waited for a new sample
    assert all(b.stamp_s > a.stamp_s for a, b in zip(seen, seen[1:], strict=False))


def test_fifo_reads_whole_packets_over_i2c_rdwr_beyond_32_bytes():
    clock = ManualClock()
    bus = RecordingBus(Mpu6050Emulator(at_rest(), clock=clock, sensor_model=SensorModel.ideal()))
    driver = Mpu6050(bus, clock=clock, sleep=clock.sleep)
    driver.configure(fifo_gyro=True)
    clock.advance(0.0025)
    del bus.calls[:]
    small = driver.read_fifo()  # 2 packets of 12 bytes
    clock.advance(0.010)
    large = driver.read_fifo()  # 10 packets, 120 bytes
    assert (len(small), len(large)) == (2, 10)
    fifo_reads = [
        (name, args) for name, args in bus.calls if name == "i2c_rdwr" or args[1] == Register.FIFO_R_W
    ]
    assert [name for name, _ in fifo_reads] == ["read_i2c_block_data", "i2c_rdwr"]
    np.testing.assert_allclose(large.accel_mps2, np.tile([0, 0, G], (10, 1)), atol=1e-3)
    np.testing.assert_array_equal(large.gyro_rads, np.zeros((10, 3)))


def test_accel_only_fifo_has_no_gyro_and_fifo_reads_need_the_fifo():
    clock, chip, driver = rig()
    clock.advance(0.0105)
    assert driver.read_fifo().gyro_rads is None
    driver.configure(fifo=False)
    with pytest.raises(Mpu6050ConfigError, match="fifo=True"):
        driver.read_fifo()


def test_a_slow_reader_overflows_the_fifo_which_is_reset_and_its_losses_counted():
    clock, chip, driver = rig()
    clock.advance(0.0005)
    delivered, lost = 0, 0
    for late_s in [0.01] * 20 + [0.35] + [0.01] * 20 + [0.1685] + [0.01] * 20:
        clock.advance(late_s)
        batch = driver.read_fifo()
        delivered += len(batch)
        lost += batch.lost_samples
        np.testing.assert_allclose(
            batch.accel_mps2, np.tile([0, 0, G], (len(batch), 1)), atol=1e-3
        )  # aligned
    produced = round((clock() - 0.16) / 1e-3)  # the FIFO started 160 ms in, after the reset and the start-up
    assert delivered + lost == pytest.approx(produced, abs=2)
    diagnostics = driver.diagnostics
    # 350 ms overflowed the chip; 168 ms (1008 bytes) left under 3 packets free.
    assert (diagnostics.fifo_overflows, diagnostics.lost_samples) == (2, lost)
    assert lost == pytest.approx(350 + 168, abs=5)


def test_each_read_says_how_full_it_found_the_fifo_and_the_config_how_long_the_fifo_holds():
    clock, chip, driver = rig()  # accelerometer only: 6-byte packets at 1 kHz
    assert driver.config.fifo_span_s == pytest.approx(0.170)  # 1024 // 6 packets, 1 ms each
    assert Mpu6050Config(fifo_gyro=True).fifo_span_s == pytest.approx(0.085)
    clock.advance(0.0205)
    batch = driver.read_fifo()
    assert batch.fifo_bytes == 6 * len(batch) == 6 * 20
    clock.advance(0.250)  # past the FIFO's span: found full, reset, nothing delivered
    full = driver.read_fifo()
    assert (len(full), full.fifo_bytes) == (0, 1024)
    assert full.lost_samples > 0


def test_a_fifo_that_fills_up_while_its_count_and_data_are_in_flight_is_reset_not_read():
    """The count said 100 packets, but the data read came 150 ms later (a reader held up on a
    loaded machine): the FIFO had filled and overwritten its oldest bytes, and the packets read
    straddled two samples, axes swapped (a line sensor read -9.2 m/s² of vibration live)."""
    clock, chip, driver = rig()

    class HeldUpDataRead:
        armed = False

        def __getattr__(self, name):
            return getattr(chip, name)

        def i2c_rdwr(self, *messages):
            if self.armed and bytes(messages[0]) == bytes([Register.FIFO_R_W]):
                self.armed = False
                clock.advance(0.150)
            return chip.i2c_rdwr(*messages)

    bus = HeldUpDataRead()
    driver = Mpu6050(bus, clock=clock, sleep=clock.sleep)
    clock.advance(0.010)
    driver.read_fifo()
    clock.advance(0.100)
    bus.armed = True
    held_up = driver.read_fifo()
    assert len(held_up) == 0 and held_up.lost_samples >= 100
    assert (driver.diagnostics.fifo_overflows, driver.diagnostics.fifo_resyncs) == (1, 1)
    clock.advance(0.010)
    after = driver.read_fifo()
    assert len(after) == 10
    np.testing.assert_allclose(after.accel_mps2, np.tile([0, 0, G], (10, 1)), atol=1e-3)  # aligned again


def test_an_overflow_from_before_a_reconfiguration_is_not_reported_after_it():
    clock, chip, driver = rig()
    clock.advance(0.3)  # the FIFO overflows, INT_STATUS latches FIFO_OFLOW
    driver.configure()
    clock.advance(0.0105)
    batch = driver.read_fifo()
    assert (len(batch), batch.lost_samples, driver.diagnostics.fifo_overflows) == (10, 0, 0)


def test_wrong_who_am_i_is_refused_before_anything_is_written():
    clock = ManualClock()
    bus = RecordingBus(Mpu6050Emulator(at_rest(), clock=clock, who_am_i=0x70))
    with pytest.raises(WrongDeviceError, match="MPU-6500.*not an MPU-6050.*FIFO size"):
        Mpu6050(bus, clock=clock, sleep=clock.sleep)
    assert bus.writes() == []
    with pytest.raises(WrongDeviceError, match="0x00.*no MPU6050"):
        Mpu6050(Mpu6050Emulator(at_rest(), clock=clock, who_am_i=0x00), clock=clock, sleep=clock.sleep)


def test_three_sensors_on_two_buses_read_their_own_signals():
    clock = ManualClock()
    forces = {("a", 0x68): [0, 0, G], ("a", 0x69): [0, G, 0], ("b", 0x68): [G, 0, 0]}
    chips = {
        key: Mpu6050Emulator(constant(f), address=key[1], clock=clock, sensor_model=SensorModel.ideal())
        for key, f in forces.items()
    }
    buses = {name: EmulatedBus([c for (n, _), c in chips.items() if n == name]) for name in "ab"}
    drivers = {key: Mpu6050(buses[key[0]], key[1], clock=clock, sleep=clock.sleep) for key in forces}
    for driver in drivers.values():  # each init waited 100 ms, overflowing the FIFOs started before
        driver.read_fifo()
    clock.advance(0.0105)
    for key, driver in drivers.items():
        np.testing.assert_allclose(driver.read_fifo().accel_mps2.mean(axis=0), forces[key], atol=1e-3)
    with pytest.raises(Mpu6050ConfigError, match="0x68 or 0x69"):
        Mpu6050(buses["a"], 0x6A, clock=clock, sleep=clock.sleep)


def test_close_releases_an_owned_bus_and_ends_the_driver():
    clock = ManualClock()
    chip = Mpu6050Emulator(at_rest(), clock=clock)
    with Mpu6050(None, bus_factory=chip.open, clock=clock, sleep=clock.sleep) as driver:
        pass
    with pytest.raises(OSError):
        chip.read_byte_data(0x68, Register.WHO_AM_I)  # the driver's bus was closed
    with pytest.raises(Mpu6050Error, match="closed"):
        driver.read_fifo()
