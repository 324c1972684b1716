"""Every node's parameters (name, type, default, range, meaning) and the settings they make.

The rclpy layer declares exactly these (``nodes/runtime.declare``); the README's parameter
tables and ``config/params/*.yaml`` list the same names.  Each ``*_settings`` function
turns validated values into the frozen settings the node logic takes.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

from hvtir_vibration.compare import GRAVITY_MPS2
from hvtir_vibration.errors import ConfigError
from hvtir_vibration.live.imu_poller import SensorSettings
from hvtir_vibration.live.observer_stepper import ObservedInput
from hvtir_vibration.live.pairing import PairSettings
from hvtir_vibration.live.params import ParamSpec, ParamSpecs, Value, distinct, distinct_name_tokens, same_length
from hvtir_vibration.live.rotor_profile import ProfileClock
from hvtir_vibration.mounting import Mounting
from hvtir_vibration.mpu6050 import Mpu6050Config
from hvtir_vibration.observe.system import ObserverNoise
from hvtir_vibration.paths import shipped_config
from hvtir_vibration.topics import DEFAULT_PAIRS, imu_frame
from hvtir_vibration.yamlfile import load_yaml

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
        shown = list(value) if isinstance(value, tuple) else value
        return f"must be two times [t0, t1] with t0 < t1 (s), got {shown!r}"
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
    return distinct_name_tokens(tuple(sensors))


COMPARATOR_NODE = ParamSpecs(
    [
        ParamSpec("pairs", tuple(f"{s}:{p}" for s, p in DEFAULT_PAIRS.items()),
                  "compared pairs as 'measured sensor:model point'", check=_pairs_reason),
        ParamSpec("mountings", ("+z",) * len(DEFAULT_PAIRS),
                  "sensor axis pointing up, per pair (applies to measured and predicted alike)",
                  check=_mounting_reason),
        ParamSpec("sliding_window_s", 10.0, "length of the sliding metrics window (s)", bounds=(0.1, 600.0)),
        ParamSpec("noise_stddev_mps2", 0.033,
                  "sensor noise (1 sigma, m/s²; the MPU6050's 400 µg/√Hz over DLPF 3): a window whose predicted "
                  "vibration has an IQR below the noise's is 'below noise' and gets no ratios", bounds=(0.0, 10.0)),
        ParamSpec("history_s", 60.0, "s of both streams kept for a landing's summary (the longest landing)",
                  bounds=(1.0, 3600.0)),
        ParamSpec("max_lag_s", 0.02, "landing summary: search the best lag within ± this (s; 0: as stamped), "
                  "as replay's max_lag", bounds=(0.0, 1.0)),
        ParamSpec("lowpass_hz", 0.0, "landing summary: low-pass both signals (Hz; 0: none), as replay's lowpass",
                  bounds=(0.0, 1000.0)),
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
    still = tuple(float(x) for x in v["still_interval_s"])  # type: ignore[union-attr]
    return ComparatorNodeSettings(
        pairs=pairs,
        pair=PairSettings(
            sliding_window_s=float(v["sliding_window_s"]),
            max_rate_hz=float(v["max_rate_hz"]),
            lag_s=float(v["lag_s"]),
            max_wait_s=float(v["max_wait_s"]),
            history_s=float(v["history_s"]),
            still_interval_s=(still[0], still[1]) if v["remove_still_bias"] else None,
            noise_stddev_mps2=float(v["noise_stddev_mps2"]),
            max_lag_s=float(v["max_lag_s"]) or None,  # type: ignore[arg-type]
            lowpass_hz=float(v["lowpass_hz"]) or None,  # type: ignore[arg-type]
        ),
        gravity_mps2=float(v["gravity_mps2"]),
        input_timeout_s=float(v["input_timeout_s"]),
        report_period_s=float(v["report_period_s"]),
    )


# -- observer_node -------------------------------------------------------------------------
_NOISE = ObserverNoise()
OBSERVER_NODE = ParamSpecs(
    [
        _MODEL_CONFIG,
        ParamSpec("dlpf_cfg", 3, "MPU6050 DLPF_CFG of the sensors, as the observer models their filter (-1: none)",
                  bounds=(-1, 6)),
        ParamSpec("sensors", tuple(f"{s}:{p}" for s, p in DEFAULT_PAIRS.items()),
                  "fused sensors as 'measured sensor:model point'", check=_pairs_reason),
        ParamSpec("mountings", ("+z",) * len(DEFAULT_PAIRS), "sensor axis pointing up, per sensor",
                  check=_mounting_reason),
        ParamSpec("tick_rate_hz", 25.0, "rate (Hz) at which the observer catches up", bounds=(1.0, 1000.0)),
        ParamSpec("lag_s", 0.05, "the observer runs this far behind ROS time, so that a FIFO burst stamped "
                  "inside it is still fused in stamp order (s)", bounds=(0.0, 1.0)),
        ParamSpec("max_gap_s", 0.0015, "a grid time with no sample this close on both sides is a missing sample (s)",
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
        ParamSpec("command_timeout_s", 0.5, "rotor commands older than this are stale (s)", bounds=(0.01, 60.0)),
        ParamSpec("max_catch_up_s", 1.0, "a clock leap longer than this restarts the observer (s)",
                  bounds=(0.01, 60.0)),
        ParamSpec("diagnostics_period_s", 1.0, "period of /diagnostics (s)", bounds=(0.1, 60.0)),
    ],
    [same_length("sensors", "mountings")],
)


@dataclass(frozen=True)
class ObserverNodeSettings:
    config_path: Path
    dlpf_cfg: int | None
    inputs: tuple[ObservedInput, ...]
    tick_period_s: float
    lag_s: float
    max_gap_s: float
    nis_window_s: float
    noise: ObserverNoise
    command_timeout_s: float
    max_catch_up_s: float
    diagnostics_period_s: float


def observer_node_settings(values: Mapping[str, Value]) -> ObserverNodeSettings:
    v = OBSERVER_NODE.validated(values)
    dlpf = int(v["dlpf_cfg"])
    return ObserverNodeSettings(
        config_path=model_config_path(str(v["model_config"])),
        dlpf_cfg=None if dlpf < 0 else dlpf,
        inputs=tuple(ObservedInput(*parse_pair(p), Mounting.parse(m))
                     for p, m in zip(v["sensors"], v["mountings"])),  # type: ignore[arg-type]
        tick_period_s=1.0 / float(v["tick_rate_hz"]),
        lag_s=float(v["lag_s"]),
        max_gap_s=float(v["max_gap_s"]),
        nis_window_s=float(v["nis_window_s"]),
        noise=ObserverNoise(
            accel_noise_density_g_rthz=float(v["accel_noise_density_g_rthz"]),
            contact_force_n=float(v["contact_force_n"]), line_force_n=float(v["line_force_n"]),
            force_correlation_s=float(v["force_correlation_s"]),
        ),
        command_timeout_s=float(v["command_timeout_s"]),
        max_catch_up_s=float(v["max_catch_up_s"]),
        diagnostics_period_s=float(v["diagnostics_period_s"]),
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


# -- imu_node ------------------------------------------------------------------------------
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
        ParamSpec("publish_gyro", False, "put the gyro in the FIFO and publish angular velocity"),
        ParamSpec("reopen_interval_s", 1.0, "retry period for a sensor that failed (s)", bounds=(0.1, 60.0)),
        ParamSpec("calibration_samples", 500, "still samples averaged by the calibrate service",
                  bounds=(10, 100000)),
        ParamSpec("temperature_period_s", 1.0, "period of the temperature topic (s)", bounds=(0.1, 60.0)),
        ParamSpec("diagnostics_period_s", 1.0, "period of /diagnostics (s)", bounds=(0.1, 60.0)),
        _MODEL_CONFIG,
        ParamSpec("simulated_offsets", ("rotors.unbalance_amplitude*=1.2",),
                  "simulated source: offsets 'key*=factor' / 'key+=delta' of the measured model"),
        ParamSpec("simulated_seed", 1, "simulated source: seed of the chips' errors and noise", bounds=(0, 2**31 - 1)),
    ]
)


def _range_reason(allowed: tuple[int, ...]) -> Callable[[Value], str | None]:
    def check(value: Value) -> str | None:
        return None if value in allowed else f"must be one of {list(allowed)}, got {value!r}"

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
            ParamSpec(f"{name}.frame_id", imu_frame(name), "frame_id of its messages"),
            ParamSpec(f"{name}.accel_range_g", 2, "accelerometer full scale (g)", check=_range_reason((2, 4, 8, 16))),
            ParamSpec(f"{name}.gyro_range_dps", 250, "gyroscope full scale (°/s)",
                      check=_range_reason((250, 500, 1000, 2000))),
            ParamSpec(f"{name}.dlpf_cfg", 3, "DLPF_CFG (0: 260 Hz .. 6: 5 Hz)", bounds=(0, 6)),
            ParamSpec(f"{name}.sample_rate_hz", 1000.0, "output rate (Hz) = 1 kHz / (1 + SMPLRT_DIV)",
                      bounds=(3.92, 1000.0)),
            ParamSpec(f"{name}.mounting", "+z", "sensor axis pointing up (+x..-z)", check=_mounting_reason),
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
    reopen_interval_s: float
    calibration_samples: int
    temperature_period_s: float
    diagnostics_period_s: float
    model_config_path: Path
    simulated_offsets: tuple[str, ...]
    simulated_seed: int


def imu_node_settings(values: Mapping[str, Value]) -> ImuNodeSettings:
    """Node values and every sensor's ``<name>.*`` values, validated; addresses must not collide."""
    node_values = {k: v for k, v in values.items() if k in IMU_NODE.specs}
    v = IMU_NODE.validated(node_values)
    sensors = []
    for index, name in enumerate(v["sensors"]):  # type: ignore[arg-type]
        specs = sensor_specs(str(name), index)
        s = specs.validated({k: x for k, x in values.items() if k in specs.specs})
        sensors.append(_sensor_settings(str(name), s, bool(v["publish_gyro"])))
    places = [(s.bus, s.address) for s in sensors]
    for i, place in enumerate(places):
        if place in places[:i]:
            raise ConfigError(f"sensor {sensors[i].name}: bus {place[0]} address 0x{place[1]:02x} is already in use")
    return ImuNodeSettings(
        simulated=v["source"] == "simulated",
        sensors=tuple(sensors),
        poll_period_s=1.0 / float(v["poll_rate_hz"]),
        reopen_interval_s=float(v["reopen_interval_s"]),
        calibration_samples=int(v["calibration_samples"]),
        temperature_period_s=float(v["temperature_period_s"]),
        diagnostics_period_s=float(v["diagnostics_period_s"]),
        model_config_path=model_config_path(str(v["model_config"])),
        simulated_offsets=tuple(str(o) for o in v["simulated_offsets"]),  # type: ignore[union-attr]
        simulated_seed=int(v["simulated_seed"]),
    )


