"""The observer node's logic without rclpy: the contact force observer stepped to ROS time.

Its inputs come from a :class:`ModelStepper` of the nominal model, so commands, contacts,
clock jumps and stale commands follow the model node's rules exactly.  It runs ``lag_s``
behind ROS time: measured samples arrive in FIFO bursts, and a sample stamped inside that
window is still fused, in stamp order; one stamped before the grid already observed is
counted and dropped.  Each sensor's samples are interpolated onto the model's grid (its
chip clock is not the grid); a grid time with no sample within ``max_gap_s`` on both sides
is a missing sample (the observer runs a time update only there).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2

from hvtir_vibration.conversions import NS_PER_S
from hvtir_vibration.live.model_stepper import ModelStepper, Restart
from hvtir_vibration.mounting import Mounting
from hvtir_vibration.observe.kalman import ContactForceObserver, ObserverSamples


@dataclass(frozen=True)
class ObservedInput:
    """A measured sensor the observer fuses: its name, model point and mounting."""

    sensor: str
    point: str
    mounting: Mounting


@dataclass(frozen=True)
class ObserverBatch:
    """Estimates at grid stamps (K,) ns of ROS time."""

    stamps_ns: np.ndarray
    estimates: ObserverSamples
    restart: Restart | None = None

    def __len__(self) -> int:
        return len(self.stamps_ns)


class SampleBuffer:
    """One sensor's recent vertical specific force (m/s²) by stamp, sorted, for interpolation."""

    def __init__(self) -> None:
        self.stamps = np.zeros(0, dtype=np.int64)
        self.values = np.zeros(0)

    def add(self, stamps_ns: np.ndarray, values: np.ndarray) -> None:
        stamps = np.concatenate([self.stamps, np.asarray(stamps_ns, dtype=np.int64)])
        values = np.concatenate([self.values, np.asarray(values, dtype=float)])
        order = np.argsort(stamps, kind="stable")
        self.stamps, self.values = stamps[order], values[order]

    def on_grid(self, grid_ns: np.ndarray, max_gap_ns: int) -> np.ndarray:
        """Values at ``grid_ns``, linear between the samples around each; NaN where none is near."""
        if self.stamps.size == 0:
            return np.full(grid_ns.shape, np.nan)
        after = np.searchsorted(self.stamps, grid_ns, side="left")
        before = np.clip(after - 1, 0, self.stamps.size - 1)
        after = np.clip(after, 0, self.stamps.size - 1)
        t0, t1 = self.stamps[before], self.stamps[after]
        near = (grid_ns - t0 <= max_gap_ns) & (t1 - grid_ns <= max_gap_ns) & (t0 <= grid_ns) & (grid_ns <= t1)
        span = np.maximum(t1 - t0, 1)
        weight = np.where(t1 > t0, (grid_ns - t0) / span, 0.0)
        values = self.values[before] + weight * (self.values[after] - self.values[before])
        return np.where(near, values, np.nan)

    def forget_before(self, stamp_ns: int) -> None:
        """Drop samples no later grid time can need (the last one before ``stamp_ns`` stays)."""
        keep = max(int(np.searchsorted(self.stamps, stamp_ns, side="left")) - 1, 0)
        self.stamps, self.values = self.stamps[keep:], self.values[keep:]


class ObserverStepper:
    """Steps ``observer`` on the grid of ``stepper`` (the nominal model's) up to ``lag_s`` before now."""

    def __init__(self, stepper: ModelStepper, observer: ContactForceObserver, inputs: Sequence[ObservedInput],
                 *, lag_s: float = 0.05, max_gap_s: float = 0.0015):
        self.stepper = stepper
        self.observer = observer
        self.inputs = tuple(inputs)
        self.lag_ns = int(lag_s * NS_PER_S)
        self.max_gap_ns = int(max_gap_s * NS_PER_S)
        self._buffers = {i.sensor: SampleBuffer() for i in self.inputs}
        #: samples stamped before the grid already observed: too late to fuse
        self.late = {i.sensor: 0 for i in self.inputs}
        self.received = {i.sensor: 0 for i in self.inputs}

    def add_measured(self, sensor: str, stamps_ns: np.ndarray, accel_mps2: np.ndarray) -> None:
        """A burst of sensor ``sensor``'s samples: stamps (K,) ns, specific force (K, 3) in its frame."""
        spec = next(i for i in self.inputs if i.sensor == sensor)
        stamps = np.asarray(stamps_ns, dtype=np.int64)
        vertical = spec.mounting.vertical(np.asarray(accel_mps2, dtype=float).reshape(-1, 3))
        grid = self.stepper.grid_ns
        fresh = np.ones(stamps.shape, dtype=bool) if grid is None else stamps > grid - self.max_gap_ns
        self.late[sensor] += int(np.count_nonzero(~fresh))
        self.received[sensor] += int(stamps.size)
        self._buffers[sensor].add(stamps[fresh], vertical[fresh])

    def tick(self, now_ns: int) -> ObserverBatch | None:
        """Estimates at every grid sample up to ``now_ns - lag``; None before time starts."""
        batch = self.stepper.tick(int(now_ns) - self.lag_ns)
        if batch is None:
            return None
        if batch.restart is not None:
            self.observer.reset_from(self.stepper.model)
        self.observer.set_contacts(self.stepper.model.engaged)
        measured = np.column_stack([self._buffers[i.sensor].on_grid(batch.stamps_ns, self.max_gap_ns)
                                    for i in self.inputs]) if len(batch) else np.zeros((0, len(self.inputs)))
        estimates = self.observer.update(batch.samples.inputs, measured)
        if len(batch):
            for buffer in self._buffers.values():
                buffer.forget_before(int(batch.stamps_ns[-1]))
        return ObserverBatch(batch.stamps_ns, estimates, batch.restart)


class NisWindow:
    """One sensor's normalised innovation squared over the last ``window_s``, with its 95 % band.

    For a filter whose model explains the measurement, each NIS is chi-square with one
    degree of freedom, so the mean of n of them lies in chi2(n)'s 2.5–97.5 % quantiles over
    n nineteen times in twenty (innovations of a consistent filter are white).  Above the
    band the model no longer explains the measurement; below it, the filter expects more
    disturbance than there is.
    """

    def __init__(self, window_s: float, dt_s: float):
        self.size = max(int(round(window_s / dt_s)), 1)
        self._values = np.zeros(0)

    def add(self, nis: np.ndarray) -> None:
        values = np.asarray(nis, dtype=float)
        self._values = np.concatenate([self._values, values[np.isfinite(values)]])[-self.size:]

    @property
    def count(self) -> int:
        return int(self._values.size)

    def mean(self) -> float:
        return float(self._values.mean()) if self._values.size else float("nan")

    def band(self) -> tuple[float, float]:
        n = max(self.count, 1)
        return float(chi2.ppf(0.025, n) / n), float(chi2.ppf(0.975, n) / n)

    def in_band(self) -> bool | None:
        """None until the window is full."""
        if self.count < self.size:
            return None
        low, high = self.band()
        return low <= self.mean() <= high
