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

"""MPU6050 register map (RM-MPU-6000A rev 4.2): addresses, bits and reset values.

Only the registers the driver and the emulator use are named.  Both sides import these
constants, so a wrong address would show up as a failing known-answer test rather than
as two modules that agree with each other by accident.
"""

from __future__ import annotations

from enum import IntEnum, IntFlag


class Register(IntEnum):
    SMPLRT_DIV = 0x19
    CONFIG = 0x1A
    GYRO_CONFIG = 0x1B
    ACCEL_CONFIG = 0x1C
    FIFO_EN = 0x23
    INT_ENABLE = 0x38
    INT_STATUS = 0x3A
    ACCEL_XOUT_H = 0x3B
    TEMP_OUT_H = 0x41
    GYRO_XOUT_H = 0x43
    GYRO_ZOUT_L = 0x48
    USER_CTRL = 0x6A
    PWR_MGMT_1 = 0x6B
    FIFO_COUNT_H = 0x72
    FIFO_COUNT_L = 0x73
    FIFO_R_W = 0x74
    WHO_AM_I = 0x75


class PwrMgmt1(IntFlag):
    DEVICE_RESET = 0x80
    SLEEP = 0x40
    CLKSEL_PLL_XGYRO = 0x01
    CLKSEL_MASK = 0x07


class UserCtrl(IntFlag):
    FIFO_EN = 0x40
    FIFO_RESET = 0x04
    SIG_COND_RESET = 0x01


class FifoEnable(IntFlag):
    TEMP = 0x80
    XG = 0x40
    YG = 0x20
    ZG = 0x10
    ACCEL = 0x08
    GYRO = XG | YG | ZG


class Interrupt(IntFlag):
    """INT_ENABLE and INT_STATUS share this layout."""

    FIFO_OFLOW = 0x10
    DATA_RDY = 0x01


#: Registers whose power-on value is not zero (register map, section 3).
RESET_VALUES: dict[Register, int] = {
    Register.PWR_MGMT_1: PwrMgmt1.SLEEP,
    Register.WHO_AM_I: 0x68,
}

REGISTER_COUNT = 0x80
MPU6050_WHO_AM_I = 0x68
#: Parts answering on the same bus with another WHO_AM_I (values from the Linux
#: inv_mpu6050 driver); their register maps differ in places that matter here.
KNOWN_RELATIVES: dict[int, str] = {
    0x70: "MPU-6500",
    0x71: "MPU-9250",
    0x73: "MPU-9255",
    0x74: "MPU-6515",
    0x78: "MPU-6880",
    0x98: "ICM-20689",
    0xA6: "ICM-20609",
    0xA9: "IAM-20680",
    0xAF: "ICM-20608",
    0x11: "ICM-20600",
    0x12: "ICM-20602",
    0x20: "ICM-20690",
}

#: Bytes of the burst INT_STATUS .. GYRO_ZOUT_L read by one ``read_sample``.
SAMPLE_BURST_LENGTH = Register.GYRO_ZOUT_L - Register.INT_STATUS + 1
FIFO_SIZE_BYTES = 1024
BYTES_PER_AXIS_TRIPLE = 6
#: The datasheet's wait after DEVICE_RESET before the chip answers again.
RESET_SETTLE_S = 0.100
#: What the kernel's inv_mpu6050 waits after waking a sensor before it takes its samples
#: (INV_MPU6050_ACCEL_STARTUP_TIME, INV_MPU6050_GYRO_STARTUP_TIME): the outputs settle meanwhile.
ACCEL_STARTUP_S = 0.020
GYRO_STARTUP_S = 0.060
#: Temperature (°C) = TEMP_OUT / 340 + 36.53 (register map, registers 65-66).
TEMP_LSB_PER_DEGC = 340.0
TEMP_OFFSET_DEGC = 36.53
#: Rates of the internal sample clock that SMPLRT_DIV divides.
ACCEL_OUTPUT_RATE_HZ = 1000.0
GYRO_OUTPUT_RATE_UNFILTERED_HZ = 8000.0
