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
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from hvtir_vibration.replay.run import ReplayResult

OK = "ok"
FAILED = "failed"

#: The per-sensor metrics a record keeps (fields of SensorMetrics), in report order.
METRICS = ("max_ratio", "iqr_ratio", "rmse_mps2", "pearson_r", "lag_s")


def _json_number(value: float) -> float | None:
    return value if math.isfinite(value) else None


def _number(value: float | None) -> float:
    return math.nan if value is None else float(value)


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

    def to_dict(self) -> dict[str, Any]:
        return {k: (_json_number(v) if k in METRICS else v) for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SensorMetrics:
        return cls(**{k: (_number(v) if k in METRICS else v) for k, v in data.items()})


@dataclass(frozen=True)
class BagRecord:
    """What a fleet run keeps of one bag: its metrics per sensor, or why it could not be replayed."""

    bag: str  # the bag's path as it was found
    key: str  # content key of bag + inputs (fleet.keys); "" when the bag could not even be read
    reason: str | None = None  # why the bag could not be replayed; None when it was
    window_s: tuple[float, float] | None = None  # compared window, s after the first command
    duration_s: float | None = None  # model record, s
    sensors: tuple[SensorMetrics, ...] = ()

    @property
    def status(self) -> str:
        return OK if self.reason is None else FAILED

    @classmethod
    def from_replay(cls, result: ReplayResult, key: str) -> BagRecord:
        compared = [SensorMetrics(p.pair.sensor, p.pair.point, p.metrics.max_ratio, p.metrics.iqr_ratio,
                                  p.metrics.rmse, p.metrics.pearson_r, p.metrics.lag_s) for p in result.pairs]
        failed = [SensorMetrics(f.pair.sensor, f.pair.point, *[math.nan] * len(METRICS), reason=f.reason)
                  for f in result.failures]
        order = [p.sensor for p in result.settings.pairs]  # the settings' order, compared or not
        sensors = sorted(compared + failed, key=lambda s: order.index(s.sensor))
        return cls(str(result.bag), key, None, tuple(map(float, result.window_s)), result.duration_s, tuple(sensors))

    def to_dict(self) -> dict[str, Any]:
        return {"bag": self.bag, "key": self.key, "status": self.status, "reason": self.reason,
                "window_s": list(self.window_s) if self.window_s else None, "duration_s": self.duration_s,
                "sensors": [s.to_dict() for s in self.sensors]}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> BagRecord:
        window = data["window_s"]
        return cls(data["bag"], data["key"], data["reason"], tuple(window) if window else None, data["duration_s"],
                   tuple(SensorMetrics.from_dict(s) for s in data["sensors"]))
