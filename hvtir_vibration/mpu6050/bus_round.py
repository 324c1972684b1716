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

"""The FIFOs of the chips on one bus, drained together: one I2C transfer per step, not per chip.

Each drain is two reads (the count, then the data).  Two chips read one after the other are
four ioctls a round, and the reading thread sleeps and wakes in each.  Linux's I2C_RDWR
takes messages to several addresses in one transfer, with repeated starts between them, so
the round takes two: every chip's count, then every chip's data.  The reads stay each
chip's own (its driver decides what to read and checks what came back); only the
transfers are shared.

When a shared transfer fails, which chip failed is unknown: the counts are read again one
by one, each on its own link with its retries, and a FIFO whose data may have been half
read resynchronises, as after a failed read of its own.  An adapter that refuses transfers
of that many messages (``EOPNOTSUPP``: some allow a write and a read, no more) is read one
by one from then on.
"""

from __future__ import annotations

import errno
from collections.abc import Sequence

from hvtir_vibration.mpu6050.driver import Mpu6050, resume_drain
from hvtir_vibration.mpu6050.errors import Mpu6050BusError
from hvtir_vibration.mpu6050.link import BusRead, TransferInterrupted
from hvtir_vibration.mpu6050.samples import FifoBatch

#: linux/i2c-dev.h ``I2C_RDWR_IOCTL_MAX_MSGS``, two messages (pointer write, read) a chip.
MAX_CHIPS_PER_TRANSFER = 42 // 2


class FifoRound:
    """Drains the FIFOs of chips sharing one bus, their reads of each step in one transfer."""

    def __init__(self, shared: bool = True) -> None:
        #: False when asked, or once the adapter refused a shared transfer: every chip is then read on its own
        self.combining = shared
        #: why the chips are read one by one, if they are
        self.refusal = "" if shared else "one transfer per chip, as asked"
        #: shared transfers that failed (the chips were then read one by one, or resynchronised)
        self.failures = 0

    def read(self, drivers: Sequence[Mpu6050]) -> list[FifoBatch | Exception]:
        """Each driver's FIFO batch, or the error its drain ended with, in ``drivers``' order."""
        drains = [driver.fifo_drain() for driver in drivers]
        outcomes = [resume_drain(drain, None) for drain in drains]
        while waiting := [(i, outcome) for i, outcome in enumerate(outcomes) if isinstance(outcome, BusRead)]:
            replies = self._transfer([drivers[i] for i, _ in waiting], [read for _, read in waiting])
            for (i, _), reply in zip(waiting, replies):
                outcomes[i] = resume_drain(drains[i], reply)
        return [outcome for outcome in outcomes if not isinstance(outcome, BusRead)]  # all, once none waits

    def _transfer(self, drivers: list[Mpu6050], requests: list[BusRead]) -> list[bytes | Mpu6050BusError]:
        if not self.combining or len(drivers) < 2 or len(drivers) > MAX_CHIPS_PER_TRANSFER:
            return [driver.link.perform(request) for driver, request in zip(drivers, requests)]
        try:
            return list(drivers[0].link.combined([(d.link, r) for d, r in zip(drivers, requests)]))
        except OSError as error:
            self.failures += 1
            if error.errno == errno.EOPNOTSUPP:
                self.combining = False
                self.refusal = f"the I2C adapter refused {2 * len(drivers)} messages in one transfer: {error}"
            return [
                driver.link.perform(request) if request.repeatable
                else TransferInterrupted(f"I2C device 0x{driver.address:02x}: a shared transfer failed: {error}")
                for driver, request in zip(drivers, requests)
            ]
