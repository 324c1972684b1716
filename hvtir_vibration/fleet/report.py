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

"""The fleet report: one CSV row per bag (wide) and per bag and sensor (tidy), aggregate statistics
across bags, and a text summary.

The CSV is tidy (one observation per row: a bag's sensor), so that a spreadsheet or pandas can
group it by bag or by sensor as it likes; a bag that could not be replayed is one row with its
reason and no sensor.  Aggregates are over the bags replayed, per sensor and metric: median and
quartiles of the finite values (an undefined ratio is left out, and ``n`` says how many counted).
"""
from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import astuple, dataclass
from typing import TypeAlias

import numpy as np

from hvtir_vibration.compare.metrics import quartiles
from hvtir_vibration.fleet.record import METRICS, OK, BagRecord, SensorMetrics

COLUMNS = ("bag", "status", "reason", "sensor", "point", *METRICS,
           "window_t0_s", "window_t1_s", "duration_s", "key")
#: A table row: column -> cell (None, or a column left out, is an empty cell).
Row: TypeAlias = dict[str, str | float | None]


@dataclass(frozen=True)
class Aggregate:
    """One metric of one sensor across the bags replayed."""

    sensor: str
    metric: str
    n: int  # bags with a finite value
    median: float
    q1: float
    q3: float

    @property
    def iqr(self) -> float:
        return self.q3 - self.q1


def _bag_columns(record: BagRecord) -> Row:
    """What every row of a bag carries, in either table."""
    window = record.window_s or (None, None)
    return {"bag": record.bag, "window_t0_s": window[0], "window_t1_s": window[1],
            "duration_s": record.duration_s, "key": record.key}


def _finite_metrics(sensor: SensorMetrics) -> dict[str, float]:
    """The sensor's defined metrics (a nan one is left empty in the tables)."""
    return {m: getattr(sensor, m) for m in METRICS if math.isfinite(getattr(sensor, m))}


def rows(records: Sequence[BagRecord]) -> list[Row]:
    """The tidy table: a row per bag and sensor (a failed bag: one row, no sensor); nan metrics empty."""
    table: list[Row] = []
    for record in records:
        common = _bag_columns(record)
        if record.status != OK:
            table.append({**common, "status": record.status, "reason": record.reason})
        for sensor in record.sensors:
            table.append({**common, "status": sensor.status, "reason": sensor.reason, "sensor": sensor.sensor,
                          "point": sensor.point, **_finite_metrics(sensor)})
    return table


def bag_rows(records: Sequence[BagRecord]) -> tuple[list[str], list[Row]]:
    """The wide table: one row per bag, a ``<sensor>.<metric>`` column per sensor and metric (and
    ``<sensor>.reason`` for a sensor not compared); the columns, and the rows."""
    sensors = list(dict.fromkeys(s.sensor for r in records for s in r.sensors))
    columns = ["bag", "status", "reason", *(f"{s}.{m}" for s in sensors for m in (*METRICS, "reason")),
               "window_t0_s", "window_t1_s", "duration_s", "key"]
    table = []
    for record in records:
        row: Row = {**_bag_columns(record), "status": record.status, "reason": record.reason or ""}
        for sensor in record.sensors:
            row.update({f"{sensor.sensor}.{m}": v for m, v in _finite_metrics(sensor).items()})
            row[f"{sensor.sensor}.reason"] = sensor.reason or ""
        table.append(row)
    return columns, table


def _csv(columns: Sequence[str], table: list[Row]) -> str:
    stream = io.StringIO(newline="")
    writer = csv.DictWriter(stream, columns, restval="")
    writer.writeheader()
    writer.writerows(table)
    return stream.getvalue()


def bag_csv(records: Sequence[BagRecord]) -> str:
    """fleet_bags.csv: a row per bag (:func:`bag_rows`)."""
    return _csv(*bag_rows(records))


