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

"""Stamps for FIFO samples on the chip's own sample clock, from polled read times.

The FIFO holds no time, and the chip's oscillator runs up to a few per cent off its
nominal rate, so stamping each sample with the time it was read would both jitter by a
read interval and drift.  As in the Linux kernel (``inv_sensors_timestamp``), the
period is measured from read times and sample counts over long spans, each span accepted
only within ``tolerance`` of nominal, and successive samples are one period apart, pulled
towards the read times by a correction that is bounded per read.

Polling without the INT pin, all that is known of the newest sample is that it was taken
in the period before the FIFO count latched, somewhere in ``[read_start, read_end]``;
the estimator aims it at the middle of that interval, half a period before the read, when
the read was short, and pulls it within ``(read_start - period, read_end]`` when it was long.
The spacing of stamps is held within ``period * (1 ± tolerance)``, so stamps never go
backwards, never jump, and follow a clock that is off by less than ``tolerance``.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.mpu6050.errors import Mpu6050ConfigError


class SampleClock:
    """Estimates the chip's sample period and stamps the samples each read delivers."""

    def __init__(
        self,
        nominal_period_s: float,
        *,
        tolerance: float = 0.02,
        gain: float = 0.1,
        span_samples: int = 200,
        spans: int = 8,
    ):
        if not nominal_period_s > 0.0:
            raise Mpu6050ConfigError(f"sample period must be > 0 s, got {nominal_period_s!r}")
        if not 0.0 < tolerance < 0.5 or not 0.0 < gain <= 1.0:
            raise Mpu6050ConfigError(
                f"stamp tolerance must be in (0, 0.5) and gain in (0, 1], got {tolerance}, {gain}"
            )
        self.nominal_period_s = float(nominal_period_s)
        self.tolerance = float(tolerance)
        self.gain = float(gain)
        self.span_samples = int(span_samples)
        self._period_s = self.nominal_period_s
        #: (time of a read, samples delivered up to it) at span boundaries.
        self._anchors: deque[tuple[float, int]] = deque(maxlen=int(spans) + 1)
        self._delivered = 0
        self._last_stamp_s: float | None = None
        self._floor_s = -math.inf
        self._started_s = -math.inf

    @property
    def period_s(self) -> float:
        return self._period_s

    @property
    def last_stamp_s(self) -> float | None:
        return self._last_stamp_s

    def restart(self, at_s: float) -> None:
        """The FIFO was emptied at ``at_s``: realign on the next read, keep the period."""
        self._anchors.clear()
        self._delivered = 0
        self._last_stamp_s = None
        self._started_s = float(at_s)

    def quiet_for_s(self, now_s: float) -> float:
        """Time since the last stamped sample, or since the restart before the first one."""
        reference = self._last_stamp_s if self._last_stamp_s is not None else self._started_s
        return now_s - reference

    def samples_produced_since_last(self, now_s: float) -> int:
        """How many samples the chip took after the last stamped one (or the restart) until ``now_s``."""
        quiet_s = self.quiet_for_s(now_s)
        return max(0, math.floor(quiet_s / self._period_s)) if math.isfinite(quiet_s) else 0

    def stamp(self, count: int, read_start_s: float, read_end_s: float) -> FloatArray:
        """Stamps (s) of ``count`` samples whose FIFO count latched within [read_start, read_end]."""
        if count <= 0:
            return np.empty(0)
        period = self._period_s
        target_newest = 0.5 * (read_start_s + read_end_s) - 0.5 * period
        steps = np.arange(1, count + 1, dtype=float)
        if self._last_stamp_s is None:
            # After a FIFO reset, no sample predates the reset or the stamps already issued.
            lower = max(self._started_s, self._floor_s + period * (1.0 - self.tolerance))
            first = max(target_newest - period * (count - 1), lower)
            stamps = first + period * (steps - 1.0)
        else:
            # A read that took longer than a period says little about when the count latched ...
            predicted = self._last_stamp_s + period * count
            informative = read_end_s - read_start_s <= period
            if informative:
                error = self.gain * (target_newest - predicted)
            else:
                # ... but it bounds it: the newest sample was in the FIFO when the count latched,
                # before the read ended, and the next one was not, a period after it began.  On a
                # loaded machine most reads are held up; trusting none, the stamps drifted with
                # the period's error until they ran ahead of the reads that delivered them.
                earliest = read_start_s - period * (1.0 + self.tolerance)
                error = min(0.0, read_end_s - predicted) + max(0.0, earliest - predicted)
            bound = self.tolerance * period * count
            correction = min(bound, max(-bound, error))
            stamps = self._last_stamp_s + (period + correction / count) * steps
        self._last_stamp_s = float(stamps[-1])
        self._floor_s = self._last_stamp_s
        self._delivered += count
        if read_end_s - read_start_s <= period:
            self._update_period(0.5 * (read_start_s + read_end_s))
        return stamps

    def _update_period(self, read_mid_s: float) -> None:
        if not self._anchors:
            self._anchors.append((read_mid_s, self._delivered))
            return
        span_start_s, span_start_count = self._anchors[-1]
        samples = self._delivered - span_start_count
        if samples < self.span_samples:
            return
        span_period = (read_mid_s - span_start_s) / samples
        if abs(span_period / self.nominal_period_s - 1.0) >= self.tolerance:
            # A stalled or bursty span: start measuring afresh rather than average it in.
            self._anchors.clear()
        self._anchors.append((read_mid_s, self._delivered))
        if len(self._anchors) >= 2:
            (t0, n0), (t1, n1) = self._anchors[0], self._anchors[-1]
            self._period_s = (t1 - t0) / (n1 - n0)
