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

"""Cost of one model_node timer tick (the ROS-free part) against its period, on one core.

The model node advances the model to "now" every tick (200 Hz by default) and publishes
every 1 ms grid sample on 5 virtual IMU and 2 wrench topics.  This script runs the node's
``ModelStepper`` through the MODEL.md section 6 landing on a jittery tick sequence and
prints, side by side in one run:

- ``ModelStepper.tick``: the node's stepping (block stepping of the whole tick at once),
  back to back and then each tick after sleeping a tick period, as the node's thread waits
  for its timer: on these VMs the same work costs several times more after a few ms away
  (the caches the interpreter and numpy need refilled), which is what a live tick pays;
- the per-sample baseline: the same samples advanced one grid step per call;
- the node's serialisation: the bulk CDR encoders (``cdr.py``) making the tick's 7 x K
  messages as bytes, beside rosbags serialising them one message at a time (the baseline);
  the rclpy side of publishing is measured on real rclpy by ``bench_live_ros.py``;

each as mean, 99th-percentile and largest tick cost, and the first two as a share of the
tick period (the largest is the machine's scheduling more than the code's).

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/bench_live.py [--config ...] [--tick-hz 200]
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from hvtir_vibration import conversions
from hvtir_vibration.cdr import imu_encoder, wrench_encoder
from hvtir_vibration.live.model_stepper import ModelStepper
from hvtir_vibration.messages import rosbags_types, typestore
from hvtir_vibration.model import HeldSpeeds, LandingProfile, ModelConfig, VibrationModel, load_config
from hvtir_vibration.paths import shipped_config

NS_PER_S = conversions.NS_PER_S


def jittery_ticks(period_ns: int, duration_s: float, rng: np.random.Generator) -> np.ndarray:
    """Tick times with +-20 % jitter around the nominal period, starting at 1 s of ROS time."""
    count = int(duration_s * NS_PER_S / period_ns)
    jitter = rng.uniform(-0.2, 0.2, count) * period_ns
    return NS_PER_S + np.arange(1, count + 1) * period_ns + jitter.astype(np.int64)


def stepper_ticks(config: ModelConfig, ticks_ns: np.ndarray, profile: LandingProfile,
                  pause_s: float = 0.0) -> list[float]:
    """Each tick's cost; with ``pause_s``, each after sleeping that long, as the node's thread waits for its timer."""
    stepper = ModelStepper(VibrationModel(config, dlpf_cfg=3), command_timeout_s=1.0)
    costs = []
    for now in ticks_ns:
        t = (now - ticks_ns[0]) / NS_PER_S
        stepper.on_command(int(now), profile.speeds_at(np.array([t]))[0])
        if pause_s:
            time.sleep(pause_s)
        start = time.perf_counter()
        stepper.tick(int(now))
        costs.append(time.perf_counter() - start)
    return costs


def per_sample_ticks(config: ModelConfig, ticks_ns: np.ndarray, profile: LandingProfile, dt_ns: int) -> list[float]:
    model = VibrationModel(config, dlpf_cfg=3)
    origin, done, costs = int(ticks_ns[0]), 0, []
    for now in ticks_ns:
        t = (now - origin) / NS_PER_S
        held = HeldSpeeds(profile.speeds_at(np.array([t]))[0])
        due = (int(now) - origin) // dt_ns - done
        start = time.perf_counter()
        for _ in range(due):
            model.advance(1, held)
        costs.append(time.perf_counter() - start)
        done += due
    return costs


def encode_ticks(samples_per_tick: int, ticks: int) -> list[float]:
    imus = [imu_encoder(f"imu_{i}_link") for i in range(5)]
    wrenches = [wrench_encoder(f"gripper_{g}_link") for g in "ef"]
    stamps = NS_PER_S + np.arange(samples_per_tick) * 1_000_000
    force, contact = np.full((samples_per_tick, 3), 9.81), np.full(samples_per_tick, 62.8)
    costs = []
    for _ in range(ticks):
        start = time.perf_counter()
        for encoder in imus:
            encoder.encode(stamps, force)
        for encoder in wrenches:
            encoder.encode(stamps, contact)
        costs.append(time.perf_counter() - start)
    return costs


def serialise_ticks(samples_per_tick: int, ticks: int) -> list[float]:
    types, store = rosbags_types(), typestore()
    imu = conversions.imu(types, NS_PER_S, "gripper_imu_link", (0.0, 0.0, 9.81))
    wrench = conversions.contact_wrench(types, NS_PER_S, "gripper_e_link", 62.8)
    costs = []
    for _ in range(ticks):
        start = time.perf_counter()
        for _ in range(samples_per_tick):
            for _ in range(5):
                store.serialize_cdr(imu, imu.__msgtype__)
            for _ in range(2):
                store.serialize_cdr(wrench, wrench.__msgtype__)
        costs.append(time.perf_counter() - start)
    return costs


def row(label: str, costs: list[float], period_s: float) -> str:
    mean, p99, worst = float(np.mean(costs)), float(np.percentile(costs, 99)), float(np.max(costs))
    return (f"  {label:<44} {mean * 1e3:7.3f} {p99 * 1e3:7.3f} {worst * 1e3:7.3f} "
            f"{100 * mean / period_s:7.1f}% {100 * p99 / period_s:7.1f}%")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=shipped_config("hvtir_lab.yaml"))
    parser.add_argument("--tick-hz", type=float, default=200.0, help="model_node tick_rate_hz (default: %(default)s)")
    args = parser.parse_args()
    config = load_config(args.config)
    period_ns = int(round(NS_PER_S / args.tick_hz))
    period_s = period_ns / NS_PER_S
    profile = LandingProfile(config.rotors.hover_speed)
    ticks = jittery_ticks(period_ns, profile.duration_s, np.random.default_rng(0))
    dt_ns = 1_000_000
    print(f"{args.config.name}: 1 kHz grid, {len(ticks)} ticks at {args.tick_hz:g} Hz (+-20 % jitter), "
          f"{period_s * 1e3:g} ms period, 5 IMU + 2 wrench topics")
    print(f"  {'per tick':<44} {'mean ms':>7} {'p99 ms':>7} {'max ms':>7} {'mean':>8} {'p99':>8}  (of the period)")
    print(row("ModelStepper.tick (the node's stepping)", stepper_ticks(config, ticks, profile), period_s))
    print(row("... each after sleeping a period (as live)", stepper_ticks(config, ticks, profile, period_s), period_s))
    print(row("baseline: one advance(1) per grid sample", per_sample_ticks(config, ticks, profile, dt_ns), period_s))
    samples_per_tick = int(round(period_ns / dt_ns))
    print(row(f"bulk CDR encoders, 7 x {samples_per_tick} messages", encode_ticks(samples_per_tick, 200), period_s))
    print(row(f"baseline: rosbags serialise 7 x {samples_per_tick} messages", serialise_ticks(samples_per_tick, 200),
              period_s))


if __name__ == "__main__":
    main()
