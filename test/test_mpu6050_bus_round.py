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

"""The chips of one bus drained together: two I2C transfers a round, and faults handled as one chip's."""

import errno

import numpy as np
import pytest

from hvtir_vibration.mpu6050 import (
    EmulatedBus,
    FifoBatch,
    ManualClock,
    Mpu6050,
    Mpu6050BusError,
    Mpu6050Emulator,
    SensorModel,
    at_rest,
)
from hvtir_vibration.mpu6050.bus_round import FifoRound

G = 9.80665


class CountingBus:
    """An emulated bus that counts its transfers; ``max_messages`` refuses longer ones, as some adapters do."""

    def __init__(self, inner: EmulatedBus, max_messages: int | None = None):
        self.inner = inner
        self.max_messages = max_messages
        self.transfers = 0

    def __getattr__(self, name):
        method = getattr(self.inner, name)

        def counted(*args, **kwargs):
            self.transfers += 1
            return method(*args, **kwargs)
        return counted

    def i2c_rdwr(self, *messages):
        if self.max_messages is not None and len(messages) > self.max_messages:
            raise OSError(errno.EOPNOTSUPP, "Operation not supported")
        self.transfers += 1
        self.inner.i2c_rdwr(*messages)


class Rig:
    """Two chips at 0x68 and 0x69 on one bus, their drivers on one hand-advanced clock."""

    def __init__(self, max_messages: int | None = None):
        self.clock = ManualClock()
        self.chips = [Mpu6050Emulator(at_rest(), address=address, clock=self.clock, sensor_model=SensorModel.ideal())
                      for address in (0x68, 0x69)]
        self.bus = CountingBus(EmulatedBus(self.chips), max_messages)
        self.drivers = [Mpu6050(self.bus, chip.address, clock=self.clock, sleep=self.clock.sleep)
                        for chip in self.chips]
        for driver in self.drivers:
            driver.configure()
        self.round = FifoRound()

    def read(self, every_s: float = 0.01) -> list[FifoBatch | Exception]:
        self.clock.advance(every_s)
        self.bus.transfers = 0
        return self.round.read(self.drivers)


def _samples(outcome: FifoBatch | Exception) -> int:
    assert isinstance(outcome, FifoBatch), outcome
    np.testing.assert_allclose(outcome.accel_mps2[:, 2], G, atol=1e-3)
    return len(outcome)


def test_a_round_reads_both_chips_in_two_transfers_with_what_each_would_read_alone() -> None:
    rig = Rig()
    rig.read()
    for _ in range(3):
        outcomes = rig.read()
        assert rig.bus.transfers == 2  # the counts together, then the data together
        assert [_samples(o) for o in outcomes] == [10, 10]
        for outcome in outcomes:
            assert np.all(np.diff(outcome.stamp_s) == pytest.approx(1e-3, rel=0.01))
    alone = Rig()
    alone.read()
    alone.clock.advance(0.01)
    alone.bus.transfers = 0
    batches = [driver.read_fifo() for driver in alone.drivers]
    assert alone.bus.transfers == 4 and [_samples(b) for b in batches] == [10, 10]  # one by one: four


def test_a_round_asked_not_to_share_reads_chip_by_chip() -> None:
    rig = Rig()
    rig.round = FifoRound(shared=False)
    rig.read()
    outcomes = rig.read()
    assert rig.bus.transfers == 4 and [_samples(o) for o in outcomes] == [10, 10]
    assert not rig.round.combining and rig.round.refusal == "one transfer per chip, as asked"


def test_one_chip_on_a_bus_is_read_as_read_fifo_reads_it() -> None:
    rig = Rig()
    fifo_round = FifoRound()
    rig.clock.advance(0.01)
    rig.bus.transfers = 0
    [outcome] = fifo_round.read(rig.drivers[:1])
    assert _samples(outcome) == 10 and rig.bus.transfers == 2 and fifo_round.combining


def test_an_adapter_that_refuses_the_shared_transfer_is_read_one_by_one_losing_nothing() -> None:
    rig = Rig(max_messages=2)  # a write then a read, no more
    rig.read()
    outcomes = rig.read()
    assert [_samples(o) for o in outcomes] == [10, 10]
    assert not rig.round.combining and "refused 4 messages" in rig.round.refusal
    outcomes = rig.read()
    assert rig.bus.transfers == 4 and [_samples(o) for o in outcomes] == [10, 10]
    assert all(o.lost_samples == 0 for o in outcomes)


def test_a_shared_count_read_that_fails_is_read_again_chip_by_chip() -> None:
    rig = Rig()
    rig.read()
    rig.chips[1].inject_fault(errno.EIO)  # the shared count transfer
    outcomes = rig.read()
    assert [_samples(o) for o in outcomes] == [10, 10] and all(o.lost_samples == 0 for o in outcomes)
    assert rig.round.combining and rig.round.failures == 1
    assert [d.diagnostics.io_errors for d in rig.drivers] == [1, 1]  # which chip failed is unknown


def test_a_shared_data_read_that_fails_resynchronises_both_fifos_and_counts_what_they_held() -> None:
    rig = Rig()
    rig.read()
    rig.chips[1].inject_fault(errno.EIO, after=1)  # its count passes, the shared data transfer fails
    outcomes = rig.read()
    assert [len(o) for o in outcomes] == [0, 0]
    assert [o.lost_samples for o in outcomes] == [10, 10]  # what each FIFO held was dropped with it
    assert [d.diagnostics.fifo_resyncs for d in rig.drivers] == [1, 1]
    assert [_samples(o) for o in rig.read()] == [10, 10]  # and the next round streams again


def test_a_chip_gone_from_the_bus_ends_its_own_drain_only() -> None:
    rig = Rig()
    rig.read()
    rig.chips[1].inject_fault(errno.EREMOTEIO, count=20)  # unplugged: every transfer NACKed
    first, second = rig.read()
    assert _samples(first) == 10
    assert isinstance(second, Mpu6050BusError) and "0x69" in str(second)
