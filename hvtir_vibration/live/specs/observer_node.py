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

"""observer_node's parameters and the settings they make."""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from hvtir_vibration.live.params import ParamSpec, ParamSpecs, Value, number, same_length, texts
from hvtir_vibration.live.specs.common import (
    MODEL_CONFIG, TAKE_BATCHES, MountedSensor, model_config_path, mounted_sensors, mounting_reason, optional_dlpf,
    pairs_reason,
)
from hvtir_vibration.observe.grid import MAX_GAP_S
from hvtir_vibration.observe.system import ObserverNoise
from hvtir_vibration.topics import DEFAULT_PAIRS


_NOISE = ObserverNoise()
OBSERVER_NODE = ParamSpecs(
    [
        MODEL_CONFIG,
        ParamSpec("dlpf_cfg", 3, "MPU6050 DLPF_CFG of the sensors, as the observer models their filter (-1: none)",
                  bounds=(-1, 6)),
        ParamSpec("sensors", tuple(f"{s}:{p}" for s, p in DEFAULT_PAIRS.items()),
                  "fused sensors as 'measured sensor:model point'", check=pairs_reason),
        ParamSpec("mountings", ("+z",) * len(DEFAULT_PAIRS), "sensor axis pointing up, per sensor",
                  check=mounting_reason),
        ParamSpec("tick_rate_hz", 25.0, "rate (Hz) at which the observer catches up", bounds=(1.0, 1000.0)),
        ParamSpec("lag_s", 0.2, "the longest the observer waits for a sensor's samples (s behind ROS time); "
                  "it steps as far as every sensor's samples reach", bounds=(0.0, 1.0)),
        ParamSpec("max_gap_s", MAX_GAP_S, "a grid time with no sample this close on both sides is a missing sample (s)",
                  bounds=(1e-4, 0.1)),
        ParamSpec("nis_window_s", 1.0, "window of the normalised innovation squared and its chi-square band (s)",
                  bounds=(0.01, 60.0)),
        ParamSpec("accel_noise_density_g_rthz", _NOISE.accel_noise_density_g_rthz,
                  "accelerometer white noise (g/sqrt(Hz); datasheet 400e-6)", bounds=(0.0, 1.0)),
        ParamSpec("contact_force_n", _NOISE.contact_force_n, "1 sigma of each contact force error (N)",
                  bounds=(0.0, 1e4)),
        ParamSpec("line_force_n", _NOISE.line_force_n, "1 sigma of each external force on the line (N)",
                  bounds=(0.0, 1e4)),
        ParamSpec("force_correlation_s", _NOISE.force_correlation_s, "correlation time of those forces (s)",
                  bounds=(1e-4, 60.0)),
        ParamSpec("unbalance_error", _NOISE.unbalance_error, "1 sigma of the rotors' unbalance error in phase and "
                  "in quadrature before any is learned, relative to the model's unbalance", bounds=(1e-3, 100.0)),
        ParamSpec("unbalance_memory_s", _NOISE.unbalance_memory_s, "memory of the unbalance error's estimate (s)",
                  bounds=(1e-2, 3600.0)),
        ParamSpec("command_timeout_s", 0.5, "rotor commands older than this are stale (s)", bounds=(0.01, 60.0)),
        ParamSpec("max_catch_up_s", 1.0, "a clock leap longer than this restarts the observer (s)",
                  bounds=(0.01, 60.0)),
        ParamSpec("diagnostics_period_s", 1.0, "period of /diagnostics (s)", bounds=(0.1, 60.0)),
        TAKE_BATCHES,
    ],
    [same_length("sensors", "mountings")],
)


@dataclass(frozen=True)
class ObserverNodeSettings:
    config_path: Path
    dlpf_cfg: int | None
    inputs: tuple[MountedSensor, ...]
    tick_period_s: float
    lag_s: float
    max_gap_s: float
    nis_window_s: float
    noise: ObserverNoise
    command_timeout_s: float
    max_catch_up_s: float
    diagnostics_period_s: float
    take_batches: bool


def observer_node_settings(values: Mapping[str, Value]) -> ObserverNodeSettings:
    v = OBSERVER_NODE.validated(values)
    return ObserverNodeSettings(
        config_path=model_config_path(str(v["model_config"])),
        dlpf_cfg=optional_dlpf(v["dlpf_cfg"]),
        inputs=mounted_sensors(texts(v["sensors"]), texts(v["mountings"])),
        tick_period_s=1.0 / number(v["tick_rate_hz"]),
        lag_s=number(v["lag_s"]),
        max_gap_s=number(v["max_gap_s"]),
        nis_window_s=number(v["nis_window_s"]),
        noise=ObserverNoise(
            accel_noise_density_g_rthz=number(v["accel_noise_density_g_rthz"]),
            contact_force_n=number(v["contact_force_n"]), line_force_n=number(v["line_force_n"]),
            force_correlation_s=number(v["force_correlation_s"]),
            unbalance_error=number(v["unbalance_error"]), unbalance_memory_s=number(v["unbalance_memory_s"]),
        ),
        command_timeout_s=number(v["command_timeout_s"]),
        max_catch_up_s=number(v["max_catch_up_s"]),
        diagnostics_period_s=number(v["diagnostics_period_s"]),
        take_batches=bool(v["take_batches"]),
    )
