"""Every node's parameters (name, type, default, range, meaning) and the settings they make.

The rclpy layer declares exactly these (``nodes/params.py``); the README's parameter
tables and ``config/params/*.yaml`` list the same names.  Each ``*_settings`` function
turns validated values into the frozen settings the node logic takes.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from hvtir_vibration.compare import GRAVITY_MPS2
from hvtir_vibration.errors import ConfigError
from hvtir_vibration.live.pairing import PairSettings
from hvtir_vibration.live.params import ParamSpec, ParamSpecs, Value, distinct, same_length
from hvtir_vibration.live.rotor_profile import ProfileClock
from hvtir_vibration.mounting import Mounting
from hvtir_vibration.paths import shipped_config
from hvtir_vibration.topics import DEFAULT_PAIRS, imu_frame

#: The model's virtual IMU sites (``Structure.accelerations``).
MODEL_POINTS: tuple[str, ...] = ("gripper_e", "gripper_f", "line_e", "line_f", "body")
LAB_CONFIG = "hvtir_lab.yaml"


def _mounting_reason(value: Value) -> str | None:
    for item in value if isinstance(value, tuple) else (value,):
        try:
            Mounting.parse(str(item))
        except ConfigError as exc:
            return str(exc)
    return None


def _window_reason(value: Value) -> str | None:
    if not (isinstance(value, tuple) and len(value) == 2 and value[0] < value[1]):
        return f"must be two times [t0, t1] with t0 < t1 (s), got {list(value) if isinstance(value, tuple) else value!r}"
    return None


def _frame_of_point(point: str) -> str:
    """The frame of the real sensor a point is compared with, so both share one frame_id."""
    sensors = {p: s for s, p in DEFAULT_PAIRS.items()}
    return imu_frame(sensors.get(point, point))


def model_config_path(value: str) -> Path:
    """The model config file: the parameter's path, or the shipped lab config when empty."""
    return Path(value) if value else shipped_config(LAB_CONFIG)


_MODEL_CONFIG = ParamSpec("model_config", "", "model config YAML; empty: the shipped config/hvtir_lab.yaml")

