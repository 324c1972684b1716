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

"""What ``bringup`` starts: which nodes, with which params file and overrides (ROS-free).

``ros2 run hvtir_vibration bringup`` and ``python -m hvtir_vibration bringup`` both parse
their options (``commands.bringup``) into a :class:`BringupPlan` that the rclpy layer
(``nodes.bringup``) executes.
"""
from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from hvtir_vibration.errors import ConfigError
from hvtir_vibration.model.offsets import ModelOffset
from hvtir_vibration.paths import shipped_config

#: Every node bringup can start, in the order it starts them (each has config/params/<node>.yaml).
NODES = ("rotor_profile", "model_node", "imu_node", "comparator_node", "observer_node")


@dataclass(frozen=True)
class NodePlan:
    name: str
    params_file: Path
    #: parameter name -> value set over the params file
    overrides: tuple[tuple[str, object], ...] = ()


@dataclass(frozen=True)
class BringupPlan:
    nodes: tuple[NodePlan, ...]
    ros_args: tuple[str, ...]
    #: hand the 1 kHz streams to the comparator in process rather than over DDS
    in_process: bool = True


def params_file(params_dir: Path | None, node: str) -> Path:
    path = (params_dir / f"{node}.yaml") if params_dir is not None else shipped_config(f"params/{node}.yaml")
    if not path.is_file():
        raise ConfigError(f"params file for {node} not found: {path}")
    return path


def plan(args: argparse.Namespace, ros_args: Sequence[str] = ()) -> BringupPlan:
    if not args.simulated and (args.offset or args.profile):
        raise ConfigError("--offset and --profile only apply with --simulated")
    for offset in args.offset:
        ModelOffset.parse(offset)  # refuse a typo before anything starts
    nodes: list[NodePlan] = []
    if args.simulated:
        # the command source first: in a shared wake-up its timer runs before the others', so
        # the model and the simulated robot take a command the moment it is stamped instead of
        # a wake-up later (the simulated robot, already stepped past the stamp, would rewind)
        profile = (("profile", args.profile),) if args.profile else ()
        nodes.append(NodePlan("rotor_profile", params_file(args.params_dir, "rotor_profile"), profile))
    nodes.append(NodePlan("model_node", params_file(args.params_dir, "model_node")))
    imu_overrides: list[tuple[str, object]] = []
    if args.simulated:
        imu_overrides.append(("source", "simulated"))
        if args.offset:
            imu_overrides.append(("simulated_offsets", list(args.offset)))
    nodes.append(NodePlan("imu_node", params_file(args.params_dir, "imu_node"), tuple(imu_overrides)))
    nodes.append(NodePlan("comparator_node", params_file(args.params_dir, "comparator_node")))
    if not args.no_observer:
        nodes.append(NodePlan("observer_node", params_file(args.params_dir, "observer_node")))
    return BringupPlan(tuple(nodes), tuple(ros_args), in_process=not args.over_dds)
