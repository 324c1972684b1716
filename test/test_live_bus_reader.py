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

"""Bus readers: each I2C bus's sensors polled on a thread of their own, handing batches on as they come."""
from __future__ import annotations

import errno
import threading
import time

import numpy as np
import pytest
from test_live_imu import Rig

from hvtir_vibration.live.bus_reader import BusReader, next_poll_s
from hvtir_vibration.live.health import Level
from hvtir_vibration.live.imu_poller import SensorBatch, SensorPoller
from hvtir_vibration.mpu6050 import FifoBatch, Mpu6050Config, Mpu6050Diagnostics


def _reader(rig: Rig, batches: list, bus: int = 1, period_s: float = 0.01) -> BusReader:
    pollers = [p for p in rig.pollers if p.settings.bus == bus]
    return BusReader(f"i2c-{bus}", pollers, period_s, lambda: rig.now, rig.to_ros_ns,
                     lambda poller, batch: batches.append((poller.settings.name, len(batch))), 1.0)


def test_a_round_polls_only_the_sensors_of_its_bus_and_hands_every_batch_on(tmp_path) -> None:
    rig = Rig(tmp_path)
    rig.open_all()
    batches: list = []
    reader = _reader(rig, batches)
    rig.now += 10_000_000
    reader.poll_once()
    rig.now += 10_000_000
    reader.poll_once()
    names = {name for name, _ in batches}
    assert names == {s.name for s in rig.sensors if s.bus == 1} and len(names) == 2
    assert all(count > 0 for _, count in batches)
    values = reader.status("imu_node").values
    assert values["rounds (Hz)"] == pytest.approx(1.0)  # two rounds in the meter's 2 s window
    assert 0.0 < values["round time max (ms)"] < 1000.0 and values["period (s)"] == 0.01
    assert values["FIFO transfers"] == "shared by the bus's chips" and values["shared transfers failed"] == 0
    assert reader.status("imu_node").values["round time (ms)"] == "none"  # since the last status: none


def test_temperatures_are_read_on_the_reader_and_kept_for_the_node(tmp_path) -> None:
    rig = Rig(tmp_path)
    for poller in rig.pollers:
        poller.open(rig.now)
    reader = _reader(rig, [])
    for wait_ns in (0, 100_000_000):  # a chip in its reset's 100 ms or its start-up's 60 ms is not read:
        rig.now += wait_ns            # that would sleep the rest
        reader.read_temperatures()
        assert all(reader.temperature(p.settings.name) is None for p in reader.pollers)
        reader.poll_once()  # wakes them; then still starting up
    rig.now += 60_000_000
    reader.poll_once()  # configures them
    reader.read_temperatures()
    for poller in reader.pollers:
        stamp_ns, celsius = reader.temperature(poller.settings.name)
        assert stamp_ns == rig.now and -40.0 < celsius < 85.0
    down = reader.pollers[0]
    down.close()  # as a sensor whose reads fail: its last temperature went on being published
    reader.read_temperatures()
    assert reader.temperature(down.settings.name) is None
    assert reader.temperature(reader.pollers[1].settings.name) is not None


@pytest.mark.filterwarnings("ignore::pytest.PytestUnhandledThreadExceptionWarning")  # the bug's traceback
def test_the_thread_stops_when_asked(tmp_path) -> None:
    rig = Rig(tmp_path)
    reader = _reader(rig, [], period_s=0.005)
    reader.start()
    time.sleep(0.05)
    assert reader.alive and reader.status("imu_node").level == Level.OK
    reader.stop()
    assert not reader.alive and reader.failure == ""


class _HeldRead:
    """A sensor whose FIFO read blocks until released: a transfer held up on the bus."""

    def __init__(self):
        self.reading = threading.Event()
        self.release = threading.Event()

    def __call__(self):
        return self

    def restart_fifo(self):
        pass

    @property
    def diagnostics(self):
        return Mpu6050Diagnostics()

    @property
    def config(self):
        return Mpu6050Config()

    def fifo_drain(self):
        self.reading.set()
        self.release.wait(5.0)
        return FifoBatch(np.array([0.001]), np.zeros((1, 3)), None)
        yield  # a generator, as a real drain is; this one needs no bus read


def test_the_nodes_status_read_does_not_wait_for_a_transfer_in_progress(tmp_path) -> None:
    """The poller's lock guards its bookkeeping only: held across the transfers, every report of
    /diagnostics waited on the executor's thread for a whole poll (4 % of it in bringup)."""
    rig = Rig(tmp_path)
    held = _HeldRead()
    poller = SensorPoller(rig.sensors[0], held)
    poller.open(rig.now)
    poller._opened_unread = False
    reader = BusReader("i2c-1", [poller], 0.01, lambda: rig.now, rig.to_ros_ns, lambda p, b: None, 1.0)
    polling = threading.Thread(target=reader.poll_once, daemon=True)
    polling.start()
    try:
        assert held.reading.wait(5.0)
        assert poller.lock.acquire(timeout=0.5)  # the node's thread, while the read is held up
        try:
            assert poller.status(rig.now).level is Level.STALE  # nothing published yet
        finally:
            poller.lock.release()
    finally:
        held.release.set()
        polling.join(5.0)
    assert poller.published == 1


