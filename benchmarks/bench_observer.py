"""The contact force observer on synthetic landings: its error against the open-loop model's, and its cost.

Prints, in one run:
- per landing (matched, issue #10's parameter mismatch, the mismatch with a 0.2 s outage
  of every sensor inside the deceleration), the RMS error of the estimated contact force
  against the truth beside that of the open-loop prediction, whole and dynamic part
  (less its 50 ms moving mean), the observer's mean 1σ, and the mean NIS per sensor with
  its 95 % band for one sample (the chi-square with 1 degree of freedom: mean 1);
- the cost per sample of the observer in steady state beside the open-loop model's
  (``VibrationModel.advance``), on the lab and the field configs, in blocks of 1 s.

**Synthetic**: the truth is the lab model with offsets, read through the MPU6050 signal
chain (``observe.validation``).

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/bench_observer.py
"""
from __future__ import annotations

import time

import numpy as np

from hvtir_vibration.model import HeldSpeeds, VibrationModel, load_config
from hvtir_vibration.observe.kalman import ContactForceObserver
from hvtir_vibration.observe.validation import (
    LAB_SENSORS, MISMATCH, force_errors, observe_landing, synthetic_landing,
)
from hvtir_vibration.paths import shipped_config

LANDINGS = (("matched", (), None), ("mismatch", MISMATCH, None), ("mismatch, 0.2 s outage", MISMATCH, (1.6, 1.8)))


def accuracy() -> None:
    lab = load_config(shipped_config("hvtir_lab.yaml"))
    print("contact force error over the deceleration, RMS N (e, f): estimate | open loop   [synthetic]")
    print(f"{'landing':24s} {'whole':>25s} {'dynamic part':>25s} {'1 sigma':>12s}   mean NIS per sensor")
    for name, offsets, outage in LANDINGS:
        landing = synthetic_landing(lab, offsets, seed=1, outage_s=outage)
        estimate, open_loop = observe_landing(lab, landing)
        e = force_errors(landing, estimate, open_loop)
        inside = (landing.time_s >= landing.window_s[0]) & (landing.time_s <= landing.window_s[1])
        nis = np.nanmean(estimate.nis[inside], axis=0)

        def pair(a: np.ndarray) -> str:
            return f"{a[0]:.3f} {a[1]:.3f}"

        print(f"{name:24s} {pair(e.estimate_whole):>12s} | {pair(e.open_loop_whole):>11s} "
              f"{pair(e.estimate_dynamic):>12s} | {pair(e.open_loop_dynamic):>11s} {pair(e.estimate_sigma):>12s}   "
              + " ".join(f"{s.name} {v:.2f}" for s, v in zip(LAB_SENSORS, nis)))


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
    observer.update(samples.inputs, measured)  # learn the (zero) biases: steady state from here
    model_s, observer_s = [], []
    for _ in range(repeats):
        t = time.perf_counter()
        samples = model.advance(steps, held)
        model_s.append(time.perf_counter() - t)
        measured = np.column_stack([samples.specific_force(s.point) for s in LAB_SENSORS])
        t = time.perf_counter()
        observer.update(samples.inputs, measured)
        observer_s.append(time.perf_counter() - t)
    size = observer.layout.size
    print(f"{config_name}: {size} observer states, built in {made:.1f} s; per sample, best of {repeats} x {steps}: "
          f"observer {min(observer_s) / steps * 1e6:.2f} us | open-loop model (baseline) "
          f"{min(model_s) / steps * 1e6:.2f} us")


def main() -> None:
    accuracy()
    print()
    for name in ("hvtir_lab.yaml", "hvtir_field.yaml"):
        cost(name)


if __name__ == "__main__":
    main()
