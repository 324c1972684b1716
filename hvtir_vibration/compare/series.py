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

"""Time series of one vibration signal, and the checks every comparator input goes through.

Times must be finite and strictly increasing (a stamp is not a measurement: a bad one is
bad input and raises).  Values may be non-finite: the metrics skip and count them.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hvtir_vibration.arrays import BoolArray, FloatArray
from hvtir_vibration.compare.errors import CompareError
from hvtir_vibration.errors import ConfigError


def checked_stamps(stamp_s: FloatArray, name: str = "stamp_s") -> FloatArray:
    """``stamp_s`` as a 1-D float array, non-empty, finite and strictly increasing."""
    t = np.asarray(stamp_s, dtype=float)
    if t.ndim != 1 or t.size == 0:
        raise CompareError(f"{name} must be a non-empty 1-D array of times, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise CompareError(f"{name} has {int(np.count_nonzero(~np.isfinite(t)))} non-finite times")
    steps = np.diff(t)
    if np.any(steps <= 0.0):
        first = int(np.argmax(steps <= 0.0))
        raise CompareError(
            f"{name} must be strictly increasing, but sample {first + 1} at {t[first + 1]!r} s "
            f"does not follow {t[first]!r} s"
        )
    return t


def checked_values(values: FloatArray, length: int, name: str) -> FloatArray:
    """``values`` as a 1-D float array of ``length`` samples (non-finite allowed)."""
    v = np.asarray(values, dtype=float)
    if v.ndim != 1 or v.size != length:
        raise CompareError(f"{name} must have one value per time stamp ({length}), got shape {v.shape}")
    return v


def sample_spacing_s(stamp_s: FloatArray) -> float:
    """Median spacing of checked stamps: robust to jitter and to the odd dropped sample."""
    if stamp_s.size < 2:
        raise CompareError("a sample spacing needs at least two time stamps")
    return float(np.median(np.diff(stamp_s)))


@dataclass(frozen=True)
class Series:
    """One signal: ``values`` (e.g. vibration, m/s²) at ``stamp_s`` (s, strictly increasing)."""

    stamp_s: FloatArray
    values: FloatArray

    def __post_init__(self) -> None:
        t = checked_stamps(self.stamp_s)
        object.__setattr__(self, "stamp_s", t)
        object.__setattr__(self, "values", checked_values(self.values, t.size, "values"))


def window_problem(window_s: object) -> str | None:
    """What is wrong with an interval (t0, t1) of times in s, or None: the one rule the
    comparator, replay's settings and the nodes' parameters all apply."""
    try:
        t0, t1 = (float(x) for x in window_s)  # type: ignore[attr-defined]  # anything iterable, checked here
    except (TypeError, ValueError):
        return f"must be two times [t0, t1] in s, got {window_s!r}"
    if not (np.isfinite(t0) and np.isfinite(t1) and t0 < t1):
        return f"must be finite times [t0, t1] in s with t0 < t1, got {window_s!r}"
    return None


def checked_window(window_s: Sequence[object], name: str = "window_s") -> tuple[float, float]:
    """``window_s`` as (t0, t1) floats; ConfigError naming ``name`` and :func:`window_problem`'s reason."""
    problem = window_problem(window_s)
    if problem is not None:
        raise ConfigError(f"{name} {problem}")
    t0, t1 = (float(x) for x in window_s)  # type: ignore[arg-type]  # numbers: window_problem checked them
    return t0, t1


def window_mask(stamp_s: FloatArray, window_s: tuple[float, float]) -> BoolArray:
    """Which stamps lie in the closed interval ``window_s`` = (t0, t1)."""
    t0, t1 = checked_window(window_s)
    return (stamp_s >= t0) & (stamp_s <= t1)


def occupied_window_mask(stamp_s: FloatArray, window_s: tuple[float, float]) -> BoolArray:
    """:func:`window_mask`, raising :class:`CompareError` if no stamp lies in the window."""
    keep = window_mask(stamp_s, window_s)
    if not np.any(keep):
        raise CompareError(
            f"no samples in the window {window_s[0]:g}..{window_s[1]:g} s "
            f"(the data spans {stamp_s[0]:.6g}..{stamp_s[-1]:.6g} s)"
        )
    return keep
