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

"""What blocking I2C reads do to the thread beside them: FIFO polls on that thread, or on a reader per bus.

Three emulated MPU6050s (two on one bus, one on another, as ``config/params/imu_node.yaml``)
at 1 kHz, read every 10 ms through the real driver, their transfers taking their wire time
at ``--bus-hz`` (the emulator sleeps it, as the kernel's ioctl blocks).  A 5 ms ticker
stands for the model tick on the same process's main thread; its lateness is what
``model_node`` would see in ``bringup``.  Baseline, in the same run: the polls on the
ticker's thread, as ``imu_node`` did before the bus readers.  Synthetic: chips at rest.

    python benchmarks/bench_bus_readers.py [--seconds 5] [--bus-hz 400000]
"""
from __future__ import annotations

import argparse
import dataclasses
import time
from collections.abc import Callable
from pathlib import Path
from tempfile import TemporaryDirectory

import numpy as np

from hvtir_vibration.live.bus_reader import BusReader
from hvtir_vibration.live.imu_poller import SensorBatch, SensorPoller, SensorSettings
from hvtir_vibration.live.specs.imu_node import imu_node_settings
from hvtir_vibration.mpu6050 import EmulatedBus, Mpu6050, Mpu6050Emulator, at_rest

TICK_S = 0.005
POLL_S = 0.010


def pollers(bus_hz: float, folder: Path) -> list[SensorPoller]:
    settings = imu_node_settings({"source": "simulated"})
    chips: dict[int, list[Mpu6050Emulator]] = {}
    for sensor in settings.sensors:
        chips.setdefault(sensor.bus, []).append(Mpu6050Emulator(at_rest(sensor.mounting), address=sensor.address))
    buses = {bus: EmulatedBus(members, bus_hz=bus_hz) for bus, members in chips.items()}
    made = []
    for sensor in settings.sensors:
        def open_driver(s: SensorSettings = sensor) -> Mpu6050:
            driver = Mpu6050(buses[s.bus], s.address)
            c = s.chip
            driver.configure(c.accel_range_g, c.gyro_range_dps, c.dlpf_cfg, c.sample_rate_hz, c.fifo, c.fifo_gyro)
            return driver
        poller = SensorPoller(dataclasses.replace(sensor, calibration_file=folder / f"{sensor.name}.yaml"),
                              open_driver)
        poller.open(time.monotonic_ns())
        made.append(poller)
    return made


def to_ros_ns(stamp_s: np.ndarray) -> np.ndarray:
    return np.round(np.asarray(stamp_s) * 1e9).astype(np.int64)


def ticker(seconds: float, also: Callable[[int], None]) -> np.ndarray:
    """A 5 ms ticker on this thread for ``seconds``; ``also(tick)`` runs after each tick. Its lateness (s)."""
    start = time.monotonic()
    late = []
    for tick in range(int(seconds / TICK_S)):
        due = start + tick * TICK_S
        wait = due - time.monotonic()
        if wait > 0:
            time.sleep(wait)
        late.append(time.monotonic() - due)
        sum(range(2000))  # a little work, as a tick does
        also(tick)
    return np.array(late)


def polls_on_this_thread(bus_hz: float, seconds: float, folder: Path) -> tuple[np.ndarray, float, int]:
    sensors = pollers(bus_hz, folder)
    held = []
    samples = [0]

    def poll(tick: int) -> None:
        if tick % round(POLL_S / TICK_S) == 0:
            start = time.perf_counter()
            for poller in sensors:
                batch = poller.poll(time.monotonic_ns, to_ros_ns)
                samples[0] += 0 if batch is None else len(batch)
            held.append(time.perf_counter() - start)

    late = ticker(seconds, poll)
    return late, float(np.mean(held)), samples[0]


def polls_on_bus_readers(bus_hz: float, seconds: float, folder: Path) -> tuple[np.ndarray, float, int]:
    sensors = pollers(bus_hz, folder)
    samples = [0]

    def count(poller: SensorPoller, batch: SensorBatch) -> None:
        samples[0] += len(batch)

    readers = [BusReader(f"i2c-{bus}", [p for p in sensors if p.settings.bus == bus], POLL_S, time.monotonic_ns,
                         to_ros_ns, count, 1.0) for bus in dict.fromkeys(p.settings.bus for p in sensors)]
    for reader in readers:
        reader.start()
    late = ticker(seconds, lambda tick: None)
    for reader in readers:
        reader.stop()
    return late, 0.0, samples[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--bus-hz", type=float, default=400e3)
    args = parser.parse_args()
    print(f"3 emulated MPU6050s at 1 kHz on 2 buses at {args.bus_hz / 1e3:g} kHz, polled every "
          f"{POLL_S * 1e3:g} ms; a {TICK_S * 1e3:g} ms ticker on the main thread, {args.seconds:g} s each "
          "(synthetic: chips at rest)")
    print(f"{'polls':<28} {'main thread held per poll':>26} {'tick late p50':>14} {'p99':>8} {'max':>8} "
          f"{'samples':>8}")
    with TemporaryDirectory() as folder:
        runs = (("on the ticker's thread", polls_on_this_thread), ("on a reader per bus", polls_on_bus_readers))
        for name, run in runs:
            late, held, samples = run(args.bus_hz, args.seconds, Path(folder))
            held_text = f"{held * 1e3:.2f} ms" if held else "-"
            print(f"{name:<28} {held_text:>26} {np.percentile(late, 50) * 1e3:>11.2f} ms "
                  f"{np.percentile(late, 99) * 1e3:>5.2f} ms {late.max() * 1e3:>5.2f} ms {samples:>8}")


if __name__ == "__main__":
    main()