def _sensor_settings(name: str, s: Mapping[str, Value], gyro: bool) -> SensorSettings:
    def get(key: str) -> Value:
        return s[f"{name}.{key}"]

    try:
        chip = Mpu6050Config(
            accel_range_g=int(get("accel_range_g")), gyro_range_dps=int(get("gyro_range_dps")),
            dlpf_cfg=int(get("dlpf_cfg")), sample_rate_hz=float(get("sample_rate_hz")), fifo=True, fifo_gyro=gyro,
        )
    except ConfigError as exc:
        raise ConfigError(f"sensor {name}: {exc}") from None
    return SensorSettings(
        name=name, bus=int(get("bus")), address=int(get("address")), frame_id=str(get("frame_id")), chip=chip,
        mounting=Mounting.parse(str(get("mounting"))),
        calibration_file=Path(str(get("calibration_file"))).expanduser(),
        accel_stddev_mps2=float(get("accel_stddev_mps2")), gyro_stddev_rads=float(get("gyro_stddev_rads")),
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


#: The node name a params file keys imu_node's parameters by.
IMU_NODE_NAME = "imu_node"


def imu_node_settings_from_file(path: str | Path) -> ImuNodeSettings:
    """imu_node's settings from a ROS 2 params file, as the node would declare them (its defaults filled in)."""
    def build(data: object) -> ImuNodeSettings:
        try:
            parameters = data[IMU_NODE_NAME]["ros__parameters"]  # type: ignore[index]
        except (KeyError, TypeError):
            raise ConfigError(f"expected {IMU_NODE_NAME}: ros__parameters: ...") from None
        return imu_node_settings(_flattened(parameters))

    return load_yaml(path, "imu_node params file", build)
