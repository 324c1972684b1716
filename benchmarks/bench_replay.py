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

"""Replay speed on a 60 s synthetic landing bag: 3 IMUs at 1 kHz, commands at 100 Hz.

Prints, from the same run: the baselines (reading the bag's raw messages with rosbags;
deserialising every Imu with rosbags' ``deserialize_cdr``; the model alone; rosbags
writing as many pre-serialised messages as the result bag holds) and the replay itself
(read + decode + model + compare), then the result bag, the report files, and all of it.
Real-time factor = bag duration / wall time.  Target: replay >= 50x.

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/bench_replay.py [--repeat 3]
"""
from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from rosbags.rosbag2 import Reader

from hvtir_vibration import qos
from hvtir_vibration.messages import IMU, typestore
from hvtir_vibration.model import CommandTrack, load_config
from hvtir_vibration.paths import shipped_config
from hvtir_vibration.replay.bagio import BagReader, BagWriter
from hvtir_vibration.cdr import imu_encoder
from hvtir_vibration.replay.progress import SilentProgress
from hvtir_vibration.replay.report import text_report, write_reports
from hvtir_vibration.replay.resultbag import write_result_bag
from hvtir_vibration.replay.run import relative_s, replay, replay_model, run_model
from hvtir_vibration.replay.samplebag import SampleBagRecipe, write_sample_bag
from hvtir_vibration.replay.settings import load_settings

T = TypeVar("T")
RECIPE = SampleBagRecipe(extra_hover_s=10.0, landing_hold_s=5.0, landing_ramp_s=30.0, landing_stopped_s=15.0)


def timed(label: str, duration_s: float, action: Callable[[int], T], repeat: int) -> T:
    """Best wall time of ``repeat`` runs of ``action(attempt)``, printed; returns the last value."""
    best = float("inf")
    for attempt in range(repeat):
        start = time.perf_counter()
        value = action(attempt)
        best = min(best, time.perf_counter() - start)
    print(f"{label:<46} {best:7.3f} s  {duration_s / best:7.1f}x real time")
    return value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="best of this many runs (default: %(default)s)")
    repeat = parser.parse_args().repeat
    config = load_config(shipped_config("hvtir_lab.yaml"))
    settings = load_settings(shipped_config("replay.yaml"))
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "bag"
        write_sample_bag(bag, RECIPE, shipped_config("hvtir_lab.yaml"))
        duration = RECIPE.duration_s
        size = sum(p.stat().st_size for p in bag.iterdir()) / 2**20
        print(f"bag: {duration:g} s, 3 IMUs at {RECIPE.imu_rate_hz:g} Hz + commands at {RECIPE.command_rate_hz:g} Hz, "
              f"{size:.1f} MiB (zstd mcap)")
        store = typestore()

        def raw_read(_: int) -> int:
            with Reader(bag) as reader:
                return sum(1 for _ in reader.messages())

        def deserialise_all(_: int) -> int:
            with Reader(bag) as reader:
                return sum(1 for c, _, raw in reader.messages() if c.msgtype == IMU and store.deserialize_cdr(raw, IMU))

        def write_floor(attempt: int) -> None:
            raw = imu_encoder("x").encode([0], [[0.0, 0.0, 9.81]])[0]
            with BagWriter(Path(tmp) / f"floor{attempt}") as out:
                out.add_topic("x", IMU, qos.SENSOR)
                for k in range(10 * int(duration * RECIPE.imu_rate_hz)):
                    out.write_raw("x", k, raw)

        print("baselines")
        count = timed("  rosbags: read raw messages", duration, raw_read, repeat)
        timed("  rosbags: read + deserialize_cdr every Imu", duration, deserialise_all, repeat)
        with BagReader(bag) as reader:
            _, commands = reader.read([], settings.command_topic, settings.joints)
        track = CommandTrack(relative_s(commands.stamp_ns, commands.stamp_ns[0]), commands.speeds_rads)
        timed("  model alone (streaming, 1 ms, DLPF)", duration,
              lambda _: run_model(replay_model(config, settings, track), settings, track, duration, SilentProgress()),
              repeat)
        timed("  rosbags: write 600k pre-serialised messages", duration, write_floor, repeat)
        print(f"replay ({count} messages)")
        result = timed("  replay: read + decode + model + compare", duration,
                       lambda _: replay(bag, config, settings), repeat)
        timed("  result bag (3+3 IMUs, 2+2 wrenches at 1 kHz)", duration,
              lambda attempt: write_result_bag(Path(tmp) / f"result{attempt}", result), repeat)
        timed("  report text/JSON/CSV", duration,
              lambda attempt: write_reports(result, Path(tmp) / f"out{attempt}", text_report(result, "lab")), repeat)
        no_lag = dataclasses.replace(settings, max_lag_s=None)
        timed("  replay without the lag search", duration, lambda _: replay(bag, config, no_lag), repeat)

        def everything(attempt: int) -> None:
            full = replay(bag, config, settings)
            write_reports(full, Path(tmp) / f"all{attempt}", text_report(full, "lab"))
            write_result_bag(Path(tmp) / f"all{attempt}" / "result", full)

        timed("  replay + reports + result bag (no plots)", duration, everything, repeat)


if __name__ == "__main__":
    main()
