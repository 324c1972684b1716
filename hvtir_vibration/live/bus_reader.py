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

"""One I2C bus's sensors read on a thread of their own (ROS-free; ``imu_node`` runs one per bus).

A FIFO read blocks its caller for the bus time of its bytes: at 400 kHz about 1.6 ms for
ten samples of one sensor, so three sensors polled every 10 ms held the node's thread
still for half of each period, and in ``bringup`` every model tick behind it.  The
kernel's ioctl releases Python's GIL while it waits, so a reader per bus overlaps the two
buses and leaves the executor's thread to the rest, as the kernel's inv_mpu6050 driver
reads its FIFO in a threaded interrupt handler rather than in the caller of ``read()``.

A round drains the bus's FIFOs together (:class:`~hvtir_vibration.mpu6050.bus_round.FifoRound`):
every chip's count in one I2C transfer, then every chip's data in another, so two chips cost
the thread two waits a round, not four.

Everything that touches a bus runs on its reader: opening and reopening the sensors, the
FIFO reads and the temperature reads.  Each poller's lock keeps its statistics whole for
the diagnostics read from the node's thread, and is held only while they change.
"""
from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence

from hvtir_vibration.arrays import FloatArray, IntArray
from hvtir_vibration.live.health import Level, RateMeter, SinceLastReport, SpreadMeter, Status
from hvtir_vibration.live.imu_poller import SensorBatch, SensorPoller
from hvtir_vibration.mpu6050.bus_round import FifoRound

#: (poller, its new samples): called on the reader's thread, once per batch read.
OnBatch = Callable[[SensorPoller, SensorBatch], None]


def next_poll_s(due_s: float, now_s: float, period_s: float) -> tuple[float, bool]:
    """When the round after one due at ``due_s`` starts, the last ending at ``now_s``; and whether late.

    On time, a period after the last was due.  Late (the round outlasted its period), at once:
    skipping to the next period in phase left a bus of two emulated chips whose round took
    11 ms idle for 9 more, so each read carried 20 ms of samples, took longer on the wire, and
    kept every round late (bus 1 polled 50 times a second, not 100, on 2026-12-21's VM).
    """
    following_s = due_s + period_s
    return (following_s, False) if following_s > now_s else (now_s, True)


