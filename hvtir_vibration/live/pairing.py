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

"""The comparator node's pairing of predicted and measured samples of one sensor.

The prediction arrives on the model's dt grid, the measurement on the sensor's FIFO
stamps, each on its own topic and in its own bursts.  Measured samples wait until the
prediction covers their stamp (shifted by the configured lag), then the prediction is
interpolated there and the pair goes to the sliding-window
:class:`~hvtir_vibration.compare.StreamingComparator`.  Nothing is dropped silently:
every measured sample that cannot be paired is counted under the reason why.

Both signals are reduced to vertical vibration the same way (``MeasuredVibration``: the
measured sensor's mounting, minus g), since the model publishes its virtual IMU in the
real sensor's frame.  Both are also kept, as received, for ``history_s``: a landing's
summary is computed from them by replay's own :class:`~hvtir_vibration.compare.Comparator`
(lag search, low-pass, window) with the bias replay takes by default, over the steady
hover before the landing in the commands (:class:`CommandHistory`), so the live summary
and replay of a recording agree.
Times inside the comparator are seconds since the pair's *epoch*, the stamp of its first
measured sample; the still interval is given in that time base.
"""
from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from hvtir_vibration.arrays import FloatArray, IntArray
from hvtir_vibration.compare import (
    Comparator,
    CompareError,
    MeasuredVibration,
    PairMetrics,
    Series,
    StillBias,
    StreamingComparator,
    below_noise,
    interpolate,
    mean_in_interval,
    steady_hover,
    without_ratios,
)
from hvtir_vibration.conversions import NS_PER_S, seconds_to_ns
from hvtir_vibration.errors import HvtirError
from hvtir_vibration.live.model_stepper import MAX_HOLD_BACK_S


@dataclass(frozen=True)
class PairSettings:
    """How one pair is compared (seconds; the still interval relative to the pair's epoch).

    ``noise_stddev_mps2`` is the sensor's noise (1σ): a window whose predicted vibration
    has an IQR below that of the noise (1.349σ) is *below noise*, and gets no ratios.
    ``max_lag_s`` and ``lowpass_hz`` apply to the landing summary, as in replay.
    """

    sliding_window_s: float = 10.0
    max_rate_hz: float = 1200.0
    lag_s: float = 0.0
    max_wait_s: float = 0.5
    history_s: float = 60.0
    still_interval_s: tuple[float, float] | None = None
    noise_stddev_mps2: float = 0.0
    max_lag_s: float | None = None
    lowpass_hz: float | None = None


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
    measured: int = 0


@dataclass(frozen=True)
class WindowReport:
    """Metrics of one window, or why there are none; ``below_noise``: ratios left out."""

    metrics: PairMetrics | None
    below_noise: bool = False
    reason: str = ""


#: Prediction samples taken on each side of the measured ones to pair (``_History.around``).
AROUND = 3


