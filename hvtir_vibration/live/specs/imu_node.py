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

"""imu_node's parameters (and each sensor's) and the settings they make."""
from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

from hvtir_vibration.errors import ConfigError
from hvtir_vibration.live.imu_poller import SensorSettings
from hvtir_vibration.live.params import (
    ParamSpec, ParamSpecs, Value, distinct_name_tokens, frame_ids, integer, number, texts,
)
from hvtir_vibration.live.specs.common import MODEL_CONFIG, model_config_path, MODEL_POINTS, mounting_reason
from hvtir_vibration.mounting import Mounting
from hvtir_vibration.mpu6050 import Mpu6050Config
from hvtir_vibration.topics import DEFAULT_PAIRS, imu_frame
from hvtir_vibration.yamlfile import load_yaml


#: 400 µg/√Hz over the DLPF_CFG 3 noise bandwidth (44 Hz × π/2), and 0.005 °/s/√Hz over 42 Hz × π/2.
DEFAULT_ACCEL_STDDEV_MPS2 = 0.033
DEFAULT_GYRO_STDDEV_RADS = 7.1e-4

IMU_NODE = ParamSpecs(
    [
        ParamSpec("source", "hardware", "'hardware' (I2C) or 'simulated' (emulated chips measuring an offset model)",
                  choices=("hardware", "simulated")),
        ParamSpec("sensors", tuple(DEFAULT_PAIRS), "names of the sensors; each has the '<name>.*' parameters",
                  check=distinct_name_tokens),
        ParamSpec("poll_rate_hz", 100.0, "FIFO poll rate (Hz); the 1 kB FIFO holds 170 accel samples",
                  bounds=(10.0, 1000.0)),
        ParamSpec("shared_transfers", True,
                  "drain the FIFOs of a bus's chips in one I2C transfer per step: half the transfers of two "
                  "chips, each chip's samples later by the others' data"),
        ParamSpec("publish_gyro", False, "put the gyro in the FIFO and publish angular velocity"),
        ParamSpec("reopen_interval_s", 1.0, "retry period for a sensor that failed (s)", bounds=(0.1, 60.0)),
        ParamSpec("calibration_samples", 500, "still samples averaged by the calibrate service",
                  bounds=(10, 100000)),
        ParamSpec("temperature_period_s", 1.0, "period of the temperature topic (s)", bounds=(0.1, 60.0)),
        ParamSpec("diagnostics_period_s", 1.0, "period of /diagnostics (s)", bounds=(0.1, 60.0)),
        MODEL_CONFIG,
        ParamSpec("simulated_offsets", ("rotors.unbalance_amplitude*=1.2",),
                  "simulated source: offsets 'key*=factor' / 'key+=delta' of the measured model"),
        ParamSpec("simulated_seed", 1, "simulated source: seed of the chips' errors and noise", bounds=(0, 2**31 - 1)),
        ParamSpec("simulated_bus_hz", 400000.0,
                  "simulated source: I2C clock (Hz) at which each transfer takes its wire time, as on the robot "
                  "(0: transfers take no time)", bounds=(0.0, 3.4e6)),
    ]
)


def _range_reason(allowed: tuple[int, ...]) -> Callable[[Value], str | None]:
    def check(value: Value) -> str | None:
        return None if value in allowed else f"must be one of {list(allowed)}, got {value!r}"

    check.__doc__ = f"A check: one of {list(allowed)}."
    return check


