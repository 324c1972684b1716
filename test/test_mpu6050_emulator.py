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

"""The emulator behaves like the register map says, seen through smbus2's methods only."""

import errno

import numpy as np
import pytest
from smbus2 import i2c_msg

from hvtir_vibration.mpu6050 import (
    EmulatedBus,
    ManualClock,
    Mpu6050ConfigError,
    Mpu6050Emulator,
    SensorModel,
    at_rest,
)
from hvtir_vibration.mpu6050.registers import (
    ACCEL_STARTUP_S,
    GYRO_STARTUP_S,
    FifoEnable,
    Interrupt,
    PwrMgmt1,
    Register,
    UserCtrl,
)

ADDR = 0x68


def awake_chip(truth=None, **kwargs):
    clock = ManualClock()
    chip = Mpu6050Emulator(truth or at_rest(), clock=clock, sensor_model=SensorModel.ideal(), **kwargs)
    chip.write_byte_data(ADDR, Register.PWR_MGMT_1, PwrMgmt1.CLKSEL_PLL_XGYRO)
    clock.advance(GYRO_STARTUP_S)  # its outputs settled
    chip.write_byte_data(ADDR, Register.CONFIG, 3)  # DLPF on: 1 kHz internal rate, not 8 kHz
    return clock, chip


def start_fifo(chip):
    chip.write_byte_data(ADDR, Register.INT_ENABLE, Interrupt.FIFO_OFLOW | Interrupt.DATA_RDY)
    chip.write_byte_data(ADDR, Register.USER_CTRL, UserCtrl.FIFO_EN)
    chip.write_byte_data(ADDR, Register.FIFO_EN, FifoEnable.ACCEL)


def fifo_count(chip):
    high, low = chip.read_i2c_block_data(ADDR, Register.FIFO_COUNT_H, 2)
    return high << 8 | low


def test_power_on_state_is_asleep_with_who_am_i_and_no_samples():
    clock = ManualClock()
    chip = Mpu6050Emulator(at_rest(), clock=clock)
    assert chip.read_byte_data(ADDR, Register.PWR_MGMT_1) == 0x40
    assert chip.read_byte_data(ADDR, Register.WHO_AM_I) == 0x68
    clock.advance(1.0)
    assert chip.read_i2c_block_data(ADDR, Register.ACCEL_XOUT_H, 6) == [0] * 6


def test_device_reset_self_clears_and_the_chip_ignores_the_bus_for_100_ms():
    clock, chip = awake_chip()
    chip.write_byte_data(ADDR, Register.CONFIG, 5)
    chip.write_byte_data(ADDR, Register.PWR_MGMT_1, PwrMgmt1.DEVICE_RESET)  # all registers back
    clock.advance(0.05)
    with pytest.raises(OSError) as caught:
        chip.read_byte_data(ADDR, Register.PWR_MGMT_1)
    assert caught.value.errno == errno.EREMOTEIO
    clock.advance(0.05)
    assert chip.read_byte_data(ADDR, Register.PWR_MGMT_1) == 0x40  # reset bit cleared, asleep
    assert chip.read_byte_data(ADDR, Register.CONFIG) == 0


def test_int_status_clears_on_read():
    clock, chip = awake_chip()
    chip.write_byte_data(ADDR, Register.INT_ENABLE, Interrupt.DATA_RDY)
    clock.advance(0.0105)
    assert chip.read_byte_data(ADDR, Register.INT_STATUS) & Interrupt.DATA_RDY
    assert chip.read_byte_data(ADDR, Register.INT_STATUS) == 0


def test_fifo_count_low_byte_is_latched_by_reading_the_high_byte():
    clock, chip = awake_chip()
    start_fifo(chip)
    clock.advance(0.05)  # 50 packets = 300 bytes = 0x012C
    assert chip.read_byte_data(ADDR, Register.FIFO_COUNT_H) == 0x01
    clock.advance(0.01)  # 60 more bytes arrive before the low byte is read
    assert chip.read_byte_data(ADDR, Register.FIFO_COUNT_L) == 0x2C
    assert fifo_count(chip) == 360


