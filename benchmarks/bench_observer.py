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

"""The contact force observer on synthetic landings: its error against the open-loop model's, and its cost.

Prints, in one run:
- per landing (matched, issue #10's parameter mismatch, the mismatch with a 0.2 s outage
  of every sensor inside the deceleration, a 10 N force on the line for 50 ms that the
  model knows nothing of, the line forces the observer assumes, and a landing drawn from
  the observer's own model, its consistency check), the RMS error of the estimated contact force
  against the truth beside that of the open-loop prediction, whole and dynamic part
  (less its 50 ms moving mean), the observer's mean 1σ, and the mean NIS per sensor with
  its 95 % band for one sample (the chi-square with 1 degree of freedom: mean 1), and how
  soon after the pulse each sensor's NIS over a trailing 0.1 s leaves its band, and the
  rotors' unbalance error (a, b) the observer has learned by the end of the hover;
- the cost per sample of the observer in steady state, and with one sensor out (its first
  second: the textbook steps and the Riccati solution of the sensors left; then their
  constant gain; and, as before that gain, the textbook filter at every sample), beside the
  open-loop model's (``VibrationModel.advance``), on the lab and the field configs, in
  blocks of 1 s.

With ``--sweep`` it prints instead how the disturbance forces' assumed 1 sigma trades the
matched landing's error and NIS against following the mismatch and the pulse.

**Synthetic**: the truth is the lab model with offsets, read through the MPU6050 signal
chain (``observe.validation``).

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/bench_observer.py [--sweep]
"""
from __future__ import annotations

import sys
import time
from collections.abc import Callable
from functools import partial

import numpy as np

from hvtir_vibration.model import HeldSpeeds, ModelConfig, VibrationModel, load_config
from hvtir_vibration.observe import kalman
from hvtir_vibration.observe.kalman import ContactForceObserver
from hvtir_vibration.observe.nis import nis_band
from hvtir_vibration.observe.system import ObserverNoise
from hvtir_vibration.observe.validation import (
    LAB_SENSORS, MISMATCH, ForcePulse, SyntheticLanding, force_errors, observe_landing, own_model_landing,
    synthetic_landing,
)
from hvtir_vibration.paths import shipped_config

PULSE = ForcePulse("line_e", start_s=2.0, end_s=2.05, force_n=10.0)
PULSED = "matched, 10 N line pulse"
#: (name, how it is made from the lab config: synthetic_landing's offsets, outage (s), the sensors it
#: silences, pulse, gusts; or own_model_landing)
LANDINGS: tuple[tuple[str, Callable[[ModelConfig], SyntheticLanding]], ...] = (
    ("matched", partial(synthetic_landing, seed=1)),
    ("mismatch", partial(synthetic_landing, offsets=MISMATCH, seed=1)),
    ("mismatch, 0.2 s outage", partial(synthetic_landing, offsets=MISMATCH, seed=1, outage_s=(1.6, 1.8))),
    ("mismatch, line_e out 1 s", partial(synthetic_landing, offsets=MISMATCH, seed=1, outage_s=(1.5, 2.5),
                                         silent=("line_e",))),
    (PULSED, partial(synthetic_landing, seed=1, pulse=PULSE)),
    # the line forces the observer assumes, on the robot (between samples as the model takes its inputs)
    ("matched, its line gusts", partial(synthetic_landing, seed=1, gusts_like=ObserverNoise())),
    # everything as the observer assumes: its own augmented system, its own noise
    ("drawn from its own model", partial(own_model_landing, seed=1)),
)
#: the landings ``--sweep`` runs, each with the observer's noise it tries
SWEPT = ("matched", "mismatch", PULSED)
#: NIS averaged over this trailing window (s) for its reaction to the pulse.
NIS_WINDOW_S = 0.1


