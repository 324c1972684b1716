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

"""One chip's I2C link: transfers with retry, backoff and bus reopening, faults counted.

Errors from Linux's i2c-dev come as ``OSError``: 121 (EREMOTEIO, no ACK), 5 (EIO, arbitration
lost or a stuck bus) and 110 (ETIMEDOUT, clock stretched too long).  A failed transfer is
retried after 1, 2, 4 ... times ``backoff_s``; when all retries fail and a ``bus_factory``
was given, the bus is closed, opened afresh and the retries run once more.  Only then
does the caller see :class:`~hvtir_vibration.mpu6050.errors.Mpu6050BusError`.

Transfers that change state as they go (draining the FIFO) are never repeated: they raise
:class:`TransferInterrupted` at the first failure, for the driver to resynchronise.
"""

from __future__ import annotations

import contextlib
import errno
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Protocol, TypeVar

from hvtir_vibration.mpu6050.errors import Mpu6050BusError

if TYPE_CHECKING:
    from smbus2 import i2c_msg

T = TypeVar("T")
#: The longest SMBus block transfer (linux/i2c.h, smbus2's ``I2C_SMBUS_BLOCK_MAX``).
I2C_SMBUS_BLOCK_MAX = 32
#: The read flag of an ``i2c_msg`` (linux/i2c.h ``I2C_M_RD``).
I2C_M_RD = 0x0001


class SmbusLike(Protocol):
    """The subset of ``smbus2.SMBus`` the driver uses."""

    def read_i2c_block_data(
        self, i2c_addr: int, register: int, length: int, force: bool | None = None
    ) -> list[int]: ...

    def write_byte_data(
        self, i2c_addr: int, register: int, value: int, force: bool | None = None
    ) -> None: ...

    def i2c_rdwr(self, *i2c_msgs: i2c_msg) -> None: ...

    def close(self) -> None: ...


class _NoBus:
    """The bus of a link whose reopen failed: each transfer fails as on a bus that is not there.

    A closed ``smbus2.SMBus`` raises TypeError instead, which no retry took for a bus fault: the
    bus reader ended, and every chip on the bus stayed silent once the adapter came back.  An
    ``OSError`` here is retried, and the link's next round of retries opens the bus again.
    """

    def __init__(self, reason: str):
        self._reason = reason

    def _absent(self) -> OSError:
        return OSError(errno.ENODEV, f"no I2C bus: {self._reason}")

    def read_i2c_block_data(self, i2c_addr: int, register: int, length: int, force: bool | None = None) -> list[int]:
        raise self._absent()

    def write_byte_data(self, i2c_addr: int, register: int, value: int, force: bool | None = None) -> None:
        raise self._absent()

    def i2c_rdwr(self, *i2c_msgs: i2c_msg) -> None:
        raise self._absent()

    def close(self) -> None:
        pass


class TransferInterrupted(Mpu6050BusError):
    """A transfer that cannot be repeated failed part-way; its data are unknown."""


@dataclass(frozen=True)
class BusRead:
    """A burst of ``length`` bytes from ``register`` that a driver asks of its bus.

    ``repeatable`` is False for a read that changes the chip as it goes (draining the FIFO):
    it is never retried, and a failure reaches the driver as :class:`TransferInterrupted`.
    """

    register: int
    length: int
    repeatable: bool = True


@dataclass(frozen=True)
class LinkFaults:
    """Counts of I2C failures seen and how they were handled."""

    nacks: int = 0
    io_errors: int = 0
    timeouts: int = 0
    other_errors: int = 0
    retries: int = 0
    bus_reopens: int = 0

    @property
    def total(self) -> int:
        return self.nacks + self.io_errors + self.timeouts + self.other_errors


_FAULT_FIELD = {errno.EREMOTEIO: "nacks", errno.EIO: "io_errors", errno.ETIMEDOUT: "timeouts"}


