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

"""The observer node's logic without rclpy: the contact force observer stepped to ROS time.

Its inputs come from a :class:`ModelStepper` of the nominal model, so commands, contacts,
clock jumps and stale commands follow the model node's rules exactly.

Measured samples arrive in FIFO bursts, each sensor's with its own delay: the observer
steps up to the newest time every sensor has a sample for, and waits for a late one up to
``lag_s`` behind ROS time, no longer (a silent sensor is then missing).  A sample stamped
before the grid already observed is counted and dropped.  A fixed lag of 50 ms dropped
thousands of samples a minute on a loaded VM, where bursts arrived up to 100 ms late, and
each one dropped cost textbook filter steps.

A restart (a clock jump, or falling behind by more than the stepper's catch-up) starts
the state again from the model but keeps the sensor biases learned so far.  Each sensor's
samples are interpolated onto the model's grid (its chip clock is not the grid); a grid
time with no sample within ``max_gap_s`` on both sides is a missing sample (the observer
runs a time update only there).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hvtir_vibration.arrays import FloatArray, IntArray
from hvtir_vibration.conversions import NS_PER_S
from hvtir_vibration.live.health import Level
from hvtir_vibration.live.model_stepper import ModelStepper, Restart, StepBatch
from hvtir_vibration.live.specs.common import MountedSensor
from hvtir_vibration.observe.grid import MAX_GAP_S, SampleBuffer, as_interpolated, side_by_side
from hvtir_vibration.observe.kalman import ContactForceObserver, ObserverSamples


#: Time starts this long (s) before the first samples it fuses, and fuses none over it: the
#: observer's DLPF states start settled on a constant input, the chips' are in the hover's
#: vibration; time updates over 50 ms let its own filters ring into that first (started on the
#: first sample, they read the difference as a 12 % unbalance error).
START_WARMUP_S = 0.05


@dataclass(frozen=True)
class ObserverBatch:
    """Estimates at grid stamps (K,) ns of ROS time."""

    stamps_ns: IntArray
    estimates: ObserverSamples
    #: (K, q) of each sensor's reading the share of a sample's noise it keeps (``observe.grid``)
    noise_share: FloatArray
    restart: Restart | None = None

    def __len__(self) -> int:
        return len(self.stamps_ns)


class ObserverStepper:
    """Steps ``observer`` on the grid of ``stepper`` (the nominal model's) as far as its sensors' samples reach."""

    def __init__(self, stepper: ModelStepper, observer: ContactForceObserver, inputs: Sequence[MountedSensor],
                 *, lag_s: float = 0.2, max_gap_s: float = MAX_GAP_S):
        self.stepper = stepper
        self.observer = observer
        self.inputs = tuple(inputs)
        self.lag_ns = int(lag_s * NS_PER_S)
        self.max_gap_ns = int(max_gap_s * NS_PER_S)
        self._buffers = {i.sensor: SampleBuffer() for i in self.inputs}
        #: samples stamped before the grid already observed: too late to fuse
        self.late = {i.sensor: 0 for i in self.inputs}
        self.received = {i.sensor: 0 for i in self.inputs}
        #: samples stamped further ahead of ROS time than the lag: another clock's (imu_node without
        #: use_sim_time), never fused; kept, they grew the buffer by a thousand a second for ever
        self.ahead = {i.sensor: 0 for i in self.inputs}
        #: stamp (ns) of the latest grid sample each sensor's reading was fused at, since the observer's
        #: latest (re)start at ``fusing_since_ns``; None before one
        self.last_fused_ns: dict[str, int | None] = {i.sensor: None for i in self.inputs}
        self.fusing_since_ns: int | None = None
        self._first_tick_ns: int | None = None
        #: grid samples before this (ns) fuse nothing: the warm-up
        self._fuse_from_ns = 0

    def add_measured(self, sensor: str, stamps_ns: IntArray, accel_mps2: FloatArray) -> None:
        """A burst of sensor ``sensor``'s samples: stamps (K,) ns, specific force (K, 3) in its frame."""
        spec = next(i for i in self.inputs if i.sensor == sensor)
        stamps = np.asarray(stamps_ns, dtype=np.int64)
        vertical = spec.mounting.vertical(np.asarray(accel_mps2, dtype=float).reshape(-1, 3))
        grid = self.stepper.grid_ns
        fresh = np.ones(stamps.shape, dtype=bool) if grid is None else stamps > grid - self.max_gap_ns
        self.late[sensor] += int(np.count_nonzero(~fresh))
        self.received[sensor] += int(stamps.size)
        self._buffers[sensor].add(stamps[fresh], vertical[fresh])

    def horizon_ns(self, now_ns: int) -> int:
        """How far to step at ``now_ns``: to the newest time every sensor has reached, but not past now
        nor further behind it than the lag; not back before the grid already stepped (a clock that
        jumped back is the exception: the stepper restarts)."""
        floor = now_ns - self.lag_ns
        newest = [buffer.newest_ns for buffer in self._buffers.values()]
        reached = None if None in newest else min(n for n in newest if n is not None)
        target = floor if reached is None else max(floor, min(reached, now_ns))
        grid = self.stepper.grid_ns
        return grid if grid is not None and target < grid <= now_ns else target

    def tick(self, now_ns: int) -> ObserverBatch | None:
        """Estimates at every grid sample up to :meth:`horizon_ns`; None before time starts.

        Time starts once each sensor has sent a sample (or ``lag`` after the first tick),
        ``START_WARMUP_S`` before the first time every sensor has samples for: the sensors
        start one after another, and the textbook filter stepped each set of them present
        anew, in the first ticks of a live node, while the bus readers waited.  Started at the
        first tick, the observer stepped ``lag`` of grid before the first samples as an outage,
        sample by sample, and its first ticks held the executor for a second on a slow VM.
        """
        now_ns = int(now_ns)
        if now_ns <= 0:  # a ROS clock before /clock arrives: time has not started, nor its wait for the sensors
            return None
        if self.stepper.grid_ns is None:
            self._forget_ahead(now_ns)  # a sensor on another clock must not set where the start is
            self._first_tick_ns = now_ns if self._first_tick_ns is None else self._first_tick_ns
            firsts = [b.oldest_ns for b in self._buffers.values()]
            if None in firsts and now_ns - self._first_tick_ns < self.lag_ns:
                return None
            heard = [t for t in firsts if t is not None]
            self._fuse_from_ns = max(heard) if heard else self.horizon_ns(now_ns)
            self._follow_restart(self.stepper.tick(self._fuse_from_ns - int(START_WARMUP_S * NS_PER_S)))
        horizon = self.horizon_ns(now_ns)  # before they go: after a clock sent back, the old time's hold it at now
        self._forget_ahead(now_ns)
        batch = self.stepper.tick(horizon)
        if batch is None:
            return None
        self._follow_restart(batch)
        readings = side_by_side([self._buffers[i.sensor].on_grid(batch.stamps_ns, self.max_gap_ns)
                                 for i in self.inputs], len(batch))
        readings.values[batch.stamps_ns < self._fuse_from_ns] = np.nan
        for spec, fused in zip(self.inputs, np.isfinite(readings.values).T):
            if fused.any():  # arriving is not being fused: all of a sensor's samples can come late
                self.last_fused_ns[spec.sensor] = int(batch.stamps_ns[np.flatnonzero(fused)[-1]])
        estimates = as_interpolated(self.observer.update(batch.samples, readings.values, batch.contact_runs),
                                    readings.noise_share)
        if len(batch):
            for buffer in self._buffers.values():
                buffer.forget_before(int(batch.stamps_ns[-1]))
        return ObserverBatch(batch.stamps_ns, estimates, readings.noise_share, batch.restart)

    def _forget_ahead(self, now_ns: int) -> None:
        # ahead of the grid too: a clock stepped back a little is waited for, and the samples it had
        # not yet fused are its own (dropped, they were said to be another clock's)
        grid = self.stepper.grid_ns
        newest_ns = now_ns if grid is None else max(now_ns, grid)
        for sensor, buffer in self._buffers.items():
            self.ahead[sensor] += buffer.forget_after(newest_ns + self.lag_ns)

    def _follow_restart(self, batch: StepBatch | None) -> None:
        """Start the observer again from the model where the stepper restarted (the biases kept but at the start).

        Samples stamped past the new grid are from before the clock went back (a looped bag): kept,
        the newest of them held the horizon at now, so no late sensor was waited for, and every
        burst of the new time came in behind the grid, dropped as late, until the clock passed them.
        """
        if batch is not None and batch.restart is not None:
            self.observer.reset_from(self.stepper.model, keep_biases=batch.restart is not Restart.START)
            # the old time's stamps: kept, a clock sent back (a looped bag) read them as fused just now
            self.last_fused_ns = dict.fromkeys(self.last_fused_ns)
            if batch.restart is not Restart.START:  # the warm-up is the start's: a clock sent back fuses at once
                self._fuse_from_ns = 0
            grid = self.stepper.grid_ns
            self.fusing_since_ns = None if grid is None else max(grid, self._fuse_from_ns)
            if batch.restart is Restart.CLOCK_BACK and grid is not None:
                for buffer in self._buffers.values():
                    buffer.forget_after(grid)


def contact_force_level(estimating: bool, failed_ticks: int, silent: Sequence[str], sensors: Sequence[str],
                        mismatch: str | None) -> tuple[Level, str]:
    """The level and message of the contact force estimate's status, given the sensors ``silent`` of
    ``sensors`` (none of their readings fused within their timeout: none came, or every one came too
    late or ahead of ROS time, as from a bag played without use_sim_time).

    With every sensor silent the filter takes time updates only: what it publishes is the open-loop
    model's, which it said was OK with its 1 sigma grown to 2.4 N after 10 minutes (a review's finding).
    """
    if not estimating:
        return Level.STALE, "no estimate yet"
    if failed_ticks:
        return Level.ERROR, f"{failed_ticks} ticks failed since the last report"
    if silent and len(silent) == len(sensors):
        return Level.WARN, "no sensor's reading fused within its timeout: the estimate is the open-loop model's"
    if mismatch:
        return Level.WARN, f"model mismatch: {mismatch}"
    without = f", without {', '.join(silent)}" if silent else ""
    return Level.OK, f"estimating{without} (the static part is the model's: accelerometers cannot see it)"
