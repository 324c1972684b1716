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

"""Rotor speed schedules: what the model is told the rotors do between grid samples.

A schedule maps grid times (s) to rotor speeds (rad/s), shape (K,) -> (K, 4).  Live nodes
hold the latest command (zero-order hold); offline replay knows the whole command track
and can hold each command until the next stamp (as live) or interpolate between them.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.errors import HvtirError
from hvtir_vibration.model.inputs import ROTOR_COUNT


class SpeedSchedule(Protocol):

    def speeds_at(self, time_s: FloatArray) -> FloatArray:
        """rad/s, (K, 4) for grid times (K,)."""
        ...


def as_rotor_speeds(speeds: FloatArray | list[float]) -> FloatArray:
    """Validate one command of four rotor speeds: finite, not negative."""
    speeds = np.asarray(speeds, dtype=float)
    if speeds.shape != (ROTOR_COUNT,):
        raise HvtirError(f"expected {ROTOR_COUNT} rotor speeds, got shape {speeds.shape}")
    if not np.all(np.isfinite(speeds)) or np.any(speeds < 0):
        raise HvtirError(f"rotor speeds must be finite and >= 0 rad/s, got {speeds.tolist()}")
    return speeds


@dataclass(frozen=True)
class HeldSpeeds:
    """One command held for all time (the live case between two commands)."""

    speeds_rads: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "speeds_rads", as_rotor_speeds(self.speeds_rads))

    def speeds_at(self, time_s: FloatArray) -> FloatArray:
        return np.broadcast_to(self.speeds_rads, (len(time_s), ROTOR_COUNT)).copy()


@dataclass(frozen=True)
class CommandTrack:
    """Stamped commands (s, rad/s); before the first stamp the first command holds."""

    time_s: FloatArray
    speeds_rads: FloatArray = field(repr=False)
    interpolation: Literal["hold", "linear"] = "hold"

    def __post_init__(self) -> None:
        t = np.asarray(self.time_s, dtype=float)
        w = np.asarray(self.speeds_rads, dtype=float)
        if t.ndim != 1 or t.size == 0 or w.shape != (t.size, ROTOR_COUNT):
            raise HvtirError(f"command track needs K stamps and (K, {ROTOR_COUNT}) speeds")
        if np.any(np.diff(t) < 0):
            raise HvtirError("command stamps go backwards")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(w))) or np.any(w < 0):
            raise HvtirError("command track holds non-finite or negative values")
        if self.interpolation not in ("hold", "linear"):
            raise HvtirError(f"interpolation must be 'hold' or 'linear', got {self.interpolation!r}")
        object.__setattr__(self, "time_s", t)
        object.__setattr__(self, "speeds_rads", w)

    def speeds_at(self, time_s: FloatArray) -> FloatArray:
        time_s = np.asarray(time_s, dtype=float)
        if self.interpolation == "linear":
            return np.column_stack(
                [np.interp(time_s, self.time_s, self.speeds_rads[:, i]) for i in range(ROTOR_COUNT)]
            )
        latest = np.searchsorted(self.time_s, time_s, side="right") - 1
        return self.speeds_rads[np.clip(latest, 0, None)]
