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

"""A synthetic landing bag: what the rig would record if the lab model were slightly wrong.

The "true" robot is the lab model with perturbed stiffness and damping; it lands on the
reference profile (MODEL.md §6, after some extra hover in which the sensors' bias can be
estimated), commanded at ``command_rate_hz`` and held between commands as live.  Its
specific force at each measured point is turned into that sensor's frame (its mounting)
and through the MPU6050 sensor model (noise, bias, sensitivity error, DLPF, quantisation,
saturation) at ``imu_rate_hz``, stamped ``time_offset_s`` late.  Everything is drawn from
``seed`` and written with fixed stamps, so the same recipe gives the same bytes.
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hvtir_vibration import conversions, qos, topics
from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.errors import HvtirError
from hvtir_vibration.messages import IMU, JOINT_STATE, TF_MESSAGE, rosbags_types, typestore
from hvtir_vibration.model import CommandTrack, LandingProfile, VibrationModel, load_config
from hvtir_vibration.model.offsets import ModelOffset, apply_offsets
from hvtir_vibration.mounting import Mounting
from hvtir_vibration.mpu6050.sensor_model import (
    ChipSettings,
    SensorModel,
    simulate_readings,
)
from hvtir_vibration.replay.bagio import BagWriter

#: Key in the bag's metadata custom_data under which the recipe is stored (as JSON).
RECIPE_KEY = "hvtir_vibration.synthetic_recipe"


@dataclass(frozen=True)
class SyntheticSensor:
    """One measured sensor: where it sits, how it is mounted, and its error on the vertical axis."""

    sensor: str  # measured sensor name (topics.MEASURED_SENSORS)
    point: str  # model point it measures
    up: str  # sensor axis pointing up, e.g. "-x"
    vertical_gain_error: float  # sensitivity error of that axis: 0.10 reads 10 % high


@dataclass(frozen=True)
class SampleBagRecipe:
    """How the synthetic bag is made; every number that shapes it is here (SI units)."""

    seed: int = 20240607
    extra_hover_s: float = 1.0  # s of hover before the reference profile (bias estimation)
    landing_hold_s: float = 0.5
    landing_ramp_s: float = 2.0
    landing_stopped_s: float = 1.5
    command_rate_hz: float = 100.0
    imu_rate_hz: float = 1000.0
    time_offset_s: float = 0.003  # s, the measurement lags the truth by this much
    start_ns: int = 1_700_000_000 * conversions.NS_PER_S  # stamp of the first command
    #: (dotted config key, factor) applied to the lab config to make the "true" robot.
    perturbation: tuple[tuple[str, float], ...] = (
        ("contact.stiffness", 0.8),
        ("robot.gripper_arm.damping", 1.3),
        ("line.segment_damping", 1.5),
    )
    sensors: tuple[SyntheticSensor, ...] = (
        SyntheticSensor("gripper", "gripper_e", "+z", 0.10),
        SyntheticSensor("line_e", "line_e", "-x", 0.0),
        SyntheticSensor("line_f", "line_f", "+y", 0.0),
    )
    dlpf_cfg: int = 3  # MPU6050 DLPF_CFG of every sensor (44 Hz)
    accel_range_g: int = 2

    def __post_init__(self) -> None:
        if self.seed < 0:
            raise HvtirError(f"sample bag: the seed must be >= 0, got {self.seed}")
        if not (self.extra_hover_s >= 0 and math.isfinite(self.extra_hover_s)):
            raise HvtirError(f"sample bag: the extra hover must be finite and >= 0 s, got {self.extra_hover_s!r}")
        self.profile(1.0)  # the landing's times, checked as a landing profile's

    @property
    def duration_s(self) -> float:
        return self.extra_hover_s + self.landing_hold_s + self.landing_ramp_s + self.landing_stopped_s

    def profile(self, hover_speed_rads: float) -> LandingProfile:
        return LandingProfile(hover_speed_rads, self.extra_hover_s + self.landing_hold_s,
                              self.landing_ramp_s, self.landing_stopped_s)

    def to_json(self) -> str:
        return json.dumps(dataclasses.asdict(self), sort_keys=True)


@dataclass(frozen=True)
class SyntheticRecording:
    """What went into the bag, for tests: the truth and each sensor's SI readings."""

    command_time_s: FloatArray  # (C,) s since the first command
    command_speeds_rads: FloatArray  # (C, 4)
    truth_time_s: FloatArray  # (K,) s, truth sample times (before the time offset)
    truth_specific_force: dict[str, FloatArray]  # point -> (K,) vertical specific force, m/s²
    readings_mps2: dict[str, FloatArray]  # sensor -> (K, 3) accelerometer readings, sensor frame


