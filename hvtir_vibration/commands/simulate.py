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

"""``simulate``: the reference landing scenario (MODEL.md section 6), summarised per output."""
from __future__ import annotations

import argparse
import csv
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.paths import shipped_config

if TYPE_CHECKING:
    from hvtir_vibration.model import LandingProfile, ModelSamples

DEFAULT_CONFIG = "hvtir_lab.yaml"


@dataclass(frozen=True)
class OutputSummary:
    """Statistics of one output over the ramp window; unit m/s^2 (vibration) or N (force)."""

    name: str
    unit: str
    peak: float  # signed sample of largest magnitude
    peak_time_s: float
    q1: float
    q3: float
    iqr: float
    rms: float
    final: float  # at the end of the run


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", type=Path, default=shipped_config(DEFAULT_CONFIG),
                        help="model config YAML (default: the shipped %(default)s)")
    parser.add_argument("--dt", type=float, default=1e-3, help="output grid step, s (default: %(default)s)")
    parser.add_argument("--hold", type=float, default=0.5, help="hover time before the ramp, s (default: %(default)s)")
    parser.add_argument("--ramp", type=float, default=2.0, help="lift ramp to zero, s (default: %(default)s)")
    parser.add_argument("--stopped", type=float, default=1.5, help="time with rotors stopped, s (default: %(default)s)")
    parser.add_argument("--dlpf", type=int, default=None, metavar="CFG",
                        help="MPU6050 DLPF_CFG 0..6 for the virtual IMU columns of the CSV (default: unfiltered)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument("--out", type=Path, default=None, metavar="DIR", help="also write DIR/simulation.csv")


def summarise(time_s: FloatArray, values: FloatArray, name: str, unit: str,
              window_s: tuple[float, float]) -> OutputSummary:
    from hvtir_vibration.compare.metrics import quartiles, signed_peak
    from hvtir_vibration.errors import HvtirError

    inside = (time_s >= window_s[0]) & (time_s <= window_s[1])
    if not inside.any():
        raise HvtirError(f"no output sample falls in the ramp window {window_s[0]:g}-{window_s[1]:g} s: "
                         "take a step (--dt) shorter than the ramp")
    t, x = time_s[inside], values[inside]
    q1, q3 = quartiles(x)
    peak_index = int(np.argmax(np.abs(x)))
    return OutputSummary(name, unit, signed_peak(x), float(t[peak_index]), q1, q3, q3 - q1,
                         float(math.sqrt(np.mean(x**2))), float(values[-1]))


def run(args: argparse.Namespace) -> int:
    from hvtir_vibration.model import LandingProfile, VibrationModel, load_config

    config = load_config(args.config)
    profile = LandingProfile(config.rotors.hover_speed, args.hold, args.ramp, args.stopped)
    model = VibrationModel(config, dt=args.dt, dlpf_cfg=args.dlpf)
    samples = model.advance_to(profile.duration_s, profile)
    force_names = {p.name for p in model.structure.forces}
    summaries = [
        summarise(samples.time_s, samples.output(name), name, "N" if name in force_names else "m/s^2",
                  profile.ramp_window_s)
        for name in samples.output_names
    ]
    if args.out is not None:
        write_csv(args.out / "simulation.csv", samples)
    if args.json:
        print(json.dumps({
            "config": str(args.config), "dt_s": args.dt, "ramp_window_s": list(profile.ramp_window_s),
            "hover_speed_rads": config.rotors.hover_speed, "outputs": [asdict(s) for s in summaries],
        }, indent=2))
    else:
        print_table(args.config, profile, summaries)
    return 0


def print_table(config_path: str, profile: LandingProfile, summaries: list[OutputSummary]) -> None:
    t0, t1 = profile.ramp_window_s
    print(f"{config_path}: landing, hover {profile.hover_speed_rads:.1f} rad/s, lift ramp {t0:g}-{t1:g} s, "
          f"{profile.duration_s:g} s in all (vibration = acceleration without gravity)")
    header = (f"{'output':<10} {'unit':<6} {'peak':>10} {'t_peak':>7} {'Q1':>10} {'Q3':>10} {'IQR':>10} "
              f"{'RMS':>10} {'final':>10}")
    print(header)
    for s in summaries:
        print(f"{s.name:<10} {s.unit:<6} {s.peak:>10.4f} {s.peak_time_s:>7.3f} {s.q1:>10.4f} {s.q3:>10.4f} "
              f"{s.iqr:>10.4f} {s.rms:>10.4f} {s.final:>10.4f}")


def write_csv(path: Path, samples: ModelSamples) -> None:
    from hvtir_vibration.errors import HvtirError

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(["time_s", *samples.output_names,
                             *(f"imu_{n}_specific_force" for n in samples.imu_names),
                             *(f"rotor_{i}_speed_rads" for i in "abcd")])
            for row in np.column_stack([samples.time_s, samples.outputs, samples.specific_force_mps2,
                                        samples.rotor_speed_rads]):
                writer.writerow([f"{v:.9g}" for v in row])
    except OSError as exc:
        raise HvtirError(f"cannot write {path}: {exc.strerror or exc}") from None
    print(f"wrote {path}")