def test_outputs_read_zero_for_the_sensors_start_up_after_a_wake():
    clock = ManualClock()
    chip = Mpu6050Emulator(lambda t: (np.tile([0.0, 0.0, 9.80665], (len(t), 1)), np.tile([0.1, 0.0, 0.0], (len(t), 1))),
                           clock=clock, sensor_model=SensorModel.ideal())
    chip.write_byte_data(ADDR, Register.PWR_MGMT_1, PwrMgmt1.CLKSEL_PLL_XGYRO)

    def accel_z_gyro_x():
        burst = bytes(chip.read_i2c_block_data(ADDR, Register.ACCEL_XOUT_H, 14))
        words = np.frombuffer(burst, dtype=">i2")
        return int(words[2]), int(words[4])

    clock.advance(ACCEL_STARTUP_S - 0.0005)
    assert accel_z_gyro_x() == (0, 0)
    clock.advance(0.001)
    assert accel_z_gyro_x() == (16384, 0)  # 1 g at ±2 g; the gyro still starting up
    clock.advance(GYRO_STARTUP_S - ACCEL_STARTUP_S)
    assert accel_z_gyro_x() == (16384, round(np.degrees(0.1) * 131))  # 131 LSB per °/s at ±250 °/s


def test_block_reads_stop_at_32_bytes_and_i2c_rdwr_reads_more():
    clock, chip = awake_chip()
    start_fifo(chip)
    clock.advance(0.0205)
    with pytest.raises(ValueError):
        chip.read_i2c_block_data(ADDR, Register.FIFO_R_W, 33)
    pointer, data = i2c_msg.write(ADDR, [Register.FIFO_R_W]), i2c_msg.read(ADDR, 120)
    chip.i2c_rdwr(pointer, data)
    words = np.frombuffer(bytes(data), dtype=">i2").reshape(20, 3)
    assert np.all(words == [0, 0, 16384])  # 1 g on +z at ±2 g
    assert fifo_count(chip) == 0


def test_burst_reads_auto_increment_except_at_fifo_r_w():
    clock, chip = awake_chip()
    start_fifo(chip)
    clock.advance(0.0025)
    burst = chip.read_i2c_block_data(ADDR, Register.ACCEL_XOUT_H, 6)
    singles = [chip.read_byte_data(ADDR, Register.ACCEL_XOUT_H + i) for i in range(6)]
    assert burst == singles == [0, 0, 0, 0, 0x40, 0x00]
    drained = chip.read_i2c_block_data(ADDR, Register.FIFO_R_W, 12)
    assert drained == [0, 0, 0, 0, 0x40, 0] * 2
    assert fifo_count(chip) == 0


def test_single_byte_reads_straddling_a_sample_tear_the_value():
    """Why the driver bursts: high byte of one sample, low byte of the next."""
    counts = np.array([0x01FF, 0x0200])  # consecutive samples differing in both bytes

    def truth(t):
        x = counts[(np.round(t * 1000).astype(int) - 1) % 2] * 9.80665 / 16384
        return np.column_stack([x, 0 * x, 0 * x]), np.zeros((len(t), 3))

    clock, chip = awake_chip(truth)
    clock.advance(0.0015)  # sample 1 (0x01FF) in the registers
    high = chip.read_byte_data(ADDR, Register.ACCEL_XOUT_H)
    clock.advance(0.001)  # sample 2 (0x0200) replaces it
    low = chip.read_byte_data(ADDR, Register.ACCEL_XOUT_H + 1)
    assert high << 8 | low == 0x0100  # neither sample
    assert chip.read_i2c_block_data(ADDR, Register.ACCEL_XOUT_H, 2) == [0x02, 0x00]


def test_fifo_overflows_at_1024_bytes_losing_packet_alignment():
    clock, chip = awake_chip()
    start_fifo(chip)
    clock.advance(0.2005)  # 200 packets of 6 bytes > 1024
    assert fifo_count(chip) == 1024
    assert chip.read_byte_data(ADDR, Register.INT_STATUS) & Interrupt.FIFO_OFLOW
    # 1200 bytes written, the oldest 176 overwritten: 176 = 29 * 6 + 2, so the FIFO now
    # starts 2 bytes into a packet, with the z high byte.
    assert chip.read_i2c_block_data(ADDR, Register.FIFO_R_W, 6) == [0, 0, 0x40, 0, 0, 0]


