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

"""Health of a live node as diagnostic statuses: levels, input freshness, rates.

Nodes describe their health with :class:`Status` values; the rclpy layer turns them into
``diagnostic_msgs/DiagnosticArray`` through ``conversions.diagnostic_status`` (which maps
the level to rclpy's bytes or rosbags' int).
"""
from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.conversions import NS_PER_S


class Level(IntEnum):
    """diagnostic_msgs/DiagnosticStatus levels."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


@dataclass(frozen=True)
class Status:
    """One DiagnosticStatus: ``values`` are shown as key/value text."""

    level: Level
    name: str
    message: str
    hardware_id: str = ""
    values: Mapping[str, object] = field(default_factory=dict)


def worst(levels: Iterable[Level]) -> Level:
    """The most severe level; STALE counts as worse than ERROR, as in diagnostic_aggregator."""
    return max(levels, default=Level.OK)


@dataclass(frozen=True)
class LogLine:
    """A console line for a status whose level changed: ``level`` says how loud (OK: info, STALE: warning)."""

    level: Level
    text: str


class StatusLog:
    """Which statuses a node also logs, so that a console shows a sensor going down, samples lost
    or an input going silent, and the recovery, without reading /diagnostics.

    The first ``grace_s`` are the start-up's (inputs not yet heard, windows filling) and are not
    logged; the first status after it is logged if it is bad (an uncalibrated sensor).  Then a
    status is logged when it turns WARN, ERROR or STALE, and when it is OK again after such a
    line.  A name that keeps turning bad is logged at most once per ``min_interval_s`` (an
    ERROR always), and a recovery only after a logged problem: /diagnostics keeps every
    period's figures, the console the news.
    """

    def __init__(self, grace_s: float = 5.0, min_interval_s: float = 10.0):
        self.grace_ns = round(grace_s * NS_PER_S)
        self.min_interval_ns = round(min_interval_s * NS_PER_S)
        self._started_ns: int | None = None
        self._levels: dict[str, Level] = {}
        self._problem_logged_ns: dict[str, int] = {}  # when each name's last problem was logged
        self._unresolved: set[str] = set()  # names whose logged problem has not been logged resolved

    def lines(self, now_ns: int, statuses: Iterable[Status]) -> list[LogLine]:
        if self._started_ns is None:
            self._started_ns = now_ns
        if 0 <= now_ns - self._started_ns < self.grace_ns:
            return []
        out = []
        for status in statuses:
            name, level = status.name, status.level
            before = self._levels.get(name)
            if level == before:
                continue
            if level == Level.OK:
                self._levels[name] = level
                if name in self._unresolved:
                    self._unresolved.discard(name)
                    out.append(LogLine(level, f"{name}: {status.message}"))
                continue
            last = self._problem_logged_ns.get(name)
            # a clock that jumped back (a bag looped) counts as time enough
            if level != Level.ERROR and last is not None and 0 <= now_ns - last < self.min_interval_ns:
                continue  # its level not taken: a problem that lasts is logged once the interval is over
            self._levels[name] = level
            self._problem_logged_ns[name] = now_ns
            self._unresolved.add(name)
            out.append(LogLine(level, f"{name}: {status.message}"))
        return out


class SinceLastReport:
    """How much a running count grew since the last report: a status says what happened since, not
    since the start (one slow tick at start-up kept a status WARN for the rest of a run)."""

    def __init__(self) -> None:
        self._reported = 0

    def take(self, total: int) -> int:
        """``total`` less the count at the last call, which ``total`` now is."""
        grown, self._reported = total - self._reported, total
        return grown


class FreshnessMonitor:
    """When an input last arrived (ns of the node clock) and whether it is too old.

    An input that never arrived is stale too.  ``restart`` forgets the last arrival (after
    the clock jumped back, an arrival "in the future" would otherwise look fresh).
    """

    def __init__(self, timeout_s: float):
        self.timeout_s = float(timeout_s)
        self._last_ns: int | None = None
        self.received = 0

    def mark(self, now_ns: int) -> None:
        self._last_ns = int(now_ns)
        self.received += 1

    def restart(self) -> None:
        self._last_ns = None

    @property
    def ever_received(self) -> bool:
        return self._last_ns is not None

    def age_s(self, now_ns: int) -> float | None:
        """s since the last arrival, None if nothing arrived (since the restart)."""
        return None if self._last_ns is None else (int(now_ns) - self._last_ns) / NS_PER_S

    def is_stale(self, now_ns: int) -> bool:
        age = self.age_s(now_ns)
        return age is None or age > self.timeout_s


class RateMeter:
    """Events per second over the last ``window_s`` of the node clock."""

    def __init__(self, window_s: float = 2.0):
        self._window_ns = int(window_s * NS_PER_S)
        self._events: deque[tuple[int, int]] = deque()
        self._count = 0

    def add(self, now_ns: int, count: int = 1) -> None:
        if count:
            self._events.append((int(now_ns), int(count)))
            self._count += int(count)
        self._expire(int(now_ns))

    def rate_hz(self, now_ns: int) -> float:
        self._expire(int(now_ns))
        return self._count * NS_PER_S / self._window_ns

    def _expire(self, now_ns: int) -> None:
        while self._events and (self._events[0][0] <= now_ns - self._window_ns or self._events[0][0] > now_ns):
            self._count -= self._events.popleft()[1]


class SpreadMeter:
    """Values seen since the last report: p50, p99 and max, for /diagnostics.

    A node adds, per batch it publishes or takes, the age of its samples at that moment (s,
    reported in ms: the default), or per read how full the FIFO was (a fraction, reported in
    %); the report shows what the node itself saw over the last diagnostics period (and the
    worst since start), so a stall shows up in the next report.
    """

    def __init__(self, unit: str = "ms", scale: float = 1e3) -> None:
        self._unit = unit
        self._scale = float(scale)
        self._values: list[FloatArray] = []
        self.max_ever = 0.0  # in the values' own unit (s for delays)

    def add(self, values: FloatArray | float) -> None:
        values = np.atleast_1d(np.asarray(values, dtype=float))
        if values.size:
            self._values.append(values)
            self.max_ever = max(self.max_ever, float(values.max()))

    def report(self, label: str) -> dict[str, object]:
        """``label`` p50/p99/max since the previous report ("none" if nothing came), then reset."""
        unit, worst = self._unit, self.max_ever * self._scale
        if not self._values:
            return {f"{label} ({unit})": "none", f"{label} max since start ({unit})": worst}
        values = np.concatenate(self._values) * self._scale
        self._values = []
        p50, p99 = np.percentile(values, [50, 99])
        return {
            f"{label} p50 ({unit})": float(p50), f"{label} p99 ({unit})": float(p99),
            f"{label} max ({unit})": float(values.max()), f"{label} max since start ({unit})": worst,
        }