def fleet_csv(records: Sequence[BagRecord]) -> str:
    """fleet.csv: a row per bag and sensor (:func:`rows`)."""
    return _csv(COLUMNS, rows(records))


def aggregates(records: Sequence[BagRecord]) -> list[Aggregate]:
    """Per sensor (in order of first appearance) and metric, over the sensors compared."""
    values: dict[str, dict[str, list[float]]] = {}
    for record in records:
        for sensor in record.sensors:
            if sensor.status == OK:
                per_metric = values.setdefault(sensor.sensor, {m: [] for m in METRICS})
                for metric in METRICS:
                    per_metric[metric].append(getattr(sensor, metric))
    out = []
    for name, per_metric in values.items():
        for metric, series in per_metric.items():
            finite = np.array([v for v in series if math.isfinite(v)])
            q1, q3 = quartiles(finite) if finite.size else (math.nan, math.nan)
            median = float(np.median(finite)) if finite.size else math.nan
            out.append(Aggregate(name, metric, int(finite.size), median, q1, q3))
    return out


def aggregates_csv(table: Sequence[Aggregate]) -> str:
    """fleet_summary.csv: a row per sensor and metric."""
    stream = io.StringIO(newline="")
    writer = csv.writer(stream)
    writer.writerow(["sensor", "metric", "n", "median", "q1", "q3", "iqr"])
    for aggregate in table:
        writer.writerow([*astuple(aggregate), aggregate.iqr])
    return stream.getvalue()


#: How the text shows each metric: heading, scale, format.
_SHOWN = {"max_ratio": ("max ratio", 100.0, "{:+.2f}%"), "iqr_ratio": ("IQR ratio", 100.0, "{:+.2f}%"),
          "rmse_mps2": ("RMSE m/s^2", 1.0, "{:.4f}"), "pearson_r": ("r", 1.0, "{:.3f}"),
          "lag_s": ("lag ms", 1000.0, "{:.1f}")}


def _shown(metric: str, value: float) -> str:
    _, scale, form = _SHOWN[metric]
    return form.format(value * scale) if math.isfinite(value) else "-"


def text_report(records: Sequence[BagRecord], cached: int = 0) -> str:
    """Counts, then per sensor each metric's median [Q1, Q3] across bags, then each failure's reason."""
    replayed = [r for r in records if r.status == OK]
    failed = [r for r in records if r.status != OK]
    sensor_failures = [(r, s) for r in replayed for s in r.sensors if s.status != OK]
    lines = [f"{len(records)} bags: {len(replayed)} replayed ({cached} already in the results cache), "
             f"{len(failed)} failed" + (f"; {len(sensor_failures)} sensors could not be compared" if sensor_failures
                                        else "")]
    table = aggregates(records)
    if table:
        lines.append("per sensor across the bags replayed: median [Q1, Q3]; n = bags where the sensor was compared")
        body = []
        for sensor in dict.fromkeys(a.sensor for a in table):
            mine = {a.metric: a for a in table if a.sensor == sensor}
            body.append([sensor, str(max(a.n for a in mine.values()))] + [
                f"{_shown(m, mine[m].median)} [{_shown(m, mine[m].q1)}, {_shown(m, mine[m].q3)}]" for m in METRICS])
        heading = ["sensor", "n"] + [_SHOWN[m][0] for m in METRICS]
        widths = [max(len(row[c]) for row in [heading, *body]) for c in range(len(heading))]
        for row in [heading, *body]:
            cells = [row[0].ljust(widths[0]), row[1].rjust(widths[1])]
            cells += [cell.ljust(width) for cell, width in zip(row[2:], widths[2:])]
            lines.append("  ".join(cells).rstrip())
    lines += [f"note: {note}" for r in replayed for note in r.notes]
    lines += [f"failed: {r.bag}: {r.reason}" for r in failed]
    lines += [f"not compared: {r.bag}: {s.sensor}: {s.reason}" for r, s in sensor_failures]
    return "\n".join(lines)