class _History:
    """(stamp ns, value) samples in stamp order; ``first_index`` counts the dropped ones.

    One buffer that grows by doubling and drops from the front by moving an offset, so
    appending a drain's worth of samples to a minute of history copies only those samples.
    """

    def __init__(self) -> None:
        self._stamps = np.empty(1024, dtype=np.int64)
        self._values = np.empty(1024)
        self._start = self._end = 0
        self.first_index = 0

    def __len__(self) -> int:
        return self._end - self._start

    @property
    def stamps_ns(self) -> IntArray:
        return self._stamps[self._start:self._end]

    @property
    def values(self) -> FloatArray:
        return self._values[self._start:self._end]

    def extend(self, stamps_ns: IntArray, values: FloatArray) -> None:
        k, size = len(stamps_ns), len(self)
        if self._end + k > self._stamps.size:
            capacity = max(self._stamps.size, 2 * (size + k))
            stamps, kept = np.empty(capacity, dtype=np.int64), np.empty(capacity)
            stamps[:size], kept[:size] = self.stamps_ns, self.values
            self._stamps, self._values, self._start, self._end = stamps, kept, 0, size
        self._stamps[self._end:self._end + k] = stamps_ns
        self._values[self._end:self._end + k] = values
        self._end += k

    def drop_before(self, t_min_ns: int) -> None:
        dropped = int(np.searchsorted(self.stamps_ns, t_min_ns, side="left"))
        self._start += dropped
        self.first_index += dropped

    def clear(self) -> None:
        self.first_index += len(self)
        self._start = self._end = 0

    def since(self, index: int) -> tuple[IntArray, FloatArray]:
        start = max(index - self.first_index, 0)
        return self.stamps_ns[start:], self.values[start:]

    def around(self, first_ns: int, last_ns: int) -> tuple[IntArray, FloatArray]:
        """The samples in [first_ns, last_ns] and AROUND more on each side: what interpolation there needs,
        with enough of the usual step to tell a gap by (the two edges of one alone looked like the step)."""
        stamps = self.stamps_ns
        lo = max(int(np.searchsorted(stamps, first_ns, side="right")) - AROUND, 0)
        hi = int(np.searchsorted(stamps, last_ns, side="left")) + AROUND
        return stamps[lo:hi], self.values[lo:hi]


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
        self.comparator = StreamingComparator(s.sliding_window_s, s.max_rate_hz, lag_s=s.lag_s)
        self._still = StillBias(s.still_interval_s) if s.still_interval_s is not None else None
        self._predicted = _History()
        self._measured = _History()
        self._next_unpaired = 0  # index into _measured of the first sample still waiting
        self.epoch_ns: int | None = None

    # -- input ---------------------------------------------------------------------------
    def _vertical(self, accel_mps2: FloatArray) -> FloatArray:
        return self.vibration.uncorrected(np.atleast_2d(accel_mps2))

    def add_predicted(self, stamps_ns: IntArray, accel_mps2: FloatArray) -> None:
        """Predicted specific force (K, 3) m/s^2 in the sensor's frame at grid stamps (K,) ns."""
        stamps = np.atleast_1d(np.asarray(stamps_ns, dtype=np.int64))
        if stamps.size == 0:
            return
        vertical = self._vertical(accel_mps2)
        held = self._predicted.stamps_ns[-1:]
        steps_back = np.flatnonzero(np.diff(np.concatenate([held, stamps])) <= 0)
        if steps_back.size:
            # the model restarted (its clock jumped back): older predictions no longer apply
            self._predicted.clear()
            start = int(steps_back[-1]) + (1 - held.size)  # diff index -> index into stamps
            stamps, vertical = stamps[start:], vertical[start:]
        self._predicted.extend(stamps, vertical)
        self.counters.predicted += int(stamps.size)
        self._predicted.drop_before(int(stamps[-1]) - seconds_to_ns(self._kept_s))

    @property
    def _kept_s(self) -> float:
        return max(self.settings.history_s, self.settings.max_wait_s)

    def add_measured(self, stamps_ns: IntArray, accel_mps2: FloatArray) -> None:
        """Measured specific force (K, 3) m/s^2 at sensor stamps (K,) ns."""
        stamps = np.atleast_1d(np.asarray(stamps_ns, dtype=np.int64))
        if stamps.size == 0:
            return
        vertical = self._vertical(accel_mps2)
        self.counters.measured += int(stamps.size)
        last = self._measured.stamps_ns[-1] if len(self._measured) else None
        if (last is None or stamps[0] > last) and np.all(np.diff(stamps) > 0):
            self._append_measured(stamps, vertical)  # the usual case: one sensor, in order
            return
        for stamp, value in zip(stamps, vertical):  # out of order or a clock jump: sample by sample
            last = self._measured.stamps_ns[-1] if len(self._measured) else None
            if last is not None and stamp <= last:
                # as the model takes a clock: further back is a jump (a bag looped), nearer a step
                if last - stamp > MAX_HOLD_BACK_S * NS_PER_S:
                    self.counters.restarts += 1
                    self._restart()
                else:
                    self.counters.out_of_order += 1
                    continue
            self._append_measured(np.array([stamp]), np.array([value]))

    def _append_measured(self, stamps: IntArray, vertical: FloatArray) -> None:
        if self.epoch_ns is None:
            self.epoch_ns = int(stamps[0])
        if self._still is not None:
            # the bias is the sensor's: every measured sample counts as it comes, paired or not (taken
            # once the prediction covered it, a prediction later than max_wait_s left the bias at 0)
            self._still.push(self._seconds(stamps), vertical)
        self._measured.extend(stamps, vertical)
        self._measured.drop_before(int(stamps[-1]) - seconds_to_ns(self._kept_s))
        # those no prediction covered before they aged out of the history (a clock leaping past it)
        self.counters.timed_out += max(0, self._measured.first_index - self._next_unpaired)
        self._next_unpaired = max(self._next_unpaired, self._measured.first_index)

    # -- pairing -------------------------------------------------------------------------
    def drain(self) -> int:
        """Pair every measured sample the prediction now covers; returns how many went to the comparator."""
        stamps, values = self._measured.since(self._next_unpaired)
        if stamps.size == 0:
            return 0
        pred = self._predicted
        if len(pred) == 0:
            self._expire(stamps)
            return 0
        first_ns, last_ns = int(pred.stamps_ns[0]), int(pred.stamps_ns[-1])
        shifted = stamps - self._lag_ns
        covered = int(np.searchsorted(shifted, last_ns, side="right"))
        before = int(np.count_nonzero(shifted[:covered] < first_ns))
        self.counters.before_prediction += before
        self._next_unpaired += covered
        if covered < stamps.size:
            self._expire(stamps[covered:])
        ready_t, ready_v = stamps[before:covered], values[before:covered]
        if ready_t.size == 0:
            return 0
        shifted_ready = ready_t - self._lag_ns
        pred_t, pred_v = pred.around(int(shifted_ready[0]), int(shifted_ready[-1]))
        predicted = interpolate(self._seconds(pred_t), pred_v, self._seconds(shifted_ready))
        return self._push(self._seconds(ready_t), predicted, ready_v)

    def _expire(self, waiting_ns: IntArray) -> None:
        """Give up on waiting (uncovered) samples older than max_wait_s of measured time."""
        limit = int(waiting_ns[-1]) - seconds_to_ns(self.settings.max_wait_s)
        expired = int(np.searchsorted(waiting_ns, limit, side="left"))
        self.counters.timed_out += expired
        self._next_unpaired += expired

    def _seconds(self, stamps_ns: IntArray) -> FloatArray:
        assert self.epoch_ns is not None, "the first measured sample sets it, before any is paired"
        return (stamps_ns - self.epoch_ns) / NS_PER_S

    def _push(self, t_s: FloatArray, pred: FloatArray, meas: FloatArray) -> int:
        if self._still is not None:
            after = t_s > self._still.still_interval_s[1]
            self.counters.calibrating += int(np.count_nonzero(~after))
            if not self._still.ready:
                return 0
            t_s, pred, meas = t_s[after], pred[after], meas[after] - self.bias_mps2
        if t_s.size:
            self.comparator.push(t_s, pred, meas)
        self.counters.paired += int(t_s.size)
        return int(t_s.size)

    # -- output --------------------------------------------------------------------------
    @property
    def bias_mps2(self) -> float:
        """The still interval's mean once it is over; 0 (none removed) if it held no finite sample."""
        return self._still.bias_mps2 if self._still is not None and self._still.ready and self.still_samples else 0.0

    @property
    def still_samples(self) -> int:
        """The finite measured samples the still interval held (so far)."""
        return self._still.samples if self._still is not None else 0

    def _gated(self, metrics: PairMetrics) -> WindowReport:
        if below_noise(metrics, self.settings.noise_stddev_mps2):
            return WindowReport(without_ratios(metrics), below_noise=True, reason="below noise")
        return WindowReport(metrics)

    def sliding(self) -> WindowReport:
        """The sliding window's metrics (ratios left out below noise)."""
        try:
            return self._gated(self.comparator.sliding_metrics())
        except CompareError as exc:
            return WindowReport(None, reason=str(exc))

    def covers(self, t_end_ns: int) -> bool:
        """Whether both streams have passed ``t_end_ns`` (plus the lag search), so a window ending there is complete."""
        margin = seconds_to_ns(self.settings.max_lag_s or 0.0) + abs(self._lag_ns)
        return all(len(h) and int(h.stamps_ns[-1]) >= t_end_ns + margin for h in (self._predicted, self._measured))

    def summarise(self, window_ns: tuple[int, int], still_ns: tuple[int, int] | None) -> WindowReport:
        """Metrics over ``window_ns`` (ROS time) from the kept history, computed as replay computes them:
        the bias is the measured mean over ``still_ns`` (``CommandHistory.hover_before_ns``; None: none removed)."""
        if self.epoch_ns is None or len(self._predicted) == 0:
            return WindowReport(None, reason="no samples")
        if not window_ns[1] > window_ns[0]:
            return WindowReport(None, reason=f"the landing's window ends at or before its start ({window_ns} ns)")
        # the part of the window that has samples is compared, as replay compares it (a suite started
        # during a landing), unless the samples before them were dropped: then it is not the same part
        if any(h.stamps_ns[0] > window_ns[0] and h.first_index > 0 for h in (self._measured, self._predicted)):
            return WindowReport(None, reason=f"the window starts before the kept history (history_s = "
                                             f"{self.settings.history_s:g} s)")
        try:
            bias = 0.0
            if still_ns is not None:
                s0, s1 = self._seconds(np.array(still_ns, dtype=np.int64))
                bias = mean_in_interval(self._seconds(self._measured.stamps_ns), self._measured.values,
                                        (float(s0), float(s1)))
        except CompareError as exc:
            return WindowReport(None, reason=f"the steady hover before the landing: {exc}")
        t0, t1 = self._seconds(np.array(window_ns, dtype=np.int64))
        try:
            comparator = Comparator(
                window_s=(float(t0), float(t1)), max_lag_s=self.settings.max_lag_s,
                lowpass_hz=self.settings.lowpass_hz,
            )
            predicted = Series(self._seconds(self._predicted.stamps_ns), self._predicted.values)
            measured = Series(self._seconds(self._measured.stamps_ns), self._measured.values - bias)
            return self._gated(comparator.compare_pair(predicted, measured))
        except HvtirError as exc:  # a window or setting these samples cannot take (a low-pass past their Nyquist)
            return WindowReport(None, reason=str(exc))


