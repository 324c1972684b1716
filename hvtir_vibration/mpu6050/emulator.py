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

"""A register-level MPU6050 that plugs in where an ``smbus2.SMBus`` goes.

It keeps the registers with their power-on values and side effects (asleep after power-on,
self-clearing DEVICE_RESET and FIFO_RESET, INT_STATUS cleared on read, FIFO_COUNT latched
by reading its high byte), a sample clock that runs ``rate_error`` off nominal while the
chip is awake, outputs that read 0 for the sensors' start-up after a wake (20 ms accel, 60 ms
gyro; what silicon gives then is unspecified, and zeros make a sample taken too early plain),
and a 1024-byte FIFO that overflows like the chip's: the oldest bytes are overwritten, so
packet boundaries are lost until the FIFO is reset.  Burst reads
auto-increment the register pointer, except at FIFO_R_W, which they drain.

The signal is a callable of time (``truth``) in the sensor frame, passed through the
datasheet :class:`~hvtir_vibration.mpu6050.sensor_model.SensorModel` at the chip's
internal rate (1 kHz, 8 kHz for the gyro with DLPF_CFG 0) and decimated by SMPLRT_DIV.
Simplification: with DLPF_CFG 0 the accelerometer is modelled at 8 kHz too rather than held
at its 1 kHz output rate.  Samples are produced lazily, up to the clock's time at each bus
transaction, so an injected :class:`~hvtir_vibration.mpu6050.clock.ManualClock` makes
every run exact and instant.

Faults are injected per transaction: :meth:`Mpu6050Emulator.inject_fault` makes the next
transactions fail with an ``OSError`` (121 NACK, 5 I/O error, 110 timeout) before they
touch any register; :meth:`Mpu6050Emulator.reset_spontaneously` is a brown-out; a wrong
``who_am_i`` impersonates a relative.  Several chips share one bus through
:class:`EmulatedBus`.
"""

from __future__ import annotations

import abc
import ctypes
import errno
import math
import os
import time
from collections import deque
from collections.abc import Callable, Iterable

from typing import TYPE_CHECKING

import numpy as np

from hvtir_vibration.arrays import CountArray, FloatArray
from hvtir_vibration.mounting import Mounting
from hvtir_vibration.mpu6050.errors import Mpu6050ConfigError
from hvtir_vibration.mpu6050.link import I2C_M_RD, I2C_SMBUS_BLOCK_MAX
from hvtir_vibration.mpu6050.ranges import STANDARD_GRAVITY_MPS2, accel_range_from_bits, gyro_range_from_bits
from hvtir_vibration.mpu6050.registers import (
    ACCEL_OUTPUT_RATE_HZ,
    ACCEL_STARTUP_S,
    FIFO_SIZE_BYTES,
    GYRO_OUTPUT_RATE_UNFILTERED_HZ,
    GYRO_STARTUP_S,
    MPU6050_WHO_AM_I,
    REGISTER_COUNT,
    RESET_SETTLE_S,
    RESET_VALUES,
    FifoEnable,
    Interrupt,
    PwrMgmt1,
    Register,
    UserCtrl,
)
from hvtir_vibration.mpu6050.sensor_model import ChipSettings, SensorModel, SignalChain

if TYPE_CHECKING:
    from smbus2 import i2c_msg

#: t (K,) in s -> (specific force (K, 3) in m/s², angular rate (K, 3) in rad/s), sensor frame.
Truth = Callable[[FloatArray], tuple[FloatArray, FloatArray]]

_READ_ONLY = frozenset(range(Register.INT_STATUS, Register.GYRO_ZOUT_L + 1)) | {
    Register.FIFO_COUNT_H,
    Register.FIFO_COUNT_L,
    Register.WHO_AM_I,
}
_SAMPLING_REGISTERS = frozenset(
    {Register.SMPLRT_DIV, Register.CONFIG, Register.GYRO_CONFIG, Register.ACCEL_CONFIG}
)
_FIFO_GYRO_AXES = ((FifoEnable.XG, 0), (FifoEnable.YG, 1), (FifoEnable.ZG, 2))