def synthesise(recipe: SampleBagRecipe, config_path: Path) -> SyntheticRecording:
    offsets = [ModelOffset(tuple(key.split(".")), scale=True, amount=factor) for key, factor in recipe.perturbation]
    truth_config = apply_offsets(load_config(config_path), offsets)
    profile = recipe.profile(truth_config.rotors.hover_speed)
    command_count = round(recipe.duration_s * recipe.command_rate_hz) + 1
    command_time = np.arange(command_count) / recipe.command_rate_hz
    command_speeds = profile.speeds_at(command_time)
    track = CommandTrack(command_time, command_speeds, interpolation="hold")
    dt = 1.0 / recipe.imu_rate_hz
    model = VibrationModel(truth_config, dt=dt, initial_speeds_rads=command_speeds[0],
                           phase_clock_s=recipe.start_ns / conversions.NS_PER_S)  # the rotor phases' clock, as live
    samples = model.advance_to(recipe.duration_s, track)
    truth = {s.point: samples.specific_force(s.point) for s in recipe.sensors}
    readings = {}
    for index, sensor in enumerate(recipe.sensors):
        rng = np.random.default_rng([recipe.seed, index])
        mounting = Mounting.up_axis(sensor.up)
        up = np.abs(mounting.up_in_sensor)
        chip = dataclasses.replace(SensorModel.typical(rng), accel_scale_error=up * sensor.vertical_gain_error)
        world = np.zeros((len(samples), 3))
        world[:, 2] = truth[sensor.point]
        readings[sensor.sensor] = simulate_readings(
            mounting.to_sensor(world), np.zeros((len(samples), 3)), rng, model=chip,
            settings=ChipSettings(accel_range_g=recipe.accel_range_g, dlpf_cfg=recipe.dlpf_cfg),
            sample_rate_hz=recipe.imu_rate_hz,
        ).accel_mps2
    return SyntheticRecording(command_time, command_speeds, samples.time_s, truth, readings)


def write_sample_bag(path: Path, recipe: SampleBagRecipe, config_path: Path) -> SyntheticRecording:
    """Synthesise and write the bag (an mcap rosbag2 directory, zstd chunks) at ``path``."""
    recording = synthesise(recipe, config_path)
    types, store = rosbags_types(), typestore()
    stamped: list[tuple[int, int, str, bytes]] = []
    for t, speeds in zip(recording.command_time_s, recording.command_speeds_rads):
        ns = recipe.start_ns + conversions.seconds_to_ns(t)
        command = conversions.joint_state(types, ns, topics.ROTOR_JOINTS, speeds)
        stamped.append((ns, 0, topics.ROTOR_COMMAND, bytes(store.serialize_cdr(command, JOINT_STATE))))
    offset_ns = recipe.start_ns + conversions.seconds_to_ns(recipe.time_offset_s)
    truth_ns = np.rint(recording.truth_time_s * conversions.NS_PER_S).astype(np.int64) + offset_ns
    for order, sensor in enumerate(recipe.sensors, 1):
        topic, frame = topics.measured_imu(sensor.sensor), topics.imu_frame(sensor.sensor)
        for ns, accel in zip(truth_ns.tolist(), recording.readings_mps2[sensor.sensor]):
            reading = conversions.imu(types, ns, frame, accel)
            stamped.append((ns, order, topic, bytes(store.serialize_cdr(reading, IMU))))
    # the mountings, latched before the data as imu_node publishes them: replay reads them from here
    mounts = [conversions.SensorMount(topics.mount_link(s.point), topics.imu_frame(s.sensor), Mounting.up_axis(s.up))
              for s in recipe.sensors]
    tf_static = store.serialize_cdr(conversions.static_transforms(types, recipe.start_ns, mounts), TF_MESSAGE)
    stamped.append((recipe.start_ns, -1, topics.TF_STATIC, bytes(tf_static)))
    stamped.sort(key=lambda item: item[:2])
    custom = {RECIPE_KEY: recipe.to_json(), "hvtir_vibration.synthetic": "true"}
    with BagWriter(path, compress=True, custom_data=custom) as bag:
        bag.add_topic(topics.TF_STATIC, TF_MESSAGE, qos.LATCHED)
        bag.add_topic(topics.ROTOR_COMMAND, JOINT_STATE, qos.COMMAND)
        for sensor in recipe.sensors:
            bag.add_topic(topics.measured_imu(sensor.sensor), IMU, qos.SENSOR)
        for ns, _, topic, raw in stamped:
            bag.write_raw(topic, ns, raw)
    return recording