def accuracy() -> None:
    lab = load_config(shipped_config("hvtir_lab.yaml"))
    print("contact force error over the deceleration, RMS N (e, f): estimate | open loop   [synthetic]")
    print(f"{'landing':24s} {'whole':>25s} {'dynamic part':>25s} {'1 sigma':>12s}   mean NIS per sensor"
          "                (a, b) learned")
    reactions = []
    for name, make in LANDINGS:
        landing = make(lab)
        estimate, open_loop = observe_landing(lab, landing)
        e = force_errors(landing, estimate, open_loop)
        inside = (landing.time_s >= landing.window_s[0]) & (landing.time_s <= landing.window_s[1])
        nis = np.nanmean(estimate.nis[inside], axis=0)
        learned = int(np.searchsorted(landing.time_s, landing.window_s[0]))

        print(f"{name:24s} {pair(e.estimate_whole):>12s} | {pair(e.open_loop_whole):>11s} "
              f"{pair(e.estimate_dynamic):>12s} | {pair(e.open_loop_dynamic):>11s} {pair(e.estimate_sigma):>12s}   "
              + " ".join(f"{s.name} {v:.2f}" for s, v in zip(LAB_SENSORS, nis))
              + f"   {estimate.unbalance_error[learned, 0]:+.2f} {estimate.unbalance_error[learned, 1]:+.2f}"
              f" +- {estimate.unbalance_sigma[learned].max():.2f}")
        if name == PULSED:
            reactions = nis_reaction(landing.time_s, estimate.nis, PULSE.start_s)
    high = nis_band(round(NIS_WINDOW_S / 1e-3))[1]
    print(f"NIS over a trailing {NIS_WINDOW_S:g} s above its band ({high:.2f}) after the pulse starts: "
          + ", ".join(f"{s.name} {'never' if r is None else f'{1e3 * r:.0f} ms'}"
                      for s, r in zip(LAB_SENSORS, reactions)))


def pair(a: np.ndarray) -> str:
    return f"{a[0]:.3f} {a[1]:.3f}"


#: (contact force error, line force) 1 sigma (N) tried by ``--sweep``; the first is the default.
SWEEP_FORCES_N = ((1.0, 1.0), (0.3, 0.3), (0.1, 0.1), (0.02, 1.0))


def sweep() -> None:
    """The disturbance forces' 1 sigma against the matched, mismatched and pulse landings (seed 1)."""
    lab = load_config(shipped_config("hvtir_lab.yaml"))
    landings = {name: make(lab) for name, make in LANDINGS if name in SWEPT}
    print("disturbance 1 sigma (N) against the landings' dynamic-part error, RMS N (e, f), and NIS   [synthetic]")
    print(f"{'contact, line':>13s} {'matched':>12s} {'mean NIS matched':>18s} {'mismatch / open loop':>22s} "
          f"{'pulse / open loop':>20s}   pulse NIS above band after")
    for contact_n, line_n in SWEEP_FORCES_N:
        noise = ObserverNoise(contact_force_n=contact_n, line_force_n=line_n)
        row = {}
        for name, landing in landings.items():
            estimate, open_loop = observe_landing(lab, landing, noise)
            inside = (landing.time_s >= landing.window_s[0]) & (landing.time_s <= landing.window_s[1])
            row[name] = (force_errors(landing, estimate, open_loop), np.nanmean(estimate.nis[inside], axis=0),
                         estimate)
        matched, nis, _ = row["matched"]
        mismatch = row["mismatch"][0]
        pulse, _, pulsed = row[PULSED]
        reactions = nis_reaction(landings[PULSED].time_s, pulsed.nis, PULSE.start_s)
        print(f"{contact_n:>5.2f}, {line_n:<5.2f}  {pair(matched.estimate_dynamic):>12s} "
              f"{' '.join(f'{v:.2f}' for v in nis):>18s} "
              f"{pair(mismatch.estimate_dynamic / mismatch.open_loop_dynamic):>22s} "
              f"{pair(pulse.estimate_dynamic / pulse.open_loop_dynamic):>20s}   "
              + ", ".join('never' if r is None else f'{1e3 * r:.0f} ms' for r in reactions))