def at_rest(mounting: Mounting | None = None) -> Truth:
    """A still sensor: gravity's reaction (1 g up) in the sensor frame, no rotation."""
    up_mps2 = (mounting or Mounting.up_axis("+z")).up_in_sensor * STANDARD_GRAVITY_MPS2

    def truth(t: FloatArray) -> tuple[FloatArray, FloatArray]:
        count = len(t)
        return np.tile(up_mps2, (count, 1)), np.zeros((count, 3))

    return truth


def _bus_error(code: int, detail: str = "") -> OSError:
    return OSError(code, os.strerror(code) + (f" ({detail})" if detail else ""))


#: Bits on the wire per byte: 8 data bits and the acknowledge.
I2C_BITS_PER_BYTE = 9


class _SmbusMethods(abc.ABC):
    """The ``smbus2.SMBus`` methods the driver uses, on top of :meth:`_chip_at`.

    With a ``bus_hz`` > 0 each transfer also takes the time its bytes take on the wire at
    that clock (address, register and data bytes, 9 bits each), slept while the caller
    waits, as the kernel's I2C ioctl blocks: on a robot a FIFO read of 10 samples at
    400 kHz takes about 1.6 ms, and whatever thread reads holds still meanwhile.
    """

    _closed = False
    bus_hz = 0.0  # 0: transfers take no time
    _bus_sleep: Callable[[float], None] = staticmethod(time.sleep)

    def _hold_bus(self, wire_bytes: int) -> None:
        if self.bus_hz > 0.0:
            self._bus_sleep(I2C_BITS_PER_BYTE * wire_bytes / self.bus_hz)

    @abc.abstractmethod
    def _chip_at(self, address: int) -> Mpu6050Emulator:
        """The chip answering at ``address``; an ``OSError`` (NACK) when none does."""

    def _begin(self, address: int) -> Mpu6050Emulator:
        if self._closed:
            raise _bus_error(errno.EBADF, "emulated bus is closed")
        chip = self._chip_at(address)
        chip.begin_transaction()
        return chip

    def read_byte_data(self, i2c_addr: int, register: int, force: bool | None = None) -> int:
        chip = self._begin(i2c_addr)
        chip.point_at(register)
        value = chip.read(1)[0]
        self._hold_bus(4)  # address, register, address, data
        return value

    def write_byte_data(self, i2c_addr: int, register: int, value: int, force: bool | None = None) -> None:
        chip = self._begin(i2c_addr)
        chip.point_at(register)
        chip.write(bytes([value & 0xFF]))
        self._hold_bus(3)

    def read_i2c_block_data(
        self, i2c_addr: int, register: int, length: int, force: bool | None = None
    ) -> list[int]:
        if length > I2C_SMBUS_BLOCK_MAX:
            raise ValueError(f"Desired block length over {I2C_SMBUS_BLOCK_MAX} bytes")
        chip = self._begin(i2c_addr)
        chip.point_at(register)
        data = list(chip.read(length))
        self._hold_bus(3 + length)
        return data

    def write_i2c_block_data(
        self, i2c_addr: int, register: int, data: Iterable[int], force: bool | None = None
    ) -> None:
        payload = bytes(data)
        if len(payload) > I2C_SMBUS_BLOCK_MAX:
            raise ValueError(f"Data length cannot exceed {I2C_SMBUS_BLOCK_MAX} bytes")
        chip = self._begin(i2c_addr)
        chip.point_at(register)
        chip.write(payload)
        self._hold_bus(2 + len(payload))

    def i2c_rdwr(self, *i2c_msgs: i2c_msg) -> None:
        """Combined transfer: a write sets the register pointer (first byte) and writes the rest."""
        chips = {address: self._begin(address) for address in dict.fromkeys(m.addr for m in i2c_msgs)}
        for message in i2c_msgs:
            chip = chips[message.addr]
            if message.flags & I2C_M_RD:
                ctypes.memmove(message.buf, chip.read(message.len), message.len)
            else:
                payload = bytes(message)
                if payload:
                    chip.point_at(payload[0])
                    chip.write(payload[1:])
        self._hold_bus(sum(1 + m.len for m in i2c_msgs))

    def close(self) -> None:
        self._closed = True

    def open(self) -> _SmbusMethods:
        """Reopen after :meth:`close` (what a ``bus_factory`` does): returns this bus."""
        self._closed = False
        return self


