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

"""Finding the landing in the rotor commands: the window the paper's Table 3 compares.

The landing is the rotors' deceleration: from the last command at hover speed to the
first with the rotors stopped.  :class:`LandingDetector` finds it command by command (the
live comparator) and :func:`deceleration_window` runs the same detector over a recorded
track (replay), so both compare the same window of the same run.
"""
from __future__ import annotations

import math
import statistics
from collections import deque
from collections.abc import Iterable

import numpy as np

from hvtir_vibration.arrays import BoolArray, FloatArray
from hvtir_vibration.conversions import NS_PER_S

#: A command slower than this share of the reference speed leaves hover...
LEAVING_HOVER = 0.999
#: ... and one at or below this share of it has the rotors stopped.
STOPPED = 0.001
#: The reference (the hover) is the median mean rotor speed of the commands in the latest
#: HOVER_S (s).  The fastest command since the start, as before, was a climb's or the top of a
#: controller's jitter: with commands ±1 % about hover the window opened 2.4 s before the ramp,
#: and after a climb at 1.05 times hover 4.1 s before it (a review's figures).
HOVER_S = 0.5
#: Back at hover is the median of the commands since the window opened, of the latest BACK_S (s)
#: at most, at hover: a single command, a jitter's peak, dropped a slow ramp's window again and
#: again (on a 40 s ramp with ±1 % it opened 1.8 s late).
BACK_S = 0.1


class LandingDetector:
    """Command by command: the deceleration window (t_start, t_stop) when the rotors stop.

    The reference is the hover: the median mean rotor speed of the commands of the latest
    HOVER_S.  The window opens at the last command before the mean speed falls below
    ``LEAVING_HOVER`` of it (the reference is then held) and closes at the first command at or
    below ``STOPPED`` of it.  It is dropped if the speed stops falling first:
    - back at hover, the median of the commands since it opened (BACK_S of them at most) at
      hover: a dip, or jitter below the median, is no landing;
    - held, the median of the latest HOVER_S no longer below the one before: the hover after a
      climb.  A landing that pauses on its way is measured from the pause's end; a ramp of 40 s
      with ±1 % of jitter is found 0.25 s late, one of 100 s with it 15 s late, and one of 200 s
      without it 78 s late.

    Times are whole ns (ROS time live, since the first command offline): which commands a span
    holds is then decided exactly, and alike on both clocks.  In float times, absolute ns live
    (256 ns a step) and s offline rounded apart, and a command exactly HOVER_S before another
    (commands on exact periods, as under sim time) fell in the span on one side and out of it on
    the other: the live window opened up to 0.3 s from replay's (a review's figures).  The spans
    are of time, not of commands, so a 1 kHz command stream is read as a 100 Hz one.
    """

    def __init__(self) -> None:
        self._span = round(HOVER_S * NS_PER_S)
        self._back = round(BACK_S * NS_PER_S)
        self._recent: deque[tuple[int, float]] = deque()  # (t ns, mean speed) of the latest 2 HOVER_S
        self._reference = 0.0  # the hover a landing under way is measured from
        self._previous: int | None = None
        self._start: int | None = None
        self._opened_at = 0

    @property
    def started_at(self) -> int | None:
        """When the landing under way began (the last command at hover), None if none is."""
        return self._start

    def on_command(self, t: int, speeds_rads: FloatArray) -> tuple[int, int] | None:
        """The landing's window if this command ends one, else None.

        A command older than the one before is a clock that went back (a looped bag): what
        came before is another run's, and the detector starts again.
        """
        mean = float(np.mean(speeds_rads))
        if self._previous is not None and t < self._previous:
            self._recent.clear()
            self._start = self._previous = None
        self._recent.append((t, mean))
        while self._recent[0][0] <= t - 2.0 * self._span:
            self._recent.popleft()
        if self._start is None:
            self._reference = _median(m for u, m in self._recent if u > t - self._span)
            if self._previous is not None and mean < LEAVING_HOVER * self._reference:
                self._start, self._opened_at = self._previous, t
        elif self._back_at_hover(t) or self._held(t):
            self._start = None  # back at hover, or holding a new speed: no landing yet
        self._previous = t
        if self._start is not None and mean <= STOPPED * self._reference:
            window = (self._start, t)
            self._start = None
            self._recent.clear()
            return window
        return None

    def _back_at_hover(self, t: int) -> bool:
        """The median of the commands since the window opened (BACK_S of them at most) at hover."""
        since_open = _median(m for u, m in self._recent if u >= self._opened_at and u > t - self._back)
        return since_open >= LEAVING_HOVER * self._reference

    def _held(self, t: int) -> bool:
        """Whether the speed has stopped falling: open two spans, the latest span's median not below the one before."""
        if t - self._opened_at < 2.0 * self._span:
            return False
        before = _median(m for u, m in self._recent if t - 2.0 * self._span < u <= t - self._span)
        latest = _median(m for u, m in self._recent if u > t - self._span)
        return latest >= LEAVING_HOVER * before  # False where a gap left a span empty (NaN)


