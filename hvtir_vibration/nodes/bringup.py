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

"""bringup: model, IMU, comparator and observer nodes (with --simulated the rotor profile too) in one process.

No launch file: each node gets its params file through ``cli_args`` and the plan's
overrides through ``parameter_overrides`` (which win over the file), and all spin on one
single-threaded executor; Ctrl-C stops them cleanly (``runtime.spin``).  The comparator is
handed the 1 kHz streams it compares (and the observer those it fuses) in process
(``runtime.connect_in_process``) unless ``--over-dds``; they are published on their topics either way.
"""
from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from rclpy.node import Node
from rclpy.parameter import Parameter

from hvtir_vibration.errors import HvtirError
from hvtir_vibration.commands.bringup import add_options, split_ros_args
from hvtir_vibration.live.bringup_plan import BringupOptions, BringupPlan, plan
from hvtir_vibration.nodes.comparator_node import ComparatorNode
from hvtir_vibration.nodes.imu_node import ImuNode
from hvtir_vibration.nodes.model_node import ModelNode
from hvtir_vibration.nodes.observer_node import ObserverNode
from hvtir_vibration.nodes.rotor_profile import RotorProfileNode
from hvtir_vibration.nodes.runtime import connect_in_process, spin

_CLASSES = {"model_node": ModelNode, "imu_node": ImuNode, "comparator_node": ComparatorNode,
            "observer_node": ObserverNode, "rotor_profile": RotorProfileNode}


def make_nodes(bringup: BringupPlan) -> list[Node]:
    nodes: list[Node] = []
    for node in bringup.nodes:
        nodes.append(_CLASSES[node.name](
            cli_args=["--ros-args", "--params-file", str(node.params_file)],
            parameter_overrides=[Parameter(name, value=value) for name, value in node.overrides],
        ))
    if bringup.in_process:
        handed = connect_in_process(nodes)
        if handed:
            nodes[0].get_logger().info(f"{len(handed)} streams handed to their consumers in process: "
                                       + ", ".join(handed))
    return nodes


def run(bringup: BringupPlan) -> int:
    return spin(lambda: make_nodes(bringup), [sys.argv[0], *bringup.ros_args])


def main(argv: Sequence[str] | None = None) -> int:
    ours, ros_args = split_ros_args(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(prog="bringup", description=__doc__.splitlines()[0])
    add_options(parser)
    try:
        bringup = plan(BringupOptions.from_args(parser.parse_args(ours)), ros_args)
    except HvtirError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return run(bringup)
