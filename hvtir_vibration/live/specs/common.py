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

"""What several nodes' parameters share: the model points, the model config, pairs and mountings."""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from hvtir_vibration.compare.series import window_problem
from hvtir_vibration.errors import ConfigError
from hvtir_vibration.live.params import ParamSpec, Value, distinct_name_tokens, each, elements, integer
from hvtir_vibration.model.structure import IMU_POINTS
from hvtir_vibration.mounting import Mounting
from hvtir_vibration.paths import shipped_config
from hvtir_vibration.topics import DEFAULT_PAIRS, imu_frame

#: The model's virtual IMU sites (``Structure.accelerations``).
MODEL_POINTS: tuple[str, ...] = IMU_POINTS
LAB_CONFIG = "hvtir_lab.yaml"


def mounting_reason(value: Value) -> str | None:
    """A check: an up axis (+x, -x, +y, -y, +z, -z), each element of an array."""
    for item in each(value):
        try:
            Mounting.parse(str(item))
        except ConfigError as exc:
            return str(exc)
    return None


def window_reason(value: Value) -> str | None:
    """A check: [t0, t1] in s, finite, t0 < t1."""
    return window_problem(list(value) if isinstance(value, tuple) else value)


def optional_dlpf(value: Value) -> int | None:
    """A ``dlpf_cfg`` parameter as the model takes it: -1 (no filter) is None."""
    dlpf = integer(value)
    return None if dlpf < 0 else dlpf


def frame_of_point(point: str) -> str:
    """The frame of the real sensor a point is compared with, so both share one frame_id."""
    sensors = {p: s for s, p in DEFAULT_PAIRS.items()}
    return imu_frame(sensors.get(point, point))


def model_config_path(value: str) -> Path:
    """The model config file: the parameter's path, or the shipped lab config when empty."""
    return Path(value) if value else shipped_config(LAB_CONFIG)


MODEL_CONFIG = ParamSpec("model_config", "", "model config YAML; empty: the shipped config/hvtir_lab.yaml")
#: A consumer of the 1 kHz IMU streams in a process of its own takes their batches: a message per
#: publish instead of per sample (hvtir_vibration.batches).
TAKE_BATCHES = ParamSpec(
    "take_batches", True, "take the IMU streams as their '<topic>/batch' Float64MultiArray companions, a message "
    "per publish; false: as sensor_msgs/Imu, for a source that publishes only those (ros2 bag play of a recording)",
)


def parse_pair(text: str) -> tuple[str, str]:
    """``sensor:point`` -> (measured sensor, model point)."""
    sensor, sep, point = str(text).partition(":")
    if not sep or not sensor or point not in MODEL_POINTS:
        raise ConfigError(f"a pair must be 'sensor:point' with point one of {list(MODEL_POINTS)}, got {text!r}")
    return sensor, point


def pairs_reason(value: Value) -> str | None:
    """A check: sensor:point pairs, each sensor once, each point a model point."""
    try:
        sensors = [parse_pair(str(p))[0] for p in elements(value)]
    except ConfigError as exc:
        return str(exc)
    return distinct_name_tokens(tuple(sensors))


@dataclass(frozen=True)
class MountedSensor:
    """A measured sensor, the model point it sits at, and which of its axes points up."""

    sensor: str
    point: str
    mounting: Mounting

    @property
    def name(self) -> str:
        return self.sensor


def mounted_sensors(pairs: Sequence[str], mountings: Sequence[str]) -> tuple[MountedSensor, ...]:
    """The ``sensor:point`` and mounting parameters (validated, of one length) as sensors."""
    return tuple(MountedSensor(*parse_pair(p), Mounting.parse(m)) for p, m in zip(pairs, mountings))