def sensor_specs(name: str, index: int = 0) -> ParamSpecs:
    """The parameters of sensor ``name``, all under ``<name>.``.

    The ``index``-th sensor defaults to bus 1 + index // 2 at 0x68 + index % 2: two chips per bus.
    """
    default_point = DEFAULT_PAIRS.get(name, "gripper_e")
    calibration = f"~/.ros/hvtir_vibration/{name}_calibration.yaml"
    return ParamSpecs(
        [
            ParamSpec(f"{name}.bus", 1 + index // 2, "I2C bus number (/dev/i2c-N)", bounds=(0, 255)),
            ParamSpec(f"{name}.address", 0x68 + index % 2, "I2C address: 104 (0x68, AD0 low) or 105 (0x69)",
                      bounds=(0x68, 0x69)),
            ParamSpec(f"{name}.frame_id", imu_frame(name), "frame_id of its messages", check=frame_ids),
            ParamSpec(f"{name}.accel_range_g", 2, "accelerometer full scale (g)", check=_range_reason((2, 4, 8, 16))),
            ParamSpec(f"{name}.gyro_range_dps", 250, "gyroscope full scale (°/s)",
                      check=_range_reason((250, 500, 1000, 2000))),
            ParamSpec(f"{name}.dlpf_cfg", 3, "DLPF_CFG (0: 260 Hz .. 6: 5 Hz)", bounds=(0, 6)),
            ParamSpec(f"{name}.sample_rate_hz", 1000.0, "output rate (Hz) = 1 kHz / (1 + SMPLRT_DIV)",
                      bounds=(3.92, 1000.0)),
            ParamSpec(f"{name}.mounting", "+z", "sensor axis pointing up (+x..-z)", check=mounting_reason),
            ParamSpec(f"{name}.calibration_file", calibration, "bias file loaded at start, written by calibrate"),
            ParamSpec(f"{name}.accel_stddev_mps2", DEFAULT_ACCEL_STDDEV_MPS2, "accel noise stddev for the covariance",
                      bounds=(0.0, 10.0)),
            ParamSpec(f"{name}.gyro_stddev_rads", DEFAULT_GYRO_STDDEV_RADS, "gyro noise stddev for the covariance",
                      bounds=(0.0, 1.0)),
            ParamSpec(f"{name}.simulated_point", default_point,
                      "model point the sensor sits at: its frame's parent link on /tf_static (<point>_link), "
                      "and what the simulated source measures", choices=MODEL_POINTS),
        ]
    )


@dataclass(frozen=True)
class ImuNodeSettings:
    simulated: bool
    sensors: tuple[SensorSettings, ...]
    poll_period_s: float
    shared_transfers: bool
    reopen_interval_s: float
    calibration_samples: int
    temperature_period_s: float
    diagnostics_period_s: float
    model_config_path: Path
    simulated_offsets: tuple[str, ...]
    simulated_seed: int
    simulated_bus_hz: float


def imu_node_settings(values: Mapping[str, object]) -> ImuNodeSettings:
    """Node values and every sensor's ``<name>.*`` values, validated; addresses must not collide."""
    node_values = {k: v for k, v in values.items() if k in IMU_NODE.specs}
    v = IMU_NODE.validated(node_values)
    sensors = []
    for index, name in enumerate(texts(v["sensors"])):
        specs = sensor_specs(str(name), index)
        s = specs.validated({k: x for k, x in values.items() if k in specs.specs})
        sensors.append(_sensor_settings(str(name), s, bool(v["publish_gyro"])))
    places = [(s.bus, s.address) for s in sensors]
    for i, place in enumerate(places):
        if place in places[:i]:
            raise ConfigError(f"sensor {sensors[i].name}: bus {place[0]} address 0x{place[1]:02x} is already in use")
    poll_period_s = 1.0 / number(v["poll_rate_hz"])
    for sensor in sensors:
        _check_fifo_outlasts_polls(sensor, poll_period_s)
    return ImuNodeSettings(
        simulated=v["source"] == "simulated",
        sensors=tuple(sensors),
        poll_period_s=poll_period_s,
        shared_transfers=bool(v["shared_transfers"]),
        reopen_interval_s=number(v["reopen_interval_s"]),
        calibration_samples=integer(v["calibration_samples"]),
        temperature_period_s=number(v["temperature_period_s"]),
        diagnostics_period_s=number(v["diagnostics_period_s"]),
        model_config_path=model_config_path(str(v["model_config"])),
        simulated_offsets=texts(v["simulated_offsets"]),
        simulated_seed=integer(v["simulated_seed"]),
        simulated_bus_hz=number(v["simulated_bus_hz"]),
    )


def _check_fifo_outlasts_polls(sensor: SensorSettings, poll_period_s: float) -> None:
    """A sensor's FIFO must hold two poll periods: a poll a period late then loses nothing.

    Otherwise the node runs and publishes nothing but lost samples (gyro in the FIFO halves its
    span: 85 ms at 1 kHz, which 10 Hz polls overran at every poll).
    """
    span_s = sensor.chip.fifo_span_s
    if poll_period_s > span_s / 2.0:
        contents = "accel and gyro" if sensor.chip.fifo_gyro else "accel"
        raise ConfigError(
            f"sensor {sensor.name}: its FIFO ({contents} at {1.0 / sensor.chip.sample_period_s:g} Hz) holds "
            f"{span_s * 1e3:.0f} ms, but poll_rate_hz {1.0 / poll_period_s:g} polls every "
            f"{poll_period_s * 1e3:.0f} ms: poll at {2.0 / span_s:.1f} Hz or more (or a lower sample_rate_hz)")


def _sensor_settings(name: str, s: Mapping[str, Value], gyro: bool) -> SensorSettings:
    def get(key: str) -> Value:
        return s[f"{name}.{key}"]

    try:
        chip = Mpu6050Config(
            accel_range_g=integer(get("accel_range_g")), gyro_range_dps=integer(get("gyro_range_dps")),
            dlpf_cfg=integer(get("dlpf_cfg")), sample_rate_hz=number(get("sample_rate_hz")), fifo=True, fifo_gyro=gyro,
        )
    except ConfigError as exc:
        raise ConfigError(f"sensor {name}: {exc}") from None
    return SensorSettings(
        name=name, bus=integer(get("bus")), address=integer(get("address")), frame_id=str(get("frame_id")), chip=chip,
        mounting=Mounting.parse(str(get("mounting"))),
        calibration_file=Path(str(get("calibration_file"))).expanduser(),
        accel_stddev_mps2=number(get("accel_stddev_mps2")), gyro_stddev_rads=number(get("gyro_stddev_rads")),
        simulated_point=str(get("simulated_point")),
    )


def _flattened(parameters: Mapping[str, object], prefix: str = "") -> dict[str, object]:
    """A params file's nested mapping as ROS names it: ``gripper: {bus: 1}`` is ``gripper.bus``."""
    flat: dict[str, object] = {}
    for key, value in parameters.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(_flattened(value, name + "."))
        else:
            flat[name] = tuple(value) if isinstance(value, list) else value
    return flat


#: The node name a params file may key imu_node's parameters by, beside ``/**`` (any node, as
#: the shipped files do, so that they apply in a namespace too) and ``/<namespace>/imu_node``.
IMU_NODE_NAME = "imu_node"


def _node_parameters(data: object, node: str) -> Mapping[str, object]:
    """The ``ros__parameters`` a params file gives ``node``: under ``/**``, ``node`` or ``/.../node``."""
    if isinstance(data, dict):
        for key, entry in data.items():
            if key == "/**" or str(key) == node or str(key).endswith(f"/{node}"):
                parameters = entry["ros__parameters"] if isinstance(entry, dict) else None
                if isinstance(parameters, dict):
                    return parameters
    raise KeyError(node)


def imu_node_settings_from_file(path: str | Path) -> ImuNodeSettings:
    """imu_node's settings from a ROS 2 params file, as the node would declare them (its defaults filled in)."""
    def build(data: object) -> ImuNodeSettings:
        try:
            parameters = _node_parameters(data, IMU_NODE_NAME)
        except KeyError:
            raise ConfigError(f"expected /**: (or {IMU_NODE_NAME}:) ros__parameters: ...") from None
        return imu_node_settings(_flattened(parameters))

    return load_yaml(path, "imu_node params file", build)
