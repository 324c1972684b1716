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

"""The options that say how a bag is replayed, shared by ``replay`` and ``identify``: topics, pairs, windows."""
from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING

from hvtir_vibration.paths import shipped_config

if TYPE_CHECKING:
    from hvtir_vibration.replay.settings import PairChanges, ReplaySettings

DEFAULT_CONFIG = "hvtir_lab.yaml"


def _assignment(text: str) -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not name or not value:
        raise argparse.ArgumentTypeError(f"expected SENSOR=VALUE, got {text!r}")
    return name, value


def _dlpf(text: str) -> int | None:
    if text.lower() == "none":
        return None
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 0..6 or none, got {text!r}") from None


def add_settings_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", type=Path, default=shipped_config(DEFAULT_CONFIG),
                        help="model config YAML (default: the shipped %(default)s)")
    parser.add_argument("--settings", type=Path, default=shipped_config("replay.yaml"),
                        help="replay settings YAML: topics, pairs, mountings, windows (default: %(default)s)")
    parser.add_argument("--command-topic", metavar="TOPIC", help="rotor command topic (sensor_msgs/JointState)")
    parser.add_argument("--namespace", metavar="NS",
                        help="the robot's ROS namespace (--ros-args -r __ns:=NS): relative topics resolve in it")
    parser.add_argument("--imu", type=_assignment, action="append", default=[], metavar="SENSOR=TOPIC",
                        help="Imu topic of a measured sensor (repeatable)")
    parser.add_argument("--pair", type=_assignment, action="append", default=[], metavar="SENSOR=POINT",
                        help="model point a sensor is compared with, e.g. gripper=gripper_f (repeatable)")
    parser.add_argument("--mount", type=_assignment, action="append", default=[], metavar="SENSOR=UP",
                        help="sensor axis pointing up, e.g. line_e=-x (repeatable)")
    parser.add_argument("--dt", type=float, metavar="S", help="model step, s")
    parser.add_argument("--dlpf", type=_dlpf, default=argparse.SUPPRESS, metavar="CFG",
                        help="DLPF_CFG applied to the model's virtual IMUs, 0..6 or none")
    parser.add_argument("--still", type=float, nargs=2, metavar=("T0", "T1"),
                        help="interval (s after the first command) in which the sensors' mean vibration is 0")
    parser.add_argument("--window", type=float, nargs=2, metavar=("T0", "T1"), help="compared window, s")
    parser.add_argument("--max-lag", type=float, metavar="S", help="search the best lag within +-S seconds")
    parser.add_argument("--lowpass", type=float, metavar="HZ", help="extra low-pass on both signals, Hz")


def replay_settings(args: argparse.Namespace) -> ReplaySettings:
    """The settings file with the options of :func:`add_settings_arguments` over it."""
    from hvtir_vibration.mounting import Mounting
    from hvtir_vibration.replay.settings import load_settings

    settings = load_settings(args.settings)
    changes = {
        "command_topic": args.command_topic,
        "namespace": args.namespace,
        "dt_s": args.dt,
        "still_interval_s": tuple(args.still) if args.still else None,
        "window_s": tuple(args.window) if args.window else None,
        "max_lag_s": args.max_lag,
        "lowpass_hz": args.lowpass,
    }
    settings = dataclasses.replace(settings, **{k: v for k, v in changes.items() if v is not None})
    if hasattr(args, "dlpf"):
        settings = dataclasses.replace(settings, dlpf_cfg=args.dlpf)
    # a sensor's changes at once: a new sensor (--imu) is checked with the point --pair gives it
    pair_changes: dict[str, PairChanges] = {}
    for sensor, topic in args.imu:
        pair_changes.setdefault(sensor, {})["topic"] = topic
    for sensor, point in args.pair:
        pair_changes.setdefault(sensor, {})["point"] = point
    for sensor, up in args.mount:
        pair_changes.setdefault(sensor, {})["mounting"] = Mounting.up_axis(up)
    for sensor, given in pair_changes.items():
        settings = settings.with_pair(sensor, **given)
    return settings