def _median(values: Iterable[float]) -> float:
    """The median of ``values``; NaN where there are none (numpy would warn).

    ``statistics.median``, the same mean of the middle two: numpy's cost twice as much for the
    50 commands of a span, taken at every command (27.5 against 14.1 µs a command, a script).
    """
    chosen = list(values)
    return float(statistics.median(chosen)) if chosen else math.nan


def deceleration(time_s: FloatArray, speeds_rads: FloatArray) -> tuple[float, float | None] | None:
    """The first landing's deceleration (s) in recorded commands (K,) s, (K, 4) rad/s: (start,
    stop), stop None when the commands end before the rotors stop (a bag cut during the
    landing); None if no landing starts."""
    seconds = np.asarray(time_s, dtype=float)
    ns = np.rint(seconds * NS_PER_S).astype(np.int64).tolist()
    at_s = dict(zip(ns, seconds.tolist()))  # the window in the caller's own times
    detector = LandingDetector()
    for t, speeds in zip(ns, np.asarray(speeds_rads, dtype=float)):
        window = detector.on_command(t, speeds)
        if window is not None:
            return at_s[window[0]], at_s[window[1]]
    return None if detector.started_at is None else (at_s[detector.started_at], None)


def deceleration_window(time_s: FloatArray, speeds_rads: FloatArray) -> tuple[float, float] | None:
    """The first landing's deceleration (s) in recorded commands (K,) s, (K, 4) rad/s; None if the rotors never stop."""
    found = deceleration(time_s, speeds_rads)
    return None if found is None or found[1] is None else (found[0], found[1])


#: Commands within this share of each other count as one steady speed (a controller's jitter
#: of ±1 % about hover is steady; 0.1 %, as before, found no hover and removed no bias) ...
STEADY = 0.03
#: ... the structure rings this long after a speed change before it is still (s) ...
SETTLE_S = 0.1
#: ... and a steady hover shorter than this (after settling) gives no bias worth removing (s).
MIN_STILL_S = 0.3


def _steady(speeds: FloatArray, reference: FloatArray) -> BoolArray:
    """Which rows of ``speeds`` (K, 4) are the speed ``reference`` (4,)."""
    scale = max(float(np.max(np.abs(reference))), 1e-9)
    deviation: FloatArray = np.max(np.abs(speeds - reference[None, :]), axis=1)
    return deviation <= STEADY * scale


def steady_hover(time_s: FloatArray, speeds_rads: FloatArray, before_s: float) -> tuple[float, float] | None:
    """The steady-speed stretch (s) of recorded commands that ends at ``before_s`` (the
    deceleration's start), less SETTLE_S at its start; None if it is shorter than MIN_STILL_S.

    In steady hover the vibration's mean is 0 (the unbalance is a sinusoid), so the mean of a
    measurement there is its bias.  A recording that began inside the landing has none, and
    then no bias is better than one estimated from the landing's own vibration.
    """
    t = np.asarray(time_s, dtype=float)
    speeds = np.asarray(speeds_rads, dtype=float)
    last = int(np.searchsorted(t, before_s, side="right")) - 1
    if last < 0:
        return None
    changed = np.flatnonzero(~_steady(speeds[:last + 1], speeds[last]))
    first = int(changed[-1]) + 1 if changed.size else 0
    start, end = float(t[first]) + SETTLE_S, float(before_s)
    return (start, end) if end - start >= MIN_STILL_S else None


def first_steady_stretch_end(time_s: FloatArray, speeds_rads: FloatArray) -> float | None:
    """When the commands first leave the first command's speed (s); None if they never do."""
    speeds = np.asarray(speeds_rads, dtype=float)
    changed = np.flatnonzero(~_steady(speeds, speeds[0]))
    return float(np.asarray(time_s, dtype=float)[changed[0]]) if changed.size else None
