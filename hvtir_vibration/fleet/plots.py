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

"""The fleet's figure: each metric of each sensor, bag by bag, with its median across bags
(needs the ``plot`` extra: matplotlib)."""
from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hvtir_vibration.fleet.record import METRICS, OK, BagRecord
from hvtir_vibration.fleet.report import aggregates
from hvtir_vibration.replay.plots import save_figure

#: Axis label and scale of each metric.
_AXES = {"max_ratio": ("max ratio, %", 100.0), "iqr_ratio": ("IQR ratio, %", 100.0),
         "rmse_mps2": ("RMSE, m/s²", 1.0), "pearson_r": ("Pearson r", 1.0), "lag_s": ("lag, ms", 1000.0)}

#: Beyond this many bags the axis shows bag numbers, not names.
_NAMED_BAGS = 24


def write_fleet_plot(records: Sequence[BagRecord], path: Path) -> Path:
    """One panel per metric: a marker per bag and sensor (failed bags leave a gap), a dashed median per sensor."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    medians = {(a.sensor, a.metric): a.median for a in aggregates(records)}
    sensors = list(dict.fromkeys(sensor for sensor, _ in medians))
    figure, axes = plt.subplots(len(METRICS), 1, sharex=True, figsize=(max(6.0, 0.25 * len(records) + 3.0), 10.0))
    index = np.arange(len(records))
    for ax, metric in zip(axes, METRICS):
        label, scale = _AXES[metric]
        for colour, sensor in enumerate(sensors):
            values = [next((getattr(s, metric) for s in r.sensors if s.sensor == sensor and s.status == OK),
                           math.nan) for r in records]
            line, = ax.plot(index, np.array(values) * scale, "o", ms=4, color=f"C{colour}", label=sensor)
            ax.axhline(medians[(sensor, metric)] * scale, color=line.get_color(), ls="--", lw=0.8)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize="small")
    axes[0].set_title(f"{len(records)} bags: per-bag metrics, dashed: median across bags")
    if len(records) <= _NAMED_BAGS:
        axes[-1].set_xticks(index, [Path(r.bag).name for r in records], rotation=60, ha="right", fontsize="small")
    axes[-1].set_xlabel("bag" if len(records) <= _NAMED_BAGS else "bag number (order of fleet.csv)")
    return save_figure(figure, plt, path)  # a folder or no permission there: one clear error