class I2cLink:
    """Register reads and writes to one device address, with fault handling."""

    def __init__(
        self,
        bus: SmbusLike | None,
        address: int,
        *,
        bus_factory: Callable[[], SmbusLike] | None,
        sleep: Callable[[float], None],
        retries: int = 3,
        backoff_s: float = 1e-3,
    ):
        self.address = address
        self.faults = LinkFaults()
        self._bus_factory = bus_factory
        self._sleep = sleep
        self._retries = int(retries)
        self._backoff_s = float(backoff_s)
        self.owns_bus = bus is None
        if bus is not None:
            self._bus = bus
        elif bus_factory is not None:
            self._bus = self._open(bus_factory)
        else:
            raise Mpu6050BusError("give the MPU6050 driver a bus or a bus_factory to open one")

    def read(self, register: int, length: int) -> bytes:
        """``length`` bytes from ``register`` on in one burst; repeated on failure."""
        return self._with_retries(lambda bus: self._burst(bus, register, length), f"read of 0x{register:02x}")

    def read_once(self, register: int, length: int) -> bytes:
        """As :meth:`read`, but a failure raises :class:`TransferInterrupted` at once."""
        try:
            return self._burst(self._bus, register, length)
        except OSError as error:
            self._count(error)
            raise TransferInterrupted(
                f"I2C device 0x{self.address:02x}: read of {length} bytes at 0x{register:02x} failed: {error}"
            ) from error

    def perform(self, request: BusRead) -> bytes | Mpu6050BusError:
        """The bytes ``request`` read, or the error that ended it (retried first if repeatable)."""
        try:
            if request.repeatable:
                return self.read(request.register, request.length)
            return self.read_once(request.register, request.length)
        except Mpu6050BusError as error:
            return error

    def combined(self, requests: Sequence[tuple[I2cLink, BusRead]]) -> list[bytes]:
        """Each link's read in one I2C_RDWR transfer on this link's bus: repeated starts, one ioctl.

        Linux's i2c-dev takes messages to several addresses in one transfer, so chips sharing a
        bus are read in one wake-up of the reading thread instead of one each.  Not retried: an
        ``OSError`` is counted on every link in the transfer, as which chip failed is unknown,
        and raised for the caller to read them one by one (``EOPNOTSUPP``: the adapter takes no
        transfer this long).
        """
        from smbus2 import i2c_msg  # as in _burst: only where a bus is used

        reads = [i2c_msg.read(link.address, request.length) for link, request in requests]
        messages = []
        for (link, request), read in zip(requests, reads):
            messages += [i2c_msg.write(link.address, [request.register]), read]
        try:
            self._bus.i2c_rdwr(*messages)
        except OSError as error:
            for link, _ in requests:
                link._count(error)
            raise
        return [bytes(read) for read in reads]

    def write(self, register: int, value: int) -> None:
        self._with_retries(
            lambda bus: bus.write_byte_data(self.address, register, value),
            f"write of 0x{value:02x} to 0x{register:02x}",
        )

    def close(self) -> None:
        if self.owns_bus:
            self._bus.close()

    def _burst(self, bus: SmbusLike, register: int, length: int) -> bytes:
        if length <= I2C_SMBUS_BLOCK_MAX:
            return bytes(bus.read_i2c_block_data(self.address, register, length))
        # SMBus block reads stop at 32 bytes; a combined write-then-read has no such limit.
        # smbus2 is imported here, where a bus is used: nodes that never touch I2C import
        # this package (for the chip's settings) on machines without it.
        from smbus2 import i2c_msg

        pointer, data = i2c_msg.write(self.address, [register]), i2c_msg.read(self.address, length)
        bus.i2c_rdwr(pointer, data)
        return bytes(data)

    def _with_retries(self, transfer: Callable[[SmbusLike], T], what: str) -> T:
        factory = self._bus_factory
        # A second round of retries on a freshly opened bus, when there is a way to open one.
        rounds: Sequence[Callable[[], SmbusLike] | None] = (None, factory) if factory is not None else (None,)
        last: OSError | None = None
        failures = 0
        for reopen_with in rounds:
            if reopen_with is not None:
                self._reopen(reopen_with)
            delay_s = self._backoff_s
            for attempt in range(self._retries + 1):
                if attempt:
                    self.faults = replace(self.faults, retries=self.faults.retries + 1)
                    self._sleep(delay_s)
                    delay_s *= 2.0
                try:
                    return transfer(self._bus)
                except OSError as error:
                    self._count(error)
                    last, failures = error, failures + 1
        reopened = (
            "even after reopening the bus"
            if self._bus_factory
            else "and no bus_factory was given to reopen the bus"
        )
        raise Mpu6050BusError(
            f"I2C device 0x{self.address:02x}: {what} failed {failures} times, "
            f"last with errno {last.errno if last else '?'} ({last}), {reopened}"
        ) from last

    def _count(self, error: OSError) -> None:
        name = _FAULT_FIELD.get(error.errno or 0, "other_errors")
        self.faults = replace(self.faults, **{name: getattr(self.faults, name) + 1})

    def _open(self, factory: Callable[[], SmbusLike]) -> SmbusLike:
        try:
            return factory()
        except OSError as error:
            raise Mpu6050BusError(
                f"cannot open the I2C bus for device 0x{self.address:02x}: {error}"
            ) from error

    def _reopen(self, factory: Callable[[], SmbusLike]) -> None:
        with contextlib.suppress(OSError):  # a failed bus may fail to close; the new one matters
            self._bus.close()
        self.owns_bus = True
        try:
            self._bus = self._open(factory)
        except Mpu6050BusError as error:
            self._bus = _NoBus(str(error))
            raise
        self.faults = replace(self.faults, bus_reopens=self.faults.bus_reopens + 1)