class BusReader:
    """Polls ``pollers`` (sensors of one bus) every ``period_s`` on its own thread.

    ``now_ns`` is the node's clock; ``to_ros_ns`` maps driver stamps to it.  Every
    ``temperature_period_s`` the die temperatures are read too, kept for :meth:`temperature`.
    ``before_poll`` runs on the reader's thread before each round (the simulated robot takes
    its rotor commands there, just before its chips are read).  ``shared_transfers``: the chips'
    reads of each step in one I2C transfer (:class:`~hvtir_vibration.mpu6050.bus_round.FifoRound`).
    """

    def __init__(self, name: str, pollers: Sequence[SensorPoller], period_s: float, now_ns: Callable[[], int],
                 to_ros_ns: Callable[[FloatArray], IntArray], on_batch: OnBatch, temperature_period_s: float,
                 before_poll: Callable[[], None] | None = None, shared_transfers: bool = True):
        self.name = name
        self._before_poll = before_poll
        self.pollers = list(pollers)
        self._period_s = float(period_s)
        self._now_ns = now_ns
        self._to_ros_ns = to_ros_ns
        self._on_batch = on_batch
        self._temperature_period_s = float(temperature_period_s)
        self._temperatures: dict[str, tuple[int, float]] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=f"imu bus {name}", daemon=True)
        #: polls that started late: the round before them outlasted the period
        self.late_polls = 0
        self.failure = ""  # what ended the thread, if anything did
        #: rounds that raised (a bug, whatever a sensor's own faults are not), and what the last raised
        self.failed_rounds = 0
        self.last_failure = ""
        self._failed_since = SinceLastReport()
        # rounds a second and how long each took, for the node's thread to read: a bus read at
        # half its rate was invisible on /diagnostics until its samples were late
        self._rounds_lock = threading.Lock()
        self._rounds = RateMeter()
        self._round_s = SpreadMeter()
        self._fifos = FifoRound(shared_transfers)

    def start(self) -> None:
        self._thread.start()

    def stop(self, timeout_s: float = 1.0) -> None:
        """Stop and join the thread (a reader never started stops at once)."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout_s)

    @property
    def alive(self) -> bool:
        return self._thread.is_alive()

    def status(self, node: str) -> Status:
        """ERROR once the thread has ended (what ended it), else OK; with its rounds a second, how long
        they took since the last status, and the polls it started late."""
        with self._rounds_lock:
            values: dict[str, object] = {
                "rounds (Hz)": self._rounds.rate_hz(time.monotonic_ns()),
                "period (s)": self._period_s,
                **self._round_s.report("round time"),
                "polls started late (the round before outlasted the period)": self.late_polls,
                "FIFO transfers": "shared by the bus's chips" if self._fifos.combining else self._fifos.refusal,
                "shared transfers failed": self._fifos.failures,
                "rounds failed": self.failed_rounds,
                "last round failure": self.last_failure,
            }
        failed = self._failed_since.take(self.failed_rounds)
        if not self.alive:
            return Status(Level.ERROR, f"{node}: {self.name}", f"bus reader stopped: {self.failure or 'unknown'}",
                          values=values)
        if failed:
            return Status(Level.ERROR, f"{node}: {self.name}",
                          f"{failed} rounds failed since the last report: {self.last_failure}", values=values)
        return Status(Level.OK, f"{node}: {self.name}", "bus reader polling", values=values)

    def temperature(self, sensor: str) -> tuple[int, float] | None:
        """(stamp ns, °C) of the sensor's latest temperature read; None before one."""
        return self._temperatures.get(sensor)

    def poll_once(self) -> None:
        """One round over the bus's sensors (the thread's body; tests call it directly)."""
        started_ns = time.monotonic_ns()
        if self._before_poll is not None:
            self._before_poll()
        now_ns = self._now_ns()
        ready = [(poller, driver) for poller in self.pollers if (driver := poller.ready_driver(now_ns)) is not None]
        outcomes = self._fifos.read([driver for _, driver in ready])
        for (poller, _), outcome in zip(ready, outcomes):
            batch = None
            try:
                batch = poller.take(outcome, now_ns, self._now_ns, self._to_ros_ns)
                if batch is not None:
                    self._on_batch(poller, batch)
            except Exception as exc:  # noqa: BLE001 - one sensor's failure must not cost the others their samples
                poller.hand_over_failed(exc, outcome, batch)
        ended_ns = time.monotonic_ns()
        with self._rounds_lock:
            self._rounds.add(ended_ns)
            self._round_s.add((ended_ns - started_ns) / 1e9)

    def read_temperatures(self) -> None:
        """Each sensor's die temperature now; a sensor that cannot say has none (kept, a sensor
        unplugged went on publishing its last one every period)."""
        for poller in self.pollers:
            celsius = poller.read_temperature_c()
            if celsius is None:
                self._temperatures.pop(poller.settings.name, None)
            else:
                self._temperatures[poller.settings.name] = (poller.last_stamp_ns or self._now_ns(), celsius)

    def _run(self) -> None:
        next_poll = time.monotonic()
        next_temperature = next_poll + self._temperature_period_s
        try:
            while not self._stop.wait(max(0.0, next_poll - time.monotonic())):
                now = time.monotonic()
                try:
                    self.poll_once()
                    now = time.monotonic()
                    if now >= next_temperature:
                        self.read_temperatures()
                        next_temperature = now + self._temperature_period_s
                except Exception as exc:  # noqa: BLE001 - a round that fails is reported; the next one runs
                    self.failed_rounds += 1
                    self.last_failure = f"{type(exc).__name__}: {exc}"
                next_poll, late = next_poll_s(next_poll, now, self._period_s)
                self.late_polls += late
        except BaseException as exc:  # what ends the thread all the same (a KeyboardInterrupt is the main thread's)
            self.failure = f"{type(exc).__name__}: {exc}"
            raise
