"""The comparator node's pairing of predicted and measured samples of one sensor.

The prediction arrives on the model's dt grid, the measurement on the sensor's FIFO
stamps, each on its own topic and in its own bursts.  Measured samples wait until the
prediction covers their stamp (shifted by the configured lag), then the prediction is
interpolated there and the pair goes to the :class:`~hvtir_vibration.compare.StreamingComparator`.
Nothing is dropped silently: every measured sample that cannot be paired is counted
under the reason why.

Both signals are reduced to vertical vibration the same way (``MeasuredVibration``: the
measured sensor's mounting, minus g), since the model publishes its virtual IMU in the
real sensor's frame.  Times inside the comparator are seconds since the pair's *epoch*,
the stamp of its first measured sample; the landing and still windows are given in that
time base.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from hvtir_vibration.compare import (
    CompareError,
    MeasuredVibration,
    PairMetrics,
    StillBias,
    StreamingComparator,
    interpolate,
)
from hvtir_vibration.conversions import NS_PER_S, seconds_to_ns

#: A measured stamp this far behind the previous one is a clock jump back (bag loop),
#: which restarts the pair; smaller steps back are out-of-order samples.
RESTART_BACKWARDS_S = 1.0


@dataclass(frozen=True)
class PairSettings:
    """How one pair is compared (seconds; windows relative to the pair's epoch)."""

    sliding_window_s: float = 10.0
    landing_window_s: tuple[float, float] = (0.0, 30.0)
    max_rate_hz: float = 1200.0
    lag_s: float = 0.0
    max_wait_s: float = 0.5
    prediction_history_s: float = 2.0
    still_interval_s: tuple[float, float] | None = None


@dataclass
class PairCounters:
    """Measured samples by fate, and restarts."""

    paired: int = 0
    before_prediction: int = 0  # older than any buffered prediction
    timed_out: int = 0  # the prediction did not cover them within max_wait_s
    out_of_order: int = 0  # stamp not after the previous measured stamp
    calibrating: int = 0  # inside the still interval: used for the bias only
    restarts: int = 0
    predicted: int = 0


@dataclass
class _Stream:
    """(stamp ns, vertical vibration m/s^2) samples in stamp order."""

    samples: deque = field(default_factory=deque)

    @property
    def latest_ns(self) -> int | None:
        return self.samples[-1][0] if self.samples else None

    @property
    def earliest_ns(self) -> int | None:
        return self.samples[0][0] if self.samples else None


class LivePair:
    """Predicted vs measured vertical vibration of one sensor, paired as samples arrive."""

    def __init__(self, name: str, vibration: MeasuredVibration, settings: PairSettings):
        self.name = name
        self.vibration = vibration
        self.settings = settings
        self.counters = PairCounters()
        self._lag_ns = seconds_to_ns(settings.lag_s)
        self._restart()

    def _restart(self) -> None:
        s = self.settings
        self.comparator = StreamingComparator(
            s.sliding_window_s, s.max_rate_hz, landing_window_s=s.landing_window_s, lag_s=s.lag_s,
        )
        self._still = StillBias(s.still_interval_s) if s.still_interval_s is not None else None
        self._predicted = _Stream()
        self._measured = _Stream()
        self._last_measured_ns: int | None = None
        self.epoch_ns: int | None = None

    # -- input ---------------------------------------------------------------------------
    def _vertical(self, accel_mps2: np.ndarray) -> np.ndarray:
        return self.vibration.uncorrected(np.atleast_2d(accel_mps2))

    def add_predicted(self, stamps_ns: np.ndarray, accel_mps2: np.ndarray) -> None:
        """Predicted specific force (K, 3) m/s^2 in the sensor's frame at grid stamps (K,) ns."""
        vertical = self._vertical(accel_mps2)
        for stamp, value in zip(np.atleast_1d(stamps_ns), vertical):
            stamp = int(stamp)
            latest = self._predicted.latest_ns
            if latest is not None and stamp <= latest:
                # the model restarted (its clock jumped back): older predictions no longer apply
                self._predicted.samples.clear()
            self._predicted.samples.append((stamp, float(value)))
            self.counters.predicted += 1
        history_ns = seconds_to_ns(self.settings.prediction_history_s)
        newest = self._predicted.latest_ns
        while newest is not None and self._predicted.samples[0][0] < newest - history_ns:
            self._predicted.samples.popleft()

    def add_measured(self, stamps_ns: np.ndarray, accel_mps2: np.ndarray) -> None:
        """Measured specific force (K, 3) m/s^2 at sensor stamps (K,) ns."""
        vertical = self._vertical(accel_mps2)
        for stamp, value in zip(np.atleast_1d(stamps_ns), vertical):
            stamp = int(stamp)
            last = self._last_measured_ns
            if last is not None and stamp <= last:
                if last - stamp > RESTART_BACKWARDS_S * NS_PER_S:
                    self.counters.restarts += 1
                    self._restart()
                else:
                    self.counters.out_of_order += 1
                    continue
            if self.epoch_ns is None:
                self.epoch_ns = stamp
            self._measured.samples.append((stamp, float(value)))
            self._last_measured_ns = stamp

    # -- pairing -------------------------------------------------------------------------
    def drain(self) -> int:
        """Pair every measured sample the prediction now covers; returns how many went to the comparator."""
        pending = self._measured.samples
        if not pending:
            return 0
        pred = self._predicted.samples
        if not pred:
            self._expire(None)
            return 0
        first_ns, last_ns = pred[0][0], pred[-1][0]
        ready_t, ready_v = [], []
        while pending and pending[0][0] - self._lag_ns <= last_ns:
            stamp, value = pending.popleft()
            if stamp - self._lag_ns < first_ns:
                self.counters.before_prediction += 1
                continue
            ready_t.append(stamp)
            ready_v.append(value)
        if pending:
            self._expire(last_ns + self._lag_ns)
        if not ready_t:
            return 0
        pred_t = np.array([p[0] for p in pred], dtype=np.int64)
        pred_v = np.array([p[1] for p in pred])
        meas_t = np.array(ready_t, dtype=np.int64)
        predicted = interpolate(self._seconds(pred_t), pred_v, self._seconds(meas_t - self._lag_ns))
        return self._push(self._seconds(meas_t), predicted, np.array(ready_v))

    def _expire(self, covered_ns: int | None) -> None:
        """Drop waiting samples the prediction (covering up to ``covered_ns``) has left
        uncovered for longer than max_wait_s (of measured time)."""
        pending = self._measured.samples
        limit = pending[-1][0] - seconds_to_ns(self.settings.max_wait_s)
        while pending and pending[0][0] < limit and (covered_ns is None or pending[0][0] - self._lag_ns > covered_ns):
            pending.popleft()
            self.counters.timed_out += 1

    def _seconds(self, stamps_ns: np.ndarray) -> np.ndarray:
        return (stamps_ns - self.epoch_ns) / NS_PER_S

    def _push(self, t_s: np.ndarray, pred: np.ndarray, meas: np.ndarray) -> int:
        if self._still is not None:
            self._still.push(t_s, meas)
            still_end = self._still.still_interval_s[1]
            after = t_s > still_end
            self.counters.calibrating += int(np.count_nonzero(~after))
            if not self._still.ready:
                return 0
            bias = self._still.bias_mps2
            t_s, pred, meas = t_s[after], pred[after], meas[after] - bias
        if t_s.size:
            self.comparator.push(t_s, pred, meas)
        self.counters.paired += int(t_s.size)
        return int(t_s.size)

    # -- output --------------------------------------------------------------------------
    @property
    def bias_mps2(self) -> float:
        return self._still.bias_mps2 if self._still is not None and self._still.ready else 0.0

    def metrics(self) -> dict[str, PairMetrics | None]:
        """Sliding and landing metrics; None for a window without enough samples yet."""
        result: dict[str, PairMetrics | None] = {}
        windows = (("sliding", self.comparator.sliding_metrics), ("landing", self.comparator.landing_metrics))
        for window, compute in windows:
            try:
                result[window] = compute()
            except CompareError:
                result[window] = None
        return result


def metric_labels() -> tuple[str, ...]:
    """Labels of :func:`metric_values`, as carried in the Float64MultiArray layout."""
    fields = tuple(PairMetrics.__dataclass_fields__)
    return tuple(f"{window}.{name}" for window in ("sliding", "landing") for name in fields)


def metric_values(metrics: dict[str, PairMetrics | None]) -> np.ndarray:
    """The numbers of :func:`metric_labels` (nan for undefined metrics and empty windows)."""
    fields = tuple(PairMetrics.__dataclass_fields__)
    values = []
    for window in ("sliding", "landing"):
        m = metrics.get(window)
        values.extend(float(getattr(m, name)) if m is not None else math.nan for name in fields)
    return np.array(values)
