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

"""CPU cost of the MPU6050 driver: three sensors at 1 kHz, accel-only FIFO, read every 10 ms.

Three emulated chips (0x68 and 0x69 on one bus, 0x68 on a second) run on a hand-advanced
clock, so the run takes only the CPU it costs.  Time spent inside the bus (the emulator's
register work and sample generation, standing in for the I2C transfer) is measured
separately and left out, as the target excludes bus time.  Side by side, in the same run:
parsing the same FIFO bytes with a Python loop per byte instead of numpy, as a baseline.

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/bench_mpu6050.py
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hvtir_vibration.mpu6050 import EmulatedBus, ManualClock, Mpu6050, Mpu6050Emulator, at_rest
from hvtir_vibration.mpu6050.ranges import accel_mps2_per_lsb

SENSORS = (("bus 1", 0x68), ("bus 1", 0x69), ("bus 2", 0x68))
RATE_HZ = 1000.0
READ_EVERY_S = 0.010
TARGET_CORE_PERCENT = 5.0


class TimedBus:
    """Forwards to a bus and adds up the wall time spent inside it."""

    def __init__(self, inner: EmulatedBus):
        self.inner = inner
        self.seconds = 0.0

    def __getattr__(self, name: str):
        method = getattr(self.inner, name)

        def timed(*args):
            start = time.perf_counter()
            try:
                return method(*args)
            finally:
                self.seconds += time.perf_counter() - start

        return timed


def parse_per_byte(data: bytes, scale: float) -> list[list[float]]:
    """The baseline: big-endian int16 assembled byte by byte in Python."""
    rows = []
    for start in range(0, len(data), 6):
        row = []
        for axis in range(3):
            high, low = data[start + 2 * axis], data[start + 2 * axis + 1]
            value = (high << 8) | low
            row.append((value - 65536 if value & 0x8000 else value) * scale)
        rows.append(row)
    return rows


def parse_numpy(data: bytes, scale: float) -> np.ndarray:
    return np.frombuffer(data, dtype=">i2").reshape(-1, 3) * scale


def time_parser(parser, data: bytes, repeats: int) -> float:
    scale = accel_mps2_per_lsb(2)
    start = time.perf_counter()
    for _ in range(repeats):
        parser(data, scale)
    return (time.perf_counter() - start) / repeats


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated run length (s)")
    args = parser.parse_args()

    clock = ManualClock()
    chips = {
        key: Mpu6050Emulator(at_rest(), address=key[1], clock=clock, seed=i) for i, key in enumerate(SENSORS)
    }
    buses = {
        name: TimedBus(EmulatedBus([c for (n, _), c in chips.items() if n == name])) for name, _ in SENSORS
    }
    drivers = [Mpu6050(buses[name], address, clock=clock, sleep=clock.sleep) for name, address in SENSORS]
    for driver in drivers:
        driver.configure(accel_range_g=2, dlpf_cfg=3, sample_rate_hz=RATE_HZ, fifo=True, fifo_gyro=False)
    for bus in buses.values():
        bus.seconds = 0.0

    samples = 0
    driver_s = 0.0
    for _ in range(round(args.seconds / READ_EVERY_S)):
        clock.advance(READ_EVERY_S)
        for driver in drivers:
            start = time.perf_counter()
            batch = driver.read_fifo()
            driver_s += time.perf_counter() - start
            samples += len(batch)
    bus_s = sum(bus.seconds for bus in buses.values())
    own_s = driver_s - bus_s
    lost = sum(d.diagnostics.lost_samples for d in drivers)

    packets = round(RATE_HZ * READ_EVERY_S)
    data = np.tile(np.array([0, 0, 16384], dtype=">i2"), packets).tobytes()
    numpy_s = time_parser(parse_numpy, data, 20000)
    loop_s = time_parser(parse_per_byte, data, 2000)

    per_sample_s = own_s / samples
    core_percent = 100.0 * per_sample_s * RATE_HZ * len(drivers)
    print(
        f"{len(drivers)} sensors x {RATE_HZ:g} Hz, accel-only FIFO, read every {READ_EVERY_S * 1e3:g} ms, "
        f"{args.seconds:g} s simulated: {samples} samples delivered, {lost} lost"
    )
    print(f"read_fifo wall time {driver_s:.3f} s, of which inside the emulated bus {bus_s:.3f} s")
    print(
        f"driver CPU excluding bus: {per_sample_s * 1e6:.2f} µs/sample = {core_percent:.2f} % of one core "
        f"for all {len(drivers)} (target <= {TARGET_CORE_PERCENT:g} %)"
    )
    print(
        f"parsing one {packets}-packet read: numpy {numpy_s * 1e6:.2f} µs | Python loop per byte (baseline) "
        f"{loop_s * 1e6:.2f} µs | {loop_s / numpy_s:.1f}x"
    )


if __name__ == "__main__":
    main()
