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

"""What a replay compares: topics, sensor -> model point pairs, mountings, model grid, windows.

Read from a small YAML (``config/replay.yaml``) and overridden from the command line.
Times are seconds since the stamp of the bag's first rotor command.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Literal, TypedDict


from hvtir_vibration import names, topics
from hvtir_vibration.compare.series import checked_window
from hvtir_vibration.dlpf import dlpf_setting
from hvtir_vibration.errors import ConfigError
from hvtir_vibration.live.specs.imu_node import DEFAULT_ACCEL_STDDEV_MPS2, imu_node_settings_from_file
from hvtir_vibration.model.simulator import MIN_DT_S
from hvtir_vibration.model.structure import IMU_POINTS
from hvtir_vibration.mounting import Mounting
from hvtir_vibration.paths import shipped_config
from hvtir_vibration.yamlfile import NUMBER_AS_TEXT, finite_number, is_number_text, load_yaml, unknown_keys

if TYPE_CHECKING:
    from typing_extensions import Unpack  # typing's own from Python 3.11

DEFAULT_SETTINGS = "replay.yaml"


#: ``still_interval_s``: the steady hover found in the commands (``compare.steady_hover``).
AUTO: Literal["auto"] = "auto"


@dataclass(frozen=True)
class SensorPair:
    """A measured IMU and the model point it is compared with; the pair is named after the sensor."""

    sensor: str  # e.g. "gripper"
    topic: str  # its sensor_msgs/Imu topic
    point: str  # model virtual IMU, e.g. "gripper_e"
    mounting: Mounting


class PairChanges(TypedDict, total=False):
    """What :meth:`ReplaySettings.with_pair` changes of a pair."""

    topic: str
    point: str
    mounting: Mounting


@dataclass(frozen=True)
class ReplaySettings:
    pairs: tuple[SensorPair, ...]
    command_topic: str = topics.ROTOR_COMMAND
    joints: tuple[str, ...] = topics.ROTOR_JOINTS
    dt_s: float = 1e-3
    dlpf_cfg: int | None = 3
    #: where the sensors are still, for their bias: AUTO finds the steady hover before the
    #: landing in the commands; None removes no bias
    still_interval_s: tuple[float, float] | None | Literal["auto"] = AUTO
    window_s: tuple[float, float] | None = None
    max_lag_s: float | None = 0.02
    lowpass_hz: float | None = None
    #: the sensors' noise (1 sigma, m/s²): a window whose prediction is buried in it gets no ratios,
    #: as the live comparator gives none (``compare.below_noise``)
    noise_stddev_mps2: float = DEFAULT_ACCEL_STDDEV_MPS2
    chunk_s: float = 1.0  # s of model time per streaming step (progress, bounded memory)
    #: the robot's ROS namespace: relative topic names resolve in it (``names.resolve``)
    namespace: str = "/"
    #: run the contact force observer over the landing too (``replay.observed``)
    observer: bool = True

    def __post_init__(self) -> None:
        if not self.pairs:
            raise ConfigError("replay settings: no sensor pairs to compare")
        object.__setattr__(self, "namespace", names.namespace(self.namespace))
        for topic in (self.command_topic, *(p.topic for p in self.pairs)):
            self.resolved(topic)  # a name ROS would refuse is refused here, before the bag is read
        sensors = [p.sensor for p in self.pairs]
        if len(set(sensors)) != len(sensors):
            raise ConfigError(f"replay settings: a sensor appears twice in {sensors}")
        if not (math.isfinite(self.dt_s) and MIN_DT_S <= self.dt_s <= 0.1):
            raise ConfigError(f"model.dt must be a time step in [{MIN_DT_S:g}, 0.1] s, got {self.dt_s!r}")
        for pair in self.pairs:  # before the bag is read and the model run: a typo was found after both
            if pair.point not in IMU_POINTS:
                raise ConfigError(
                    f"sensor {pair.sensor!r}: model point {pair.point!r} is not one of {list(IMU_POINTS)} "
                    "(give it with --pair SENSOR=POINT, or the settings' point:)")
        if self.dlpf_cfg is not None:
            dlpf_setting(self.dlpf_cfg)
        if not (math.isfinite(self.chunk_s) and self.chunk_s > 0.0):
            raise ConfigError(f"chunk must be a positive time, got {self.chunk_s!r} s")

    def resolved(self, topic: str) -> str:
        """``topic`` fully qualified in the settings' namespace."""
        return names.resolve(topic, self.namespace)

    def with_pair(self, sensor: str, **changes: Unpack[PairChanges]) -> ReplaySettings:
        """A copy with ``sensor``'s pair changed (topic, point, mounting), added if new."""
        pairs = {p.sensor: p for p in self.pairs}
        base = pairs.get(sensor) or default_pair(sensor)
        pairs[sensor] = dataclasses.replace(base, **changes)
        return dataclasses.replace(self, pairs=tuple(pairs.values()))


def _section(data: Mapping[str, object], key: str, allowed: set[str]) -> Mapping[str, object]:
    value = data.get(key) or {}
    if not isinstance(value, Mapping):
        raise ConfigError(f"{key}: expected a mapping, got {value!r}")
    unknown = unknown_keys(value, allowed)
    if unknown:
        raise ConfigError(f"unknown key {key}.{unknown[0]!r}")
    return value