def test_fifo_reset_acts_only_while_fifo_en_is_written_zero():
    clock, chip = awake_chip()
    start_fifo(chip)
    clock.advance(0.0105)
    chip.write_byte_data(ADDR, Register.USER_CTRL, UserCtrl.FIFO_EN | UserCtrl.FIFO_RESET)
    assert fifo_count(chip) == 60
    chip.write_byte_data(ADDR, Register.USER_CTRL, UserCtrl.FIFO_RESET)
    assert fifo_count(chip) == 0
    assert chip.read_byte_data(ADDR, Register.USER_CTRL) == 0  # FIFO_RESET self-clears


@pytest.mark.parametrize("rate_error", [-0.01, 0.0, 0.01])
def test_the_sample_clock_runs_at_the_rate_error(rate_error):
    clock, chip = awake_chip(rate_error=rate_error)
    chip.write_byte_data(ADDR, Register.SMPLRT_DIV, 9)  # 100 Hz
    start_fifo(chip)
    clock.advance(1.5)  # 150 packets fit in the FIFO
    assert fifo_count(chip) // 6 == pytest.approx(150 * (1 + rate_error), abs=1)
    assert chip.sample_period_s == pytest.approx(0.01 / (1 + rate_error))


def test_injected_faults_fail_transactions_without_touching_registers():
    clock, chip = awake_chip()
    chip.inject_fault(errno.ETIMEDOUT, count=2, after=1)
    chip.write_byte_data(ADDR, Register.CONFIG, 1)
    for _ in range(2):
        with pytest.raises(OSError) as caught:
            chip.write_byte_data(ADDR, Register.CONFIG, 6)
        assert caught.value.errno == errno.ETIMEDOUT
    assert chip.read_byte_data(ADDR, Register.CONFIG) == 1


def test_spontaneous_reset_and_wrong_who_am_i():
    clock, chip = awake_chip(who_am_i=0x70)
    chip.reset_spontaneously()
    assert chip.read_byte_data(ADDR, Register.PWR_MGMT_1) == 0x40
    assert chip.read_byte_data(ADDR, Register.WHO_AM_I) == 0x70


def test_bus_routes_by_address_and_nacks_absent_devices():
    clock = ManualClock()
    left = Mpu6050Emulator(at_rest(), address=0x68, clock=clock, who_am_i=0x68)
    right = Mpu6050Emulator(at_rest(), address=0x69, clock=clock, who_am_i=0x71)
    bus = EmulatedBus([left, right])
    assert bus.read_byte_data(0x69, Register.WHO_AM_I) == 0x71
    assert bus.read_byte_data(0x68, Register.WHO_AM_I) == 0x68
    with pytest.raises(OSError) as caught:
        bus.read_byte_data(0x6A, Register.WHO_AM_I)
    assert caught.value.errno == errno.EREMOTEIO
    with pytest.raises(Mpu6050ConfigError, match="0x68"):
        EmulatedBus([left, Mpu6050Emulator(at_rest(), clock=clock)])


def test_a_closed_bus_fails_until_reopened():
    clock, chip = awake_chip()
    chip.close()
    with pytest.raises(OSError) as caught:
        chip.read_byte_data(ADDR, Register.WHO_AM_I)
    assert caught.value.errno == errno.EBADF
    assert chip.open().read_byte_data(ADDR, Register.WHO_AM_I) == 0x68


def test_a_bus_with_a_clock_holds_each_transfer_for_its_wire_time():
    clock = ManualClock()
    chip = Mpu6050Emulator(at_rest(), clock=clock)
    bus = EmulatedBus([chip], bus_hz=400e3, sleep=clock.sleep)
    bus.read_byte_data(ADDR, Register.WHO_AM_I)
    assert clock() == pytest.approx(4 * 9 / 400e3)  # address, register, address, data: 9 bits a byte
    bus.read_i2c_block_data(ADDR, Register.ACCEL_XOUT_H, 6)
    assert clock() == pytest.approx((4 + 9) * 9 / 400e3)
    start = clock()
    pointer, data = i2c_msg.write(ADDR, [Register.FIFO_R_W]), i2c_msg.read(ADDR, 60)
    bus.i2c_rdwr(pointer, data)
    assert clock() - start == pytest.approx((2 + 61) * 9 / 400e3)  # ten accel samples: 1.4 ms at 400 kHz
    with pytest.raises(Mpu6050ConfigError, match="bus clock"):
        EmulatedBus([chip], bus_hz=-1.0)