class Mpu6050Emulator(_SmbusMethods):
    """One emulated chip; also usable directly as the bus it sits on."""

    def __init__(
        self,
        truth: Truth,
        *,
        address: int = 0x68,
        clock: Callable[[], float] = time.monotonic,
        rate_error: float = 0.0,
        sensor_model: SensorModel | None = None,
        seed: int | np.random.Generator | None = None,
        who_am_i: int = MPU6050_WHO_AM_I,
    ):
        if not -0.1 < rate_error < 0.1:
            raise Mpu6050ConfigError(
                f"emulator rate_error must be a fraction within ±0.1, got {rate_error!r}"
            )
        self.address = int(address)
        self.rate_error = float(rate_error)
        self.sensor_model = sensor_model or SensorModel()
        self._truth = truth
        self._clock = clock
        self._rng = np.random.default_rng(seed)
        self._who_am_i = int(who_am_i)
        self._faults: deque[int | None] = deque()  # None: let that transaction through
        self.transactions = 0
        #: CPU (s, this thread) spent making samples: what the silicon does, not the driver or
        #: the bus, so a dry run can tell the suite's own CPU from the emulation's
        self.sampling_cpu_s = 0.0
        self._power_on(self._clock(), busy_s=0.0)

    # -- fault injection and ground truth ------------------------------------------------

    def inject_fault(self, code: int = errno.EREMOTEIO, count: int = 1, *, after: int = 0) -> None:
        """Let ``after`` transactions pass, then fail ``count`` with ``OSError(code)``, touching nothing."""
        self._faults.extend([None] * int(after) + [int(code)] * int(count))

    def reset_spontaneously(self) -> None:
        """A brown-out: every register back to its power-on value, chip asleep, FIFO empty."""
        self._power_on(self._clock(), busy_s=0.0)

    @property
    def sample_period_s(self) -> float:
        """The true period of the output samples, rate error included."""
        return (self._regs[Register.SMPLRT_DIV] + 1) / self._true_internal_rate_hz()

    def fifo_sample_times_s(self, count: int) -> FloatArray:
        """True times of the first ``count`` samples pushed into the FIFO since its last reset."""
        if self._fifo_first_time_s is None:
            return np.empty(0)
        return self._fifo_first_time_s + self.sample_period_s * np.arange(count, dtype=float)

    def register(self, register: int) -> int:
        """A register's stored value, read without side effects (for tests and diagnostics)."""
        return self._regs[register]

    # -- the bus side ---------------------------------------------------------------------

    def _chip_at(self, address: int) -> Mpu6050Emulator:
        if address != self.address:
            raise _bus_error(errno.EREMOTEIO, f"no device at 0x{address:02x}")
        return self

    def begin_transaction(self) -> None:
        now = self._clock()
        self.transactions += 1
        code = self._faults.popleft() if self._faults else None
        if code is not None:
            raise _bus_error(code, "injected")
        if now < self._busy_until_s:
            raise _bus_error(errno.EREMOTEIO, "chip still resetting")
        started = time.thread_time()
        self._advance(now)
        self.sampling_cpu_s += time.thread_time() - started

    def point_at(self, register: int) -> None:
        self._pointer = register % REGISTER_COUNT

    def read(self, length: int) -> bytes:
        out = bytearray()
        while len(out) < length:
            if self._pointer == Register.FIFO_R_W:
                out += self._pop_fifo(length - len(out))
                break
            out.append(self._read_register(self._pointer))
            self._pointer = (self._pointer + 1) % REGISTER_COUNT
        return bytes(out)

    def write(self, payload: bytes) -> None:
        for value in payload:
            self._write_register(self._pointer, value)
            if self._pointer != Register.FIFO_R_W:
                self._pointer = (self._pointer + 1) % REGISTER_COUNT

    # -- registers ------------------------------------------------------------------------

    def _power_on(self, now_s: float, *, busy_s: float) -> None:
        self._regs = bytearray(REGISTER_COUNT)
        for register, value in RESET_VALUES.items():
            self._regs[register] = value
        self._regs[Register.WHO_AM_I] = self._who_am_i
        self._pointer = 0
        self._fifo = bytearray()
        self._fifo_count_latch = 0
        self._fifo_last_byte = 0
        self._fifo_first_time_s: float | None = None
        self._busy_until_s = now_s + busy_s
        self._woke_s = math.inf  # asleep: nothing has started up
        self._restart_sampling(now_s)

    def _read_register(self, register: int) -> int:
        if register == Register.INT_STATUS:
            value = self._regs[register]
            self._regs[register] = 0
            return value
        if register == Register.FIFO_COUNT_H:
            self._fifo_count_latch = len(self._fifo)
            return self._fifo_count_latch >> 8
        if register == Register.FIFO_COUNT_L:
            return self._fifo_count_latch & 0xFF
        return self._regs[register]

    def _write_register(self, register: int, value: int) -> None:
        now = self._clock()
        if register in _READ_ONLY or register == Register.FIFO_R_W:
            return
        if register == Register.PWR_MGMT_1:
            if value & PwrMgmt1.DEVICE_RESET:
                self._power_on(now, busy_s=RESET_SETTLE_S)
                return
            was_asleep = self._asleep
            self._regs[register] = value
            if was_asleep and not self._asleep:
                self._woke_s = now
                self._restart_sampling(now)
            return
        if register == Register.USER_CTRL:
            # FIFO_RESET only acts while FIFO_EN is written 0 (register map, register 106).
            if value & UserCtrl.FIFO_RESET and not value & UserCtrl.FIFO_EN:
                self._fifo.clear()
                self._fifo_count_latch = 0
                self._fifo_first_time_s = None
            self._regs[register] = value & ~(UserCtrl.FIFO_RESET | UserCtrl.SIG_COND_RESET)
            return
        self._regs[register] = value
        if register in _SAMPLING_REGISTERS:
            self._restart_sampling(now)

    # -- the sample clock -----------------------------------------------------------------

    @property
    def _asleep(self) -> bool:
        return bool(self._regs[Register.PWR_MGMT_1] & PwrMgmt1.SLEEP)

    def _internal_rate_hz(self) -> float:
        unfiltered = self._regs[Register.CONFIG] & 0x7 in (0, 7)
        return GYRO_OUTPUT_RATE_UNFILTERED_HZ if unfiltered else ACCEL_OUTPUT_RATE_HZ

    def _true_internal_rate_hz(self) -> float:
        return self._internal_rate_hz() * (1.0 + self.rate_error)

    def _restart_sampling(self, now_s: float) -> None:
        settings = ChipSettings(
            accel_range_g=accel_range_from_bits(self._regs[Register.ACCEL_CONFIG]),
            gyro_range_dps=gyro_range_from_bits(self._regs[Register.GYRO_CONFIG]),
            dlpf_cfg=min(self._regs[Register.CONFIG] & 0x7, 6),
        )
        # The DLPF runs on the chip's own ticks, so it is designed at the nominal rate.
        self._chain = SignalChain(self.sensor_model, settings, self._internal_rate_hz(), self._rng)
        self._origin_s = now_s
        self._ticks = 0

    def _advance(self, now_s: float) -> None:
        if self._asleep:
            self._origin_s, self._ticks = now_s, 0  # the sample clock stands still
            return
        rate = self._true_internal_rate_hz()
        due = math.floor((now_s - self._origin_s) * rate)
        if due <= self._ticks:
            return
        ticks = np.arange(self._ticks + 1, due + 1)
        self._ticks = due
        t = self._origin_s + ticks / rate
        force, angular_rate = self._truth(t)
        accel, gyro = self._chain.counts(force, angular_rate)
        accel[t < self._woke_s + ACCEL_STARTUP_S] = 0
        gyro[t < self._woke_s + GYRO_STARTUP_S] = 0
        kept = ticks % (self._regs[Register.SMPLRT_DIV] + 1) == 0
        if not kept.any():
            return
        accel, gyro, t = accel[kept], gyro[kept], t[kept]
        temperature = np.full((len(t), 1), self._chain.temperature_count(), dtype=np.int16)
        latest = np.concatenate([accel[-1], temperature[-1], gyro[-1]]).astype(">i2").tobytes()
        self._regs[Register.ACCEL_XOUT_H : Register.GYRO_ZOUT_L + 1] = latest
        if self._regs[Register.INT_ENABLE] & Interrupt.DATA_RDY:
            self._regs[Register.INT_STATUS] |= Interrupt.DATA_RDY
        if self._regs[Register.USER_CTRL] & UserCtrl.FIFO_EN:
            self._push_fifo(accel, temperature, gyro, t[0])

    # -- the FIFO -------------------------------------------------------------------------

    def _push_fifo(
        self, accel: CountArray, temperature: CountArray, gyro: CountArray, first_s: float
    ) -> None:
        enabled = self._regs[Register.FIFO_EN]
        columns = []  # in register order, as the chip writes them
        if enabled & FifoEnable.ACCEL:
            columns.append(accel)
        if enabled & FifoEnable.TEMP:
            columns.append(temperature)
        columns += [gyro[:, [axis]] for flag, axis in _FIFO_GYRO_AXES if enabled & flag]
        if not columns:
            return
        if self._fifo_first_time_s is None:
            self._fifo_first_time_s = first_s
        self._fifo += np.hstack(columns).astype(">i2").tobytes()
        excess = len(self._fifo) - FIFO_SIZE_BYTES
        if excess > 0:
            del self._fifo[:excess]
            if self._regs[Register.INT_ENABLE] & Interrupt.FIFO_OFLOW:
                self._regs[Register.INT_STATUS] |= Interrupt.FIFO_OFLOW

    def _pop_fifo(self, length: int) -> bytes:
        taken = bytes(self._fifo[:length])
        del self._fifo[:length]
        if taken:
            self._fifo_last_byte = taken[-1]
        # Reading an empty FIFO repeats the last byte read (register map, FIFO_R_W).
        return taken + bytes([self._fifo_last_byte]) * (length - len(taken))


class EmulatedBus(_SmbusMethods):
    """One I2C bus carrying several emulated chips, routed by address; ``bus_hz`` > 0: transfers take their time."""

    def __init__(self, chips: Iterable[Mpu6050Emulator], *, bus_hz: float = 0.0,
                 sleep: Callable[[float], None] = time.sleep):
        if not (math.isfinite(bus_hz) and bus_hz >= 0.0):
            raise Mpu6050ConfigError(f"emulated bus clock must be >= 0 Hz, got {bus_hz!r}")
        self.bus_hz = float(bus_hz)
        self._bus_sleep = sleep
        self._chips: dict[int, Mpu6050Emulator] = {}
        for chip in chips:
            if chip.address in self._chips:
                raise Mpu6050ConfigError(f"two emulated chips share I2C address 0x{chip.address:02x}")
            self._chips[chip.address] = chip

    def _chip_at(self, address: int) -> Mpu6050Emulator:
        try:
            return self._chips[address]
        except KeyError:
            raise _bus_error(errno.EREMOTEIO, f"no device at 0x{address:02x}") from None
