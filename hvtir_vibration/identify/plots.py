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

"""identify's figures (the ``plot`` extra): each bag's fit before and after, and the residuals' spectra.

A fit that took the model's error out leaves residuals as flat as the sensor's noise; a
peak left in a spectrum is a mode the fitted parameters cannot reach.
"""
from __future__ import annotations

from pathlib import Path
from types import ModuleType

import numpy as np
from scipy import signal

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.identify.problem import BagFit, PairFit
from hvtir_vibration.identify.run import IdentifyResult
from hvtir_vibration.replay.plots import pyplot, save_figure


def write_plots(result: IdentifyResult, out_dir: Path) -> list[Path]:
    plt = pyplot()
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [_fit_figure(before, after, plt, out_dir / f"fit_{before.bag}.png")
             for before, after in zip(result.fit.nominal, result.fit.fitted)]
    paths.append(_spectra_figure(result, plt, out_dir / "residual_spectra.png"))
    return paths


def _fit_figure(before: BagFit, after: BagFit, plt: ModuleType, path: Path) -> Path:
    fig, axes = plt.subplots(len(before.pairs), 1, figsize=(10, 2.6 * len(before.pairs)), sharex=True, squeeze=False)
    for ax, nominal, fitted in zip(axes[:, 0], before.pairs, after.pairs):
        ax.plot(nominal.stamp_s, nominal.measured, lw=0.6, color="tab:orange", label="measured")
        ax.plot(nominal.stamp_s, nominal.predicted, lw=0.7, color="0.5", label=f"nominal (RMS {nominal.rms:.2f})")
        ax.plot(fitted.stamp_s, fitted.predicted, lw=0.8, color="tab:blue", label=f"fitted (RMS {fitted.rms:.2f})")
        ax.set(ylabel=f"{nominal.sensor} (m/s²)")
        ax.legend(loc="upper right", fontsize="small")
    axes[-1, 0].set_xlabel("time since first command (s)")
    fig.suptitle(f"{before.bag}: vertical vibration over the landing window (RMS of residual in noise units)")
    return save_figure(fig, plt, path)


def _spectrum(pair: PairFit) -> tuple[FloatArray, FloatArray]:
    rate = 1.0 / float(np.median(np.diff(pair.stamp_s)))
    residual = pair.measured - pair.predicted
    spectrum: tuple[FloatArray, FloatArray] = signal.welch(residual, fs=rate, nperseg=min(1024, residual.size))
    return spectrum


def _spectra_figure(result: IdentifyResult, plt: ModuleType, path: Path) -> Path:
    # every sensor of any bag, each bag's pair of it found by name: a bag where one sensor was not
    # compared holds fewer pairs, and by position its line_e was drawn as the gripper's
    sensors = list(dict.fromkeys(p.sensor for bag in result.fit.nominal for p in bag.pairs))
    fig, axes = plt.subplots(len(sensors), 1, figsize=(10, 2.6 * len(sensors)), sharex=True, squeeze=False)
    for ax, sensor in zip(axes[:, 0], sensors):
        for before, after in zip(result.fit.nominal, result.fit.fitted):
            fits = [next((p for p in fit.pairs if p.sensor == sensor), None) for fit in (before, after)]
            for bag_fit, style, label in zip(fits, ("--", "-"), ("nominal", "fitted")):
                if bag_fit is None:
                    continue
                f, power = _spectrum(bag_fit)
                ax.semilogy(f, power, style, lw=0.8, label=f"{before.bag} {label}")
        ax.set(ylabel=f"{sensor} (m²/s⁴/Hz)")
        ax.legend(loc="upper right", fontsize="x-small")
    axes[-1, 0].set_xlabel("frequency (Hz)")
    fig.suptitle("power spectral density of the residual (measured - predicted), Welch")
    return save_figure(fig, plt, path)
