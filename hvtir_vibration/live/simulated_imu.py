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

"""The imu node's ``simulated`` source: emulated MPU6050s measuring a second model.

The "real" robot of a dry run is a :class:`~hvtir_vibration.model.VibrationModel` with
parameter offsets (``model.offsets``), stepped by its own :class:`ModelStepper` from
the same rotor commands as the predicting model.  Each emulated chip reads the specific
force of its model point, turned into its sensor frame by its mounting, through the
datasheet sensor model; the real driver code path reads the chips over their SMBus-like
interface, so a dry run exercises the FIFO, stamps and calibration exactly as hardware.

Times: the emulator and driver clock is seconds of ROS time since ``epoch_ns`` (floats
keep sub-microsecond resolution there, not at 1.7e9 s).
"""
from __future__ import annotations

import threading
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.conversions import NS_PER_S
from hvtir_vibration.live.imu_poller import SensorSettings, configured_driver
from hvtir_vibration.live.model_stepper import ModelStepper
from hvtir_vibration.mpu6050 import EmulatedBus, Mpu6050, Mpu6050Emulator, SensorModel
from hvtir_vibration.mpu6050.link import SmbusLike

#: Truth samples kept for the emulators' lazy reads (s); they ask for at most a poll's worth.
TRUTH_HISTORY_S = 1.0
#: The truth is stepped this far past the latest time a chip asks for (s).  Each chip asks
#: for new times at every transaction; stepping the model a sample at a time for each cost
#: more than the chips themselves.  A rotor command stamped inside the stepped span rewinds
#: the truth (``ModelStepper``); only samples a chip has already taken keep the old command.
#: With a reader thread per bus each stepping it at its own phase, 5 ms rewound 80 % of the
#: 100 Hz commands and 1 ms 40 %, for the same emulation CPU (imu_node's diagnostics).
TRUTH_LOOKAHEAD_S = 0.001


class TruthModel:
    """Specific force of the offset model's points at emulator times, stepped on demand.

    The stepped samples are kept in one array (times (K,) s, forces (K, q)), the last
    ``TRUTH_HISTORY_S`` of them: every emulated transaction asks for a few new times, and
    re-joining a history of chunks per question cost more than the model itself.  The
    chips of each bus ask from their bus's reader thread, the node hands in commands from
    its own: ``lock`` serialises them (hold it around ``stepper.on_command``/``on_contact``).
    """

    def __init__(self, stepper: ModelStepper, epoch_ns: int):
        self.lock = threading.Lock()
        self.stepper = stepper
        self.epoch_ns = int(epoch_ns)
        names = stepper.model.imu_names
        self._columns = {name: i for i, name in enumerate(names)}
        self._times = np.empty(0)
        self._forces = np.empty((0, len(names)))

    def clock_s(self, now_ns: int) -> float:
        return (int(now_ns) - self.epoch_ns) / NS_PER_S

    def _advance(self, t_s: float) -> None:
        target_ns = self.epoch_ns + int(np.ceil(t_s * NS_PER_S))
        grid_ns = self.stepper.grid_ns
        if grid_ns is not None and 0 <= grid_ns - target_ns < TRUTH_HISTORY_S * NS_PER_S:
            return  # stepped past this time already; only a real jump back restarts
        batch = self.stepper.tick(target_ns + int(TRUTH_LOOKAHEAD_S * NS_PER_S))
        if batch is None:
            return
        if batch.restart is not None:
            self._times, self._forces = self._times[:0], self._forces[:0]
        if len(batch):
            keep = self._times >= t_s - TRUTH_HISTORY_S
            keep[-1:] = True  # the latest sample holds the value until new ones come
            self._times = np.concatenate([self._times[keep], (batch.stamps_ns - self.epoch_ns) / NS_PER_S])
            self._forces = np.vstack([self._forces[keep], batch.samples.specific_force_mps2])

    def vertical_specific_force(self, point: str, t_s: FloatArray) -> FloatArray:
        """m/s², +g at rest, at emulator times ``t_s``; held at the ends of the stepped span."""
        t_s = np.asarray(t_s, dtype=float)
        with self.lock:
            if t_s.size:
                self._advance(float(t_s.max()))
            if self._times.size == 0:
                return np.full(t_s.shape, self.stepper.model.config.gravity)
            return np.interp(t_s, self._times, self._forces[:, self._columns[point]])


def emulated_buses(
    sensors: Sequence[SensorSettings],
    truth: TruthModel,
    clock_s: Callable[[], float],
    sleep: Callable[[float], None],
    seed: int,
    bus_hz: float = 0.0,
) -> tuple[dict[int, EmulatedBus], dict[str, Mpu6050Emulator]]:
    """Each bus with its emulated chips, and the chips by sensor name.

    ``clock_s`` is the chips' clock; ``bus_hz`` > 0: each bus's transfers take their time at
    that I2C clock, slept with ``sleep`` (``EmulatedBus``).
    """
    members: dict[int, list[Mpu6050Emulator]] = {}
    chips: dict[str, Mpu6050Emulator] = {}
    rng = np.random.default_rng(seed)
    for sensor in sensors:
        up = sensor.mounting.up_in_sensor

        def chip_truth(t: FloatArray, point: str = sensor.simulated_point,
                       up: FloatArray = up) -> tuple[FloatArray, FloatArray]:
            force = truth.vertical_specific_force(point, t)
            return force[:, None] * up[None, :], np.zeros((len(t), 3))

        chip = Mpu6050Emulator(
            chip_truth, address=sensor.address, clock=clock_s,
            sensor_model=SensorModel.typical(rng), seed=rng,
        )
        chips[sensor.name] = chip
        members.setdefault(sensor.bus, []).append(chip)
    buses = {bus: EmulatedBus(on_bus, bus_hz=bus_hz, sleep=sleep) for bus, on_bus in members.items()}
    return buses, chips


def driver_factories(
    sensors: Sequence[SensorSettings],
    buses: Mapping[int, SmbusLike],
    clock_s: Callable[[], float],
    sleep: Callable[[float], None],
) -> dict[str, Callable[[], Mpu6050]]:
    """For each sensor, a factory of a driver configured as the sensor's settings say, on its bus."""
    def factory(sensor: SensorSettings) -> Callable[[], Mpu6050]:
        return lambda: configured_driver(
            lambda: Mpu6050(buses[sensor.bus], sensor.address, clock=clock_s, sleep=sleep, wait_for_reset=False),
            sensor)

    return {sensor.name: factory(sensor) for sensor in sensors}
