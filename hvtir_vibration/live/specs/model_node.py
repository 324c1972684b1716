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

"""model_node's parameters and the settings they make."""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from hvtir_vibration.live.params import ParamSpec, ParamSpecs, Value, distinct, frame_ids, number, same_length, texts
from hvtir_vibration.live.specs.common import (
    frame_of_point, MODEL_CONFIG, model_config_path, MODEL_POINTS, mounting_reason, optional_dlpf,
)
from hvtir_vibration.mounting import Mounting


MODEL_NODE = ParamSpecs(
    [
        MODEL_CONFIG,
        ParamSpec("dt_s", 0.001, "model grid step (s); every grid sample is published; the model refuses one its "
                  "rotors' unbalance turns more than 0.35 rad in at hover (2 ms on the lab config)",
                  bounds=(1e-4, 0.01)),
        ParamSpec("tick_rate_hz", 200.0, "timer rate (Hz) at which the model catches up with the clock",
                  bounds=(1.0, 1000.0)),
        ParamSpec("dlpf_cfg", 3, "MPU6050 DLPF_CFG applied to the virtual IMUs (-1: unfiltered)", bounds=(-1, 6)),
        ParamSpec("imu_points", MODEL_POINTS, "model points published as virtual IMUs",
                  choices=MODEL_POINTS, check=distinct),
        ParamSpec("imu_frames", tuple(frame_of_point(p) for p in MODEL_POINTS),
                  "frame_id of each virtual IMU (that of the real sensor it is compared with)", check=frame_ids),
        ParamSpec("imu_mountings", ("+z",) * len(MODEL_POINTS),
                  "sensor axis pointing up for each virtual IMU (+x..-z), as the real sensor is mounted",
                  check=mounting_reason),
        ParamSpec("publish_wrench", True, "publish the contact forces as WrenchStamped"),
        ParamSpec("command_timeout_s", 0.5, "rotor commands older than this are stale (s)",
                  bounds=(0.01, 60.0), read_only=False),
        ParamSpec("max_catch_up_s", 1.0, "a clock leap longer than this restarts the model instead of stepping (s)",
                  bounds=(0.01, 60.0)),
        ParamSpec("diagnostics_period_s", 1.0, "period of /diagnostics (s)", bounds=(0.1, 60.0)),
    ],
    [same_length("imu_points", "imu_frames", "imu_mountings")],
)


@dataclass(frozen=True)
class VirtualImu:
    point: str
    frame_id: str
    mounting: Mounting


@dataclass(frozen=True)
class ModelNodeSettings:
    config_path: Path
    dt_s: float
    tick_period_s: float
    dlpf_cfg: int | None
    imus: tuple[VirtualImu, ...]
    publish_wrench: bool
    command_timeout_s: float
    max_catch_up_s: float
    diagnostics_period_s: float


def model_node_settings(values: Mapping[str, Value]) -> ModelNodeSettings:
    v = MODEL_NODE.validated(values)
    return ModelNodeSettings(
        config_path=model_config_path(str(v["model_config"])),
        dt_s=number(v["dt_s"]),
        tick_period_s=1.0 / number(v["tick_rate_hz"]),
        dlpf_cfg=optional_dlpf(v["dlpf_cfg"]),
        imus=tuple(
            VirtualImu(p, f, Mounting.parse(m))
            for p, f, m in zip(texts(v["imu_points"]), texts(v["imu_frames"]), texts(v["imu_mountings"]))
        ),
        publish_wrench=bool(v["publish_wrench"]),
        command_timeout_s=number(v["command_timeout_s"]),
        max_catch_up_s=number(v["max_catch_up_s"]),
        diagnostics_period_s=number(v["diagnostics_period_s"]),
    )