# -- model_node ----------------------------------------------------------------------------
MODEL_NODE = ParamSpecs(
    [
        _MODEL_CONFIG,
        ParamSpec("dt_s", 0.001, "model grid step (s); every grid sample is published", bounds=(1e-4, 0.01)),
        ParamSpec("tick_rate_hz", 200.0, "timer rate (Hz) at which the model catches up with the clock",
                  bounds=(1.0, 1000.0)),
        ParamSpec("dlpf_cfg", 3, "MPU6050 DLPF_CFG applied to the virtual IMUs (-1: unfiltered)", bounds=(-1, 6)),
        ParamSpec("imu_points", MODEL_POINTS, "model points published as virtual IMUs",
                  choices=MODEL_POINTS, check=distinct),
        ParamSpec("imu_frames", tuple(_frame_of_point(p) for p in MODEL_POINTS),
                  "frame_id of each virtual IMU (that of the real sensor it is compared with)"),
        ParamSpec("imu_mountings", ("+z",) * len(MODEL_POINTS),
                  "sensor axis pointing up for each virtual IMU (+x..-z), as the real sensor is mounted",
                  check=_mounting_reason),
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
    dlpf = int(v["dlpf_cfg"])
    return ModelNodeSettings(
        config_path=model_config_path(str(v["model_config"])),
        dt_s=float(v["dt_s"]),
        tick_period_s=1.0 / float(v["tick_rate_hz"]),
        dlpf_cfg=None if dlpf < 0 else dlpf,
        imus=tuple(
            VirtualImu(p, f, Mounting.parse(m))
            for p, f, m in zip(v["imu_points"], v["imu_frames"], v["imu_mountings"])  # type: ignore[arg-type]
        ),
        publish_wrench=bool(v["publish_wrench"]),
        command_timeout_s=float(v["command_timeout_s"]),
        max_catch_up_s=float(v["max_catch_up_s"]),
        diagnostics_period_s=float(v["diagnostics_period_s"]),
    )


# -- comparator_node -----------------------------------------------------------------------
def parse_pair(text: str) -> tuple[str, str]:
    """``sensor:point`` -> (measured sensor, model point)."""
    sensor, sep, point = str(text).partition(":")
    if not sep or not sensor or point not in MODEL_POINTS:
        raise ConfigError(f"a pair must be 'sensor:point' with point one of {list(MODEL_POINTS)}, got {text!r}")
    return sensor, point


def _pairs_reason(value: Value) -> str | None:
    try:
        sensors = [parse_pair(str(p))[0] for p in value]  # type: ignore[union-attr]
    except ConfigError as exc:
        return str(exc)
    return distinct(tuple(sensors))


COMPARATOR_NODE = ParamSpecs(
    [
        ParamSpec("pairs", tuple(f"{s}:{p}" for s, p in DEFAULT_PAIRS.items()),
                  "compared pairs as 'measured sensor:model point'", check=_pairs_reason),
        ParamSpec("mountings", ("+z",) * len(DEFAULT_PAIRS),
                  "sensor axis pointing up, per pair (applies to measured and predicted alike)",
                  check=_mounting_reason),
        ParamSpec("sliding_window_s", 10.0, "length of the sliding metrics window (s)", bounds=(0.1, 600.0)),
        ParamSpec("landing_window_s", (0.0, 30.0),
                  "landing window [t0, t1] in s after the pair's first measured sample", check=_window_reason),
        ParamSpec("remove_still_bias", False, "subtract the mean measured vibration over still_interval_s"),
        ParamSpec("still_interval_s", (0.0, 0.5),
                  "interval [t0, t1] (s after the first measured sample) in which the robot is still",
                  check=_window_reason),
        ParamSpec("lag_s", 0.0, "measurement lag behind the prediction compensated when pairing (s)",
                  bounds=(-0.5, 0.5)),
        ParamSpec("max_wait_s", 0.5, "measured samples the prediction leaves uncovered this long are dropped (s)",
                  bounds=(0.01, 10.0)),
        ParamSpec("max_rate_hz", 1200.0, "highest measured rate to expect, jitter included (Hz)",
                  bounds=(1.0, 10000.0)),
        ParamSpec("gravity_mps2", GRAVITY_MPS2, "g subtracted from both vertical specific forces (m/s²)",
                  bounds=(9.7, 9.9)),
        ParamSpec("input_timeout_s", 1.0, "an input silent for this long is reported stale (s)",
                  bounds=(0.05, 60.0), read_only=False),
        ParamSpec("report_period_s", 1.0, "period of metrics and /diagnostics (s)", bounds=(0.1, 60.0)),
    ],
    [same_length("pairs", "mountings")],
)


@dataclass(frozen=True)
class ComparedPair:
    sensor: str
    point: str
    mounting: Mounting

    @property
    def name(self) -> str:
        return self.sensor


@dataclass(frozen=True)
class ComparatorNodeSettings:
    pairs: tuple[ComparedPair, ...]
    pair: PairSettings
    gravity_mps2: float
    input_timeout_s: float
    report_period_s: float


def comparator_node_settings(values: Mapping[str, Value]) -> ComparatorNodeSettings:
    v = COMPARATOR_NODE.validated(values)
    pairs = tuple(
        ComparedPair(*parse_pair(p), Mounting.parse(m))
        for p, m in zip(v["pairs"], v["mountings"])  # type: ignore[arg-type]
    )
    window = tuple(float(x) for x in v["landing_window_s"])  # type: ignore[union-attr]
    still = tuple(float(x) for x in v["still_interval_s"])  # type: ignore[union-attr]
    return ComparatorNodeSettings(
        pairs=pairs,
        pair=PairSettings(
            sliding_window_s=float(v["sliding_window_s"]),
            landing_window_s=(window[0], window[1]),
            max_rate_hz=float(v["max_rate_hz"]),
            lag_s=float(v["lag_s"]),
            max_wait_s=float(v["max_wait_s"]),
            still_interval_s=(still[0], still[1]) if v["remove_still_bias"] else None,
        ),
        gravity_mps2=float(v["gravity_mps2"]),
        input_timeout_s=float(v["input_timeout_s"]),
        report_period_s=float(v["report_period_s"]),
    )


# -- rotor_profile -------------------------------------------------------------------------
ROTOR_PROFILE_NODE = ParamSpecs(
    [
        ParamSpec("profile", "landing", "'landing' (MODEL.md §6) or a CSV file time_s,rotor_a..rotor_d (s, rad/s)"),
        _MODEL_CONFIG,
        ParamSpec("rate_hz", 100.0, "command publish rate (Hz)", bounds=(1.0, 1000.0)),
        ParamSpec("start_delay_s", 2.0, "hover this long before the profile starts (s)", bounds=(0.0, 3600.0)),
        ParamSpec("loop", False, "restart the profile at its end instead of holding the last command"),
        ParamSpec("hold_s", 0.5, "landing profile: hover time before the ramp (s)", bounds=(0.0, 600.0)),
        ParamSpec("ramp_s", 2.0, "landing profile: lift ramp-down time (s)", bounds=(0.01, 600.0)),
        ParamSpec("stopped_s", 1.5, "landing profile: time with rotors stopped (s)", bounds=(0.0, 600.0)),
    ]
)


@dataclass(frozen=True)
class RotorProfileSettings:
    profile: str
    config_path: Path
    period_s: float
    clock: ProfileClock
    hold_s: float
    ramp_s: float
    stopped_s: float


def rotor_profile_settings(values: Mapping[str, Value]) -> RotorProfileSettings:
    v = ROTOR_PROFILE_NODE.validated(values)
    return RotorProfileSettings(
        profile=str(v["profile"]),
        config_path=model_config_path(str(v["model_config"])),
        period_s=1.0 / float(v["rate_hz"]),
        clock=ProfileClock(float(v["start_delay_s"]), bool(v["loop"])),
        hold_s=float(v["hold_s"]),
        ramp_s=float(v["ramp_s"]),
        stopped_s=float(v["stopped_s"]),
    )
