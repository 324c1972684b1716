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

"""A bag's replay as a small picklable record: what a fleet report needs of it, and no arrays.

Per sensor the paper's max ratio and IQR ratio, RMSE, Pearson r and the lag; the compared window
and the record's duration.  Undefined metrics (a zero denominator, a sensor that could not be
compared) are nan, written as null in JSON.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from hvtir_vibration.replay.run import ReplayResult

OK = "ok"
FAILED = "failed"

#: The per-sensor metrics a record keeps (fields of SensorMetrics), in report order.
METRICS = ("max_ratio", "iqr_ratio", "rmse_mps2", "pearson_r", "lag_s")


def _json_number(value: float) -> float | None:
    return value if math.isfinite(value) else None


# Reading a record back: a value of another type is a TypeError (the cache then computes the bag again).
def _number(value: object) -> float:
    if isinstance(value, (int, float)):
        return float(value)
    raise TypeError(f"not a number: {value!r}")


def _metric(value: object) -> float:
    """A metric as written: a number, or null for nan."""
    return math.nan if value is None else _number(value)


def _window(value: object) -> tuple[float, float] | None:
    """A compared window as written: [t0, t1] s, or null."""
    if not value:
        return None
    if isinstance(value, list) and len(value) == 2:
        return _number(value[0]), _number(value[1])
    raise TypeError(f"not a window: {value!r}")


def _text(value: object) -> str:
    if isinstance(value, str):
        return value
    raise TypeError(f"not text: {value!r}")


def _optional_text(value: object) -> str | None:
    return None if value is None else _text(value)


def _mapping(value: object) -> Mapping[str, object]:
    if isinstance(value, Mapping):
        return value
    raise TypeError(f"not a mapping: {value!r}")


@dataclass(frozen=True)
class SensorMetrics:
    """One measured sensor against its model point over the compared window (compare.PairMetrics)."""

    sensor: str
    point: str
    max_ratio: float  # (|max_meas| - |max_pred|) / |max_pred|
    iqr_ratio: float  # (IQR_meas - IQR_pred) / IQR_pred
    rmse_mps2: float  # RMSE of the vertical vibration, m/s²
    pearson_r: float
    lag_s: float  # > 0: the measurement lags the model, s
    reason: str | None = None  # why the sensor could not be compared (its metrics are then nan)

    @property
    def status(self) -> str:
        return OK if self.reason is None else FAILED

    def to_dict(self) -> dict[str, object]:
        return {k: (_json_number(v) if k in METRICS else v) for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, data: Mapping[str, object]) -> SensorMetrics:
        unknown = set(data) - {f.name for f in fields(cls)}
        if unknown:
            raise TypeError(f"unknown sensor metrics {sorted(unknown)}")
        return cls(sensor=_text(data["sensor"]), point=_text(data["point"]),
                   max_ratio=_metric(data["max_ratio"]), iqr_ratio=_metric(data["iqr_ratio"]),
                   rmse_mps2=_metric(data["rmse_mps2"]), pearson_r=_metric(data["pearson_r"]),
                   lag_s=_metric(data["lag_s"]), reason=_optional_text(data.get("reason")))


@dataclass(frozen=True)
class BagRecord:
    """What a fleet run keeps of one bag: its metrics per sensor, or why it could not be replayed."""

    bag: str  # the bag's path as it was found
    key: str  # content key of bag + inputs (fleet.keys); "" when the bag could not even be read
    reason: str | None = None  # why the bag could not be replayed; None when it was
    window_s: tuple[float, float] | None = None  # compared window, s after the first command
    duration_s: float | None = None  # model record, s
    sensors: tuple[SensorMetrics, ...] = ()
    notes: tuple[str, ...] = ()  # how the bag was read, as replay's report says it (a cut, a lost metadata.yaml)

    @property
    def status(self) -> str:
        return OK if self.reason is None else FAILED

    @classmethod
    def from_replay(cls, result: ReplayResult, key: str) -> BagRecord:
        from hvtir_vibration.replay.report import bag_notes

        compared = [SensorMetrics(p.pair.sensor, p.pair.point, p.metrics.max_ratio, p.metrics.iqr_ratio,
                                  p.metrics.rmse, p.metrics.pearson_r, p.metrics.lag_s) for p in result.pairs]
        nan = math.nan  # every metric of METRICS is undefined
        failed = [SensorMetrics(f.pair.sensor, f.pair.point, nan, nan, nan, nan, nan, reason=f.reason)
                  for f in result.failures]
        order = [p.sensor for p in result.settings.pairs]  # the settings' order, compared or not
        sensors = sorted(compared + failed, key=lambda s: order.index(s.sensor))
        t0, t1 = result.window_s
        return cls(str(result.bag), key, None, (float(t0), float(t1)), result.duration_s, tuple(sensors),
                   bag_notes(result.bag, result.cut, result.origin_ns, result.notes))

    def to_dict(self) -> dict[str, object]:
        return {"bag": self.bag, "key": self.key, "status": self.status, "reason": self.reason,
                "window_s": list(self.window_s) if self.window_s else None, "duration_s": self.duration_s,
                "sensors": [s.to_dict() for s in self.sensors], "notes": list(self.notes)}

    @classmethod
    def from_dict(cls, data: Mapping[str, object]) -> BagRecord:
        duration, sensors, notes = data["duration_s"], data["sensors"], data["notes"]  # without notes: an older format
        if not isinstance(sensors, list) or not isinstance(notes, list):
            raise TypeError(f"not a list of sensors and of notes: {sensors!r}, {notes!r}")
        return cls(_text(data["bag"]), _text(data["key"]), _optional_text(data["reason"]), _window(data["window_s"]),
                   None if duration is None else _number(duration),
                   tuple(SensorMetrics.from_dict(_mapping(s)) for s in sensors), tuple(_text(n) for n in notes))