def _namespace(value: object) -> str:
    if value is None:
        return "/"
    if not isinstance(value, str):  # `namespace: false` was the root
        raise ConfigError(f"namespace: expected a ROS namespace such as /robot1, got {value!r}")
    return value


def _optional_number(value: object, key: str) -> float | None:
    if value is None:
        return None
    number = finite_number(value)
    if number is None:
        hint = f" ({value!r} is text: {NUMBER_AS_TEXT})" if is_number_text(value) else ""
        raise ConfigError(f"{key}: expected a finite number or null, got {str(value)[:40]}{hint}")
    return number


def _noise_stddev(value: object) -> float:
    number = _optional_number(value, "comparison.noise_stddev")
    if number is None or number < 0.0:
        raise ConfigError(f"comparison.noise_stddev: expected a sensor noise >= 0 m/s², got {value!r}")
    return number


def _still_interval(value: object) -> tuple[float, float] | None | Literal["auto"]:
    if value == AUTO:
        return AUTO
    return _optional_interval(value, "comparison.still_interval", also="'auto', ")


def _optional_interval(value: object, key: str, also: str = "") -> tuple[float, float] | None:
    if value is None:
        return None
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ConfigError(f"{key}: expected {also}[t0, t1] in s or null, got {value!r}")
    return checked_window([_optional_number(v, key) for v in value], f"{key}:")


@lru_cache(maxsize=1)
def live_sensors() -> dict[str, SensorPair]:
    """Each sensor of the shipped ``config/params/imu_node.yaml`` as replay pairs it: its data_raw
    topic, its model point and its mounting.  The one place both the live suite and replay take
    their defaults from, so that they cannot disagree (a bag's /tf_static overrides both)."""
    settings = imu_node_settings_from_file(shipped_config("params/imu_node.yaml"))
    return {s.name: SensorPair(s.name, topics.measured_imu(s.name), s.simulated_point, s.mounting)
            for s in settings.sensors}


def default_pair(sensor: str) -> SensorPair:
    """The live suite's pair for ``sensor``, or one on its default topic, point and +z up."""
    return live_sensors().get(sensor) or SensorPair(
        sensor, topics.measured_imu(sensor), topics.DEFAULT_PAIRS.get(sensor, sensor), Mounting.up_axis("+z"))


def _pair(sensor: str, value: object) -> SensorPair:
    if not isinstance(value, Mapping):
        raise ConfigError(f"sensors.{sensor}: expected a mapping with topic, point, mounting, got {value!r}")
    unknown = unknown_keys(value, {"topic", "point", "mounting"})
    if unknown:
        raise ConfigError(f"unknown key sensors.{sensor}.{unknown[0]}")
    default = default_pair(str(sensor))
    try:
        mounting = Mounting.parse(value["mounting"]) if "mounting" in value else default.mounting
    except ConfigError as exc:
        raise ConfigError(f"sensors.{sensor}.mounting: {exc}") from None
    return SensorPair(
        sensor=str(sensor),
        topic=str(value.get("topic", default.topic)),
        point=str(value.get("point", default.point)),
        mounting=mounting,
    )


def settings_from_dict(data: object) -> ReplaySettings:
    if not isinstance(data, Mapping):
        raise ConfigError(f"replay settings: expected a mapping of keys, got {data!r}")
    unknown = unknown_keys(data, {"namespace", "command_topic", "model", "comparison", "sensors"})
    if unknown:
        raise ConfigError(f"replay settings: unknown key {unknown[0]!r}")
    model = _section(data, "model", {"dt", "dlpf_cfg"})
    comparison = _section(data, "comparison", {"still_interval", "window", "max_lag", "lowpass", "noise_stddev"})
    sensors = data.get("sensors")
    if not isinstance(sensors, Mapping) or not sensors:
        raise ConfigError("sensors: expected a mapping of measured sensor names to {topic, point, mounting}")
    dlpf_cfg = model.get("dlpf_cfg", 3)
    if dlpf_cfg is not None and (isinstance(dlpf_cfg, bool) or not isinstance(dlpf_cfg, int)):
        raise ConfigError(f"model.dlpf_cfg: expected an integer 0..6 or null, got {dlpf_cfg!r}")
    dt = _optional_number(model.get("dt", 1e-3), "model.dt")
    return ReplaySettings(
        pairs=tuple(_pair(name, value) for name, value in sensors.items()),
        command_topic=str(data.get("command_topic", topics.ROTOR_COMMAND)),
        namespace=_namespace(data.get("namespace")),
        dt_s=1e-3 if dt is None else dt,
        dlpf_cfg=dlpf_cfg,
        still_interval_s=_still_interval(comparison.get("still_interval", AUTO)),
        window_s=_optional_interval(comparison.get("window"), "comparison.window"),
        max_lag_s=_optional_number(comparison.get("max_lag", 0.02), "comparison.max_lag"),
        lowpass_hz=_optional_number(comparison.get("lowpass"), "comparison.lowpass"),
        noise_stddev_mps2=_noise_stddev(comparison.get("noise_stddev", DEFAULT_ACCEL_STDDEV_MPS2)),
    )


def load_settings(path: str | Path) -> ReplaySettings:
    return load_yaml(path, "replay settings", settings_from_dict)
