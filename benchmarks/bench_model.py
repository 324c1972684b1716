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

"""Cost of stepping the vibration model, side by side with two baselines, on one core.

For the lab (34 states) and field (228 states) configs over the MODEL.md section 6 landing
scenario on the 1 ms grid, times in one run:

- ``VibrationModel.advance`` (inputs from the speed schedule, outputs, everything) and the
  raw ``BlockPropagator.run`` on precomputed inputs;
- ``scipy.signal.dlsim`` on the same discretised system, with the first-order hold written
  as a zero-order-hold system on the stacked input [u_k, u_k+1];
- a plain per-step ``x = Phi x + E v`` Python loop;

then sweeps the propagator's block length and reports the largest deviation of the model
from an independent Radau solution of the continuous system (``hvtir_vibration.model.reference``).

Single-threaded on purpose: OMP_NUM_THREADS and OPENBLAS_NUM_THREADS (and MKL's) are set
to 1 inside this script before numpy is imported, so the figures are per core.

    python benchmarks/bench_model.py [--repeat 5] [--blocks 8 16 32 64 128] [--field-radau-s 1.0]
"""
from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

import numpy as np  # noqa: E402
from scipy import signal  # noqa: E402

from hvtir_vibration.model import LandingProfile, VibrationModel, load_config  # noqa: E402
from hvtir_vibration.model.discrete import BlockPropagator, DiscreteSystem, discretise  # noqa: E402
from hvtir_vibration.model.inputs import input_rows, integrate_phase  # noqa: E402
from hvtir_vibration.model.reference import radau_outputs  # noqa: E402

DT = 1e-3  # s: the 1 kHz output grid
WATCHED = ("gripper_e", "line_e", "body", "contact_e")