@dataclass(frozen=True)
class LandingSpan:
    """A landing's window and the steady hover before it (ROS time, ns; None: no hover, no bias removed)."""

    window_ns: tuple[int, int]
    still_ns: tuple[int, int] | None


class CommandHistory:
    """The rotor commands of the last ``history_s`` (ROS time, ns; rad/s), for the still interval of a landing."""

    def __init__(self, history_s: float):
        self.history_ns = seconds_to_ns(history_s)
        self._stamps: deque[int] = deque()
        self._speeds: deque[FloatArray] = deque()

    def add(self, stamp_ns: int, speeds_rads: FloatArray) -> None:
        if self._stamps and stamp_ns < self._stamps[-1]:  # a clock jump back: what came before is no hover of this
            self._stamps.clear()
            self._speeds.clear()
        self._stamps.append(int(stamp_ns))
        self._speeds.append(np.asarray(speeds_rads, dtype=float))
        while self._stamps[0] < self._stamps[-1] - self.history_ns:
            self._stamps.popleft()
            self._speeds.popleft()

    def hover_before_ns(self, before_ns: int) -> tuple[int, int] | None:
        """The steady hover (ns) that ends at ``before_ns``, found as replay finds its still interval
        (``compare.steady_hover``); None if the commands hold none."""
        if not self._stamps:
            return None
        origin = self._stamps[0]
        stamps = (np.array(self._stamps, dtype=np.int64) - origin) / NS_PER_S
        hover = steady_hover(stamps, np.vstack(self._speeds), (int(before_ns) - origin) / NS_PER_S)
        return None if hover is None else (origin + seconds_to_ns(hover[0]), origin + seconds_to_ns(hover[1]))


_WINDOWS = ("sliding", "landing")


def metric_labels() -> tuple[str, ...]:
    """Labels of :func:`metric_values`, as carried in the Float64MultiArray layout."""
    fields = (*PairMetrics.__dataclass_fields__, "below_noise")
    return tuple(f"{window}.{name}" for window in _WINDOWS for name in fields)


def metric_values(reports: Mapping[str, WindowReport | None]) -> FloatArray:
    """The numbers of :func:`metric_labels` (nan for undefined metrics and empty windows)."""
    fields = tuple(PairMetrics.__dataclass_fields__)
    values: list[float] = []
    for window in _WINDOWS:
        report = reports.get(window)
        m = report.metrics if report is not None else None
        values.extend(float(getattr(m, name)) if m is not None else math.nan for name in fields)
        values.append(float(report.below_noise) if report is not None and m is not None else math.nan)
    return np.array(values)
