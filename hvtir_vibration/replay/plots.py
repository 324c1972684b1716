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

"""PNG figures of a replay, like the paper's Figs. 12-22 (needs the ``plot`` extra: matplotlib).

Per pair: predicted against measured vibration over the record with the compared window
shaded (after lag and low-pass, as compared); box plots of every pair's window; and
normal Q-Q plots of each signal in the window.
"""
from __future__ import annotations

from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np
from scipy import stats

from hvtir_vibration.arrays import BoolArray, FloatArray
from hvtir_vibration.model import GRIPPERS
from hvtir_vibration.replay.errors import ReplayError
from hvtir_vibration.replay.run import ReplayResult

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def pyplot() -> ModuleType:
    """matplotlib.pyplot on the Agg backend, imported here: only the figures need the ``plot`` extra."""
    try:
        import matplotlib
    except ImportError:
        raise ReplayError('plots need matplotlib: pip install "hvtir_vibration[plot]" (or --no-plots)') from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plots_available() -> bool:
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


def _windowed(result: ReplayResult) -> dict[str, tuple[FloatArray, FloatArray, FloatArray, BoolArray]]:
    """sensor -> (stamps, pred, meas over the record; mask of the finite window samples)."""
    t0, t1 = result.window_s
    out = {}
    for pair in result.pairs:
        aligned = result.aligned(pair)
        keep = (aligned.stamp_s >= t0) & (aligned.stamp_s <= t1) & np.isfinite(aligned.pred) & np.isfinite(aligned.meas)
        out[pair.pair.sensor] = (aligned.stamp_s, aligned.pred, aligned.meas, keep)
    return out


def write_plots(result: ReplayResult, out_dir: Path) -> list[Path]:
    """Write the figures into ``out_dir``; returns their paths."""
    plt = pyplot()
    out_dir.mkdir(parents=True, exist_ok=True)
    data = _windowed(result)
    paths = []
    for pair in result.pairs:
        sensor, point = pair.pair.sensor, pair.pair.point
        t, pred, meas, keep = data[sensor]
        fig, ax = plt.subplots(figsize=(10, 4))
        ax.plot(t, meas, lw=0.6, color="tab:orange", label=f"measured ({sensor})")
        ax.plot(t, pred, lw=0.8, color="tab:blue", label=f"model ({point}, lag {1e3 * pair.metrics.lag_s:.1f} ms)")
        ax.axvspan(*result.window_s, color="0.9", zorder=0, label="compared window")
        ax.set(xlabel="time since first command (s)", ylabel="vertical vibration (m/s²)",
               title=f"{sensor}: predicted vs measured")
        ax.legend(loc="upper right", fontsize="small")
        paths.append(save_figure(fig, plt, out_dir / f"timeseries_{sensor}.png"))

        fig, axes = plt.subplots(1, 2, figsize=(9, 4), sharey=True)
        panels = ((axes[0], pred[keep], f"model ({point})"), (axes[1], meas[keep], f"measured ({sensor})"))
        for ax, values, label in panels:
            (theory, ordered), (slope, intercept, r) = stats.probplot(values, dist="norm")
            ax.plot(theory, ordered, ".", ms=2)
            ax.plot(theory, slope * theory + intercept, "r-", lw=1)
            ax.set(title=f"{label}, r = {r:.3f}", xlabel="normal quantile")
        axes[0].set_ylabel("vibration (m/s²)")
        fig.suptitle(f"{sensor}: normal Q-Q plots over the window")
        paths.append(save_figure(fig, plt, out_dir / f"qq_{sensor}.png"))

    fig, ax = plt.subplots(figsize=(2.2 * len(result.pairs) + 2, 4))
    boxes, labels = [], []
    for pair in result.pairs:
        _, pred, meas, keep = data[pair.pair.sensor]
        boxes += [pred[keep], meas[keep]]
        labels += [f"{pair.pair.point}\nmodel", f"{pair.pair.sensor}\nmeasured"]
    ax.boxplot(boxes, showfliers=False)
    ax.set_xticks(range(1, len(labels) + 1), labels, fontsize="small")
    ax.set(ylabel="vertical vibration (m/s²)", title="vibration over the window (whiskers 1.5 IQR)")
    paths.append(save_figure(fig, plt, out_dir / "boxplots.png"))
    if result.observed is not None:
        paths.append(_observer_figure(result, plt, out_dir / "contact_force.png"))
    return paths


def _observer_figure(result: ReplayResult, plt: ModuleType, path: Path) -> Path:
    """Each gripper's estimated contact force with its 1 sigma band beside the open-loop prediction."""
    observed = result.observed
    assert observed is not None
    t = observed.estimates.time_s
    fig, axes = plt.subplots(len(GRIPPERS), 1, figsize=(10, 6), sharex=True)
    for ax, (k, g) in zip(axes, enumerate(GRIPPERS)):
        estimate, sigma = observed.estimates.output(f"contact_{g}"), observed.estimates.sigma(f"contact_{g}")
        ax.fill_between(t, estimate - sigma, estimate + sigma, color="tab:orange", alpha=0.3, lw=0,
                        label="estimate ± 1σ (the static part is the model's)")
        ax.plot(t, estimate, lw=0.7, color="tab:orange", label="observer estimate")
        ax.plot(t, observed.open_loop_n[:, k], lw=0.7, color="tab:blue", label="open-loop prediction")
        ax.axvspan(*result.window_s, color="0.9", zorder=0)
        ax.set(ylabel=f"contact_{g} force (N)")
        ax.legend(loc="upper left", fontsize="small")
    axes[-1].set_xlabel("time since first command (s)")
    fig.suptitle("contact force: observer estimate vs open-loop prediction (grey: compared window)")
    return save_figure(fig, plt, path)


def save_figure(fig: Figure, plt: ModuleType, path: Path) -> Path:
    fig.tight_layout()
    try:
        fig.savefig(path, dpi=110)
    except OSError as exc:
        raise ReplayError(f"cannot write {path}: {exc.strerror or exc}") from None
    finally:
        plt.close(fig)
    return path