@dataclass(frozen=True)
class Timing:
    method: str
    seconds: float  # best of the repeats, for the whole scenario
    samples: int

    @property
    def us_per_sample(self) -> float:
        return 1e6 * self.seconds / self.samples

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second at the 1 kHz grid."""
        return self.samples * DT / self.seconds


def best_time(run: Callable[[object], object], repeat: int,
              setup: Callable[[], object] = lambda: None) -> float:
    """s, best of ``repeat`` runs of ``run(setup())``; the setup is not timed."""
    best = float("inf")
    for _ in range(repeat):
        prepared = setup()
        start = time.perf_counter()
        run(prepared)
        best = min(best, time.perf_counter() - start)
    return best


def scenario_inputs(model: VibrationModel, profile: LandingProfile, steps: int) -> np.ndarray:
    """u[0..K] (K+1, 5) exactly as ``VibrationModel.advance`` builds them from a fresh start."""
    rotors = model.config.rotors
    phase0 = np.array(rotors.unbalance_phases)
    speeds = profile.speeds_at(DT * np.arange(steps + 1))
    phases = np.vstack([phase0, integrate_phase(phase0, speeds[0], speeds[1:], DT)])
    return input_rows(rotors, model.config.gravity, speeds, phases)


def stacked_zoh_system(discrete: DiscreteSystem) -> tuple:
    """(A, B, C, D, dt) with input v_k = [u_k, u_k+1]: x+ = Phi x + [E0 E1] v, y = C x + [D 0] v."""
    b = np.hstack([discrete.e0, discrete.e1])
    d = np.hstack([discrete.d, np.zeros_like(discrete.d)])
    return discrete.phi, b, discrete.c, d, discrete.dt


def stacked_inputs(inputs: np.ndarray) -> np.ndarray:
    """v_k = [u_k, u_k+1] for k = 0..K (the last u repeated: it only feeds the unused x[K+1])."""
    following = np.vstack([inputs[1:], inputs[-1:]])
    return np.hstack([inputs, following])


def dlsim_outputs(discrete: DiscreteSystem, x0: np.ndarray, inputs: np.ndarray) -> np.ndarray:
    # dlsim's y_k = C x_k + D v_k with the stacked D = [D 0] gives C x_k + D u_k, as the model.
    _, y, _ = signal.dlsim(stacked_zoh_system(discrete), stacked_inputs(inputs), x0=x0)
    return y[1:]


def loop_outputs(discrete: DiscreteSystem, x0: np.ndarray, inputs: np.ndarray) -> np.ndarray:
    phi, b, c, d, _ = stacked_zoh_system(discrete)
    stacked = stacked_inputs(inputs)
    y = np.empty((len(inputs) - 1, c.shape[0]))
    x = x0
    for k in range(len(inputs) - 1):
        x = phi @ x + b @ stacked[k]
        y[k] = c @ x + d @ stacked[k + 1]
    return y


def radau_deviation(config_path: Path, window_s: float) -> tuple[dict[str, float], float, float]:
    """Max |model - Radau| / max |Radau| per watched output over [0, window_s]; Radau wall time."""
    config = load_config(config_path)
    model = VibrationModel(config, dt=DT)
    profile = LandingProfile(config.rotors.hover_speed)
    steps = round(window_s / DT)
    t_eval = DT * np.arange(1, steps + 1)
    start = time.perf_counter()
    reference = radau_outputs(model, profile, t_eval)
    radau_s = time.perf_counter() - start
    outputs = model.advance(steps, profile).outputs
    deviation = {}
    for name in WATCHED:
        i = model.output_names.index(name)
        deviation[name] = float(np.abs(outputs[:, i] - reference[:, i]).max() / np.abs(reference[:, i]).max())
    return deviation, radau_s, window_s


def time_config(config_path: Path, repeat: int, blocks: list[int]) -> tuple[list[Timing], dict[int, Timing], float]:
    config = load_config(config_path)
    profile = LandingProfile(config.rotors.hover_speed)
    steps = round(profile.duration_s / DT)
    model = VibrationModel(config, dt=DT)
    x0 = model.state
    inputs = scenario_inputs(model, profile, steps)
    discrete = discretise(model.system, DT)
    propagator = BlockPropagator(discrete)

    reference, _ = propagator.run(x0, inputs)
    for name, outputs in (("dlsim", dlsim_outputs(discrete, x0, inputs)),
                          ("loop", loop_outputs(discrete, x0, inputs)),
                          ("advance", VibrationModel(config, dt=DT).advance(steps, profile).outputs)):
        worst = np.abs(outputs - reference).max() / np.abs(reference).max()
        if worst > 1e-8:
            raise SystemExit(f"{config_path.name}: {name} disagrees with BlockPropagator by {worst:.1e}")

    halved = max(1, repeat // 2)  # the per-step baselines are slow and steady
    timings = [
        Timing("VibrationModel.advance",
               best_time(lambda fresh: fresh.advance(steps, profile), repeat,
                         setup=lambda: VibrationModel(config, dt=DT)), steps),
        Timing("BlockPropagator.run", best_time(lambda _: propagator.run(x0, inputs), repeat), steps),
        Timing("scipy.signal.dlsim", best_time(lambda _: dlsim_outputs(discrete, x0, inputs), halved), steps),
        Timing("python loop Phi@x+E@v", best_time(lambda _: loop_outputs(discrete, x0, inputs), halved), steps),
    ]
    sweep = {}
    for block in blocks:
        by_block = BlockPropagator(discrete, block)
        sweep[block] = Timing(f"block {block}", best_time(lambda _: by_block.run(x0, inputs), repeat), steps)
    build_start = time.perf_counter()
    VibrationModel(config, dt=DT)
    build_s = time.perf_counter() - build_start
    return timings, sweep, build_s


def print_timings(name: str, states: int, timings: list[Timing], build_s: float) -> None:
    print(f"\n{name}: {states} states, {timings[0].samples} samples of 1 ms "
          f"(model build, 4 contact states: {build_s:.2f} s)")
    print(f"  {'method':<24} {'total ms':>9} {'us/sample':>10} {'x real time':>12}")
    for t in timings:
        print(f"  {t.method:<24} {1e3 * t.seconds:>9.2f} {t.us_per_sample:>10.3f} {t.real_time_factor:>12.0f}")


def print_sweep(sweep: dict[int, Timing]) -> None:
    fastest = min(sweep, key=lambda b: sweep[b].seconds)
    print(f"  BlockPropagator.run by block length (fastest: {fastest}):")
    print("  " + "  ".join(f"{b:>5}: {sweep[b].us_per_sample:.3f}" for b in sweep) + "  us/sample")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="timing repeats, best kept (default 5)")
    parser.add_argument("--blocks", type=int, nargs="+", default=[4, 8, 16, 32, 64, 128, 256],
                        help="block lengths to sweep")
    parser.add_argument("--field-radau-s", type=float, default=1.0,
                        help="s of the scenario compared with Radau for the field config (default 1.0)")
    args = parser.parse_args(argv)
    print("single-threaded (OMP/OPENBLAS/MKL_NUM_THREADS=1); best of", args.repeat)
    lab, field = ROOT / "config" / "hvtir_lab.yaml", ROOT / "config" / "hvtir_field.yaml"
    for name, path in (("lab", lab), ("field", field)):
        timings, sweep, build_s = time_config(path, args.repeat, args.blocks)
        states = VibrationModel(load_config(path), dt=DT).system.a.shape[0]
        print_timings(name, states, timings, build_s)
        print_sweep(sweep)
    print("\nmax |model - Radau| / max |Radau| (rtol 1e-8), from the steady-hover start:")
    print(f"  {'config':<6} {'window s':>8} {'radau s':>8} " + " ".join(f"{n:>10}" for n in WATCHED))
    for name, path, window in (("lab", lab, 4.0), ("field", field, args.field_radau_s)):
        deviation, radau_s, window_s = radau_deviation(path, window)
        print(f"  {name:<6} {window_s:>8.2f} {radau_s:>8.1f} " + " ".join(f"{deviation[n]:>10.2e}" for n in WATCHED))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
