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

"""The rotor-speed command source: the MODEL.md §6 landing profile or a profile file, played in time.

A profile file is CSV with a header ``time_s,rotor_a,rotor_b,rotor_c,rotor_d`` (s, rad/s),
times increasing from 0; speeds are interpolated linearly between rows.  Playback starts
``start_delay_s`` after the first call (so the model has settled in hover and the
comparator has its still interval); before it the first command holds, after the end the
last one holds (a model fed no commands would flag them stale), unless ``loop`` restarts it.
Until its consumers are there (``speeds_at``'s ``consumers_ready``) the delay does not begin:
nodes started as processes of their own find each other over seconds, and a landing played
meanwhile was half missed by them.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.conversions import NS_PER_S, seconds_to_ns
from hvtir_vibration.errors import ConfigError, HvtirError
from hvtir_vibration.model import CommandTrack, SpeedSchedule
from hvtir_vibration.topics import ROTOR_JOINTS

PROFILE_COLUMNS = ("time_s", *ROTOR_JOINTS)


def load_profile(path: str | Path) -> tuple[CommandTrack, float]:
    """(linearly interpolated command track, duration s) from a profile CSV file."""
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            rows = list(csv.reader(handle))
    except OSError as exc:
        raise ConfigError(f"cannot read rotor profile {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"cannot read rotor profile {path}: not UTF-8 text") from None
    if not rows or tuple(c.strip() for c in rows[0]) != PROFILE_COLUMNS:
        raise ConfigError(f"{path}: the first row must be the header {','.join(PROFILE_COLUMNS)}")
    try:
        table = np.array([[float(c) for c in row] for row in rows[1:] if row], dtype=float)
    except ValueError as exc:
        raise ConfigError(f"{path}: every value must be a number ({exc})") from None
    if table.ndim != 2 or table.shape[0] < 1 or table.shape[1] != len(PROFILE_COLUMNS):
        raise ConfigError(f"{path}: needs at least one row of {len(PROFILE_COLUMNS)} values")
    if table[0, 0] != 0.0:
        raise ConfigError(f"{path}: the first time must be 0 s, got {table[0, 0]!r}")
    try:
        track = CommandTrack(table[:, 0], table[:, 1:], interpolation="linear")
    except HvtirError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    return track, float(table[-1, 0])


@dataclass(frozen=True)
class ProfileClock:
    """When playback starts and whether it repeats."""

    start_delay_s: float = 1.0
    loop: bool = False


class ProfilePlayer:
    """Speeds (rad/s, ROTORS order) of a schedule at node-clock times."""

    def __init__(self, schedule: SpeedSchedule, duration_s: float, clock: ProfileClock):
        if not (math.isfinite(duration_s) and duration_s >= 0.0):
            raise ConfigError(f"profile duration must be >= 0 s, got {duration_s!r}")
        if clock.loop and duration_s <= 0.0:
            raise ConfigError("a looped profile needs a duration > 0 s")
        self.schedule = schedule
        self.duration_s = float(duration_s)
        self.clock = clock
        self._start_ns: int | None = None

    def restart(self) -> None:
        """Start again (after the clock jumped back); the delay counts from the next call."""
        self._start_ns = None

    def profile_time_s(self, now_ns: int) -> float:
        """s into the profile: < 0 before playback (-inf before the delay began), held at the end unless looping."""
        if self._start_ns is None:
            return -math.inf
        t = (int(now_ns) - self._start_ns) / NS_PER_S
        if t < 0.0:
            return t
        if self.clock.loop:
            return math.fmod(t, self.duration_s)
        return min(t, self.duration_s)

    def speeds_at(self, now_ns: int, *, consumers_ready: bool = True) -> FloatArray:
        """rad/s at ``now_ns``; the first call with ``consumers_ready`` begins the start delay."""
        if self._start_ns is None and consumers_ready:
            self._start_ns = int(now_ns) + seconds_to_ns(self.clock.start_delay_s)
        t = max(0.0, self.profile_time_s(now_ns))
        speeds: FloatArray = np.asarray(self.schedule.speeds_at(np.array([t])), dtype=float)[0]
        return speeds

    def finished(self, now_ns: int) -> bool:
        return not self.clock.loop and self.profile_time_s(now_ns) >= self.duration_s