def nis_reaction(time_s: np.ndarray, nis: np.ndarray, start_s: float) -> list[float | None]:
    """Per sensor, s from ``start_s`` until the trailing NIS_WINDOW_S mean of NIS leaves its 95 % band upwards."""
    dt = float(time_s[1] - time_s[0])
    width = round(NIS_WINDOW_S / dt)
    high = nis_band(width)[1]
    kernel = np.ones(width) / width
    reactions: list[float | None] = []
    for column in nis.T:
        trailing = np.convolve(np.nan_to_num(column), kernel, mode="full")[:len(time_s)]
        above = np.flatnonzero((time_s >= start_s) & (trailing > high))
        reactions.append(float(time_s[above[0]] - start_s) if above.size else None)
    return reactions


def cost(config_name: str, seconds: float = 1.0, repeats: int = 5) -> None:
    config = load_config(shipped_config(config_name))
    model = VibrationModel(config, dlpf_cfg=3)
    held = HeldSpeeds(model.hover_speeds)
    steps = int(round(seconds / model.dt))
    made = time.perf_counter()
    observer = ContactForceObserver(model, LAB_SENSORS, dlpf_cfg=3)
    made = time.perf_counter() - made
    samples = model.advance(steps, held)
    measured = np.column_stack([samples.specific_force(s.point) for s in LAB_SENSORS])
    observer.update(samples, measured)  # learn the (zero) biases: steady state from here
    model_s, observer_s = [], []
    for _ in range(repeats):
        t = time.perf_counter()
        samples = model.advance(steps, held)
        model_s.append(time.perf_counter() - t)
        measured = np.column_stack([samples.specific_force(s.point) for s in LAB_SENSORS])
        t = time.perf_counter()
        observer.update(samples, measured)
        observer_s.append(time.perf_counter() - t)
    out_s = _sensor_out(observer, model, held, steps, repeats + 1)
    textbook_steps, kalman.TEXTBOOK_STEPS = kalman.TEXTBOOK_STEPS, 10 ** 9  # as before the outage's constant gain
    try:
        textbook_s = _sensor_out(ContactForceObserver(model, LAB_SENSORS, dlpf_cfg=3), model, held, steps, repeats)
    finally:
        kalman.TEXTBOOK_STEPS = textbook_steps
    size = observer.layout.size
    print(f"{config_name}: {size} observer states, built in {made:.1f} s; per sample, best of {repeats} x {steps}: "
          f"observer {min(observer_s) / steps * 1e6:.2f} us; with a sensor out {min(out_s[1:]) / steps * 1e6:.1f} us "
          f"(its first second {out_s[0] / steps * 1e6:.1f} us: textbook steps, the gain of the sensors left made), "
          f"the textbook filter throughout {min(textbook_s) / steps * 1e6:.1f} us"
          f" | open-loop model (baseline) {min(model_s) / steps * 1e6:.2f} us")


def _sensor_out(observer: ContactForceObserver, model: VibrationModel, held: HeldSpeeds, steps: int,
                repeats: int) -> list[float]:
    """Seconds per block of ``steps`` samples with the first sensor out, from its first block on."""
    seconds = []
    for _ in range(repeats):
        samples = model.advance(steps, held)
        measured = np.column_stack([samples.specific_force(s.point) for s in LAB_SENSORS])
        measured[:, 0] = np.nan
        t = time.perf_counter()
        observer.update(samples, measured)
        seconds.append(time.perf_counter() - t)
    return seconds


def main() -> None:
    if "--sweep" in sys.argv[1:]:
        sweep()
        return
    accuracy()
    print()
    for name in ("hvtir_lab.yaml", "hvtir_field.yaml"):
        cost(name)


if __name__ == "__main__":
    main()