def test_a_round_that_outlasts_its_period_is_followed_by_the_next_at_once() -> None:
    assert next_poll_s(1.00, 1.004, 0.01) == (1.01, False)  # on time: in phase
    # 11 ms for a 10 ms round: the next now, not at 1.02 with 9 ms of samples more to read
    assert next_poll_s(1.00, 1.011, 0.01) == (1.011, True)
    assert next_poll_s(1.00, 1.050, 0.01) == (1.050, True)  # held up for five periods: one round, no burst


@pytest.mark.parametrize("fault", ["brown-out", "brown-out at the temperature read", "cable"])
def test_a_chip_reset_does_not_hold_its_neighbours_reads(tmp_path, fault) -> None:
    """A chip reset (a brown-out, or a reopen after its cable failed) slept its 100 ms on the bus
    reader: with gyro in their FIFOs (85 ms) the other chips on the bus lost 110-118 samples.  Found
    by the 1 Hz temperature read, it waited 50 ms for data and slept the wake (210 ms, 222 lost)."""
    rig = Rig(tmp_path, publish_gyro=True)
    rig.open_all()
    failing, neighbour = [p for p in rig.pollers if p.settings.bus == 1]
    reader = _reader(rig, [])
    for poll in range(300):
        rig.now += 10_000_000
        if poll == 100 and fault.startswith("brown-out"):
            rig.chips[failing.settings.name].reset_spontaneously()
            if fault != "brown-out":
                before_ns = rig.now
                reader.read_temperatures()
                assert rig.now == before_ns  # nothing slept on the bus reader
        elif poll == 100:
            rig.chips[failing.settings.name].inject_fault(errno.EREMOTEIO, count=12)
        reader.poll_once()
    assert failing.driver is not None and failing.published > 0
    if fault.startswith("brown-out"):
        assert failing.driver.diagnostics.chip_resets == 1
    else:
        assert failing.errors >= 1  # it went down and was opened again
    assert neighbour.lost_samples == 0 and neighbour.driver is not None
    assert neighbour.driver.diagnostics.fifo_overflows == 0


def test_a_hand_over_that_raises_costs_that_batch_alone_and_says_so(tmp_path) -> None:
    """A publish that raised (an encoder's or rcl's error) ended the bus reader for the rest of the
    run, and the samples the other chip's FIFO had already given up in that round were dropped uncounted."""
    rig = Rig(tmp_path)
    rig.open_all()
    first, second = [p for p in rig.pollers if p.settings.bus == 1]
    handed = {first.settings.name: 0, second.settings.name: 0}
    failing = [False]

    def on_batch(poller: SensorPoller, batch: SensorBatch) -> None:
        if failing[0] and poller is first:
            raise RuntimeError("publish failed")
        handed[poller.settings.name] += len(batch)

    reader = BusReader("i2c-1", [first, second], 0.01, lambda: rig.now, rig.to_ros_ns, on_batch, 1.0)
    for poll in range(30):
        rig.now += 10_000_000
        failing[0] = poll == 20
        reader.poll_once()
    assert second.lost_samples == 0 and handed[second.settings.name] == second.published
    assert handed[first.settings.name] == first.published and 9 <= first.lost_samples <= 11
    assert first.driver is not None and "samples not handed on: RuntimeError: publish failed" in first.last_error


def test_a_round_that_raises_leaves_the_reader_polling_and_is_reported(tmp_path) -> None:
    rig = Rig(tmp_path)
    rig.open_all()
    rounds = [0]

    def before_poll() -> None:
        rounds[0] += 1
        if rounds[0] == 3:
            raise ValueError("a bug in one round")

    reader = BusReader("i2c-1", [p for p in rig.pollers if p.settings.bus == 1], 0.005, lambda: rig.now,
                       rig.to_ros_ns, lambda poller, batch: None, 1.0, before_poll=before_poll)
    reader.start()
    try:
        deadline = time.monotonic() + 5.0
        while rounds[0] < 10 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert reader.alive and rounds[0] >= 10
        status = reader.status("imu_node")
        assert status.level == Level.ERROR and "1 rounds failed since the last report: ValueError" in status.message
        assert reader.status("imu_node").level == Level.OK  # since then, none
    finally:
        reader.stop()
