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

"""comparator_node's parameters and the settings they make."""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from hvtir_vibration.compare import GRAVITY_MPS2
from hvtir_vibration.live.pairing import PairSettings
from hvtir_vibration.live.params import ParamSpec, ParamSpecs, Value, elements, number, same_length, texts
from hvtir_vibration.live.specs.common import (
    MODEL_CONFIG, TAKE_BATCHES, MountedSensor, model_config_path, mounted_sensors, mounting_reason, pairs_reason,
    window_reason,
)
from hvtir_vibration.live.specs.imu_node import DEFAULT_ACCEL_STDDEV_MPS2
from hvtir_vibration.qos import SENSOR
from hvtir_vibration.topics import DEFAULT_PAIRS


def _drain_reason(values: Mapping[str, Value]) -> str | None:
    """Taking a message a sample (``take_batches`` false), a stream waits a drain per pair between its takes:
    at most half of the messages a DDS reader keeps, so that a late drain loses nothing.  A batch holds a
    publish's 5-20 samples, and the in-process hand-over keeps 1000."""
    if values["take_batches"]:
        return None
    pairs = len(elements(values["pairs"]))
    waited_s = number(values["drain_period_s"]) * pairs
    samples = waited_s * number(values["max_rate_hz"])
    if samples > SENSOR.depth / 2:
        return (f"drain_period_s {number(values['drain_period_s']):g} s with {pairs} pairs leaves each stream "
                f"{waited_s:g} s between its drains: {samples:.0f} messages at max_rate_hz with take_batches "
                f"false, past half of the {SENSOR.depth} a sensor-data reader keeps")
    return None


COMPARATOR_NODE = ParamSpecs(
    [
        MODEL_CONFIG,  # its rotors.max_speed: the commands past it are refused, as the model and replay refuse them
        ParamSpec("pairs", tuple(f"{s}:{p}" for s, p in DEFAULT_PAIRS.items()),
                  "compared pairs as 'measured sensor:model point'", check=pairs_reason),
        ParamSpec("mountings", ("+z",) * len(DEFAULT_PAIRS),
                  "sensor axis pointing up, per pair (applies to measured and predicted alike)",
                  check=mounting_reason),
        ParamSpec("sliding_window_s", 10.0, "length of the sliding metrics window (s)", bounds=(0.1, 600.0)),
        ParamSpec("noise_stddev_mps2", DEFAULT_ACCEL_STDDEV_MPS2,
                  "sensor noise (1 sigma, m/s²; the MPU6050's 400 µg/√Hz over DLPF 3): a window whose predicted "
                  "vibration has an IQR below the noise's is 'below noise' and gets no ratios", bounds=(0.0, 10.0)),
        ParamSpec("history_s", 60.0, "s of both streams kept for a landing's summary (the longest landing)",
                  bounds=(1.0, 3600.0)),
        ParamSpec("max_lag_s", 0.02, "landing summary: search the best lag within ± this (s; 0: as stamped), "
                  "as replay's max_lag", bounds=(0.0, 1.0)),
        ParamSpec("lowpass_hz", 0.0, "landing summary: low-pass both signals (Hz; 0: none), as replay's lowpass",
                  bounds=(0.0, 1000.0)),
        # on by default, as replay removes the hover's bias by default: off, a landing's summary
        # removed none and parted from replay's (RMSE +82 % with a 0.05 m/s² bias)
        ParamSpec("remove_still_bias", True, "subtract the mean measured vibration over still_interval_s "
                  "(the sliding window) and over the hover before a landing (its summary), as replay does"),
        ParamSpec("still_interval_s", (0.0, 0.5),
                  "interval [t0, t1] (s after the first measured sample) in which the robot is still",
                  check=window_reason),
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
        # a multiple of model_node's tick period, so that the drains share its executor wake-ups:
        # 15 ms for its 5 ms, 20 ms for a 10 ms tick (config/params/low_rate.yaml)
        ParamSpec("drain_period_s", 0.015, "one pair's streams are taken and paired this often (s), the pairs "
                  "in turn; a multiple of model_node's tick period shares its wake-ups", bounds=(0.005, 0.05)),
        TAKE_BATCHES,
    ],
    [same_length("pairs", "mountings"), _drain_reason],
)


@dataclass(frozen=True)
class ComparatorNodeSettings:
    config_path: Path
    pairs: tuple[MountedSensor, ...]
    pair: PairSettings
    gravity_mps2: float
    input_timeout_s: float
    report_period_s: float
    drain_period_s: float
    take_batches: bool


def comparator_node_settings(values: Mapping[str, Value]) -> ComparatorNodeSettings:
    v = COMPARATOR_NODE.validated(values)
    pairs = mounted_sensors(texts(v["pairs"]), texts(v["mountings"]))
    still = tuple(float(x) for x in elements(v["still_interval_s"]))
    return ComparatorNodeSettings(
        config_path=model_config_path(str(v["model_config"])),
        pairs=pairs,
        pair=PairSettings(
            sliding_window_s=number(v["sliding_window_s"]),
            max_rate_hz=number(v["max_rate_hz"]),
            lag_s=number(v["lag_s"]),
            max_wait_s=number(v["max_wait_s"]),
            history_s=number(v["history_s"]),
            still_interval_s=(still[0], still[1]) if v["remove_still_bias"] else None,
            noise_stddev_mps2=number(v["noise_stddev_mps2"]),
            max_lag_s=number(v["max_lag_s"]) or None,
            lowpass_hz=number(v["lowpass_hz"]) or None,
        ),
        gravity_mps2=number(v["gravity_mps2"]),
        input_timeout_s=number(v["input_timeout_s"]),
        report_period_s=number(v["report_period_s"]),
        drain_period_s=number(v["drain_period_s"]),
        take_batches=bool(v["take_batches"]),
    )
