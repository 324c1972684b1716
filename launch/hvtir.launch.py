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

"""The hvtir_vibration suite as a process per node: the nodes ``bringup`` starts, from the same plan.

    ros2 launch hvtir_vibration hvtir.launch.py [namespace:=robot1] [params_dir:=DIR]
        [simulated:=true [offsets:=contact.stiffness*=0.8,...] [profile:=landing|FILE.csv]] [observer:=false]

For users who compose with launch; ``bringup`` stays the launch-free way, in one process.
Both take their nodes, params files and overrides from ``live.bringup_plan.plan``, so they
cannot start different suites.  Separate processes take the 1 kHz streams over DDS (the
in-process hand-over needs one process) and cost more CPU (README: "The live suite on real rclpy").
"""
from __future__ import annotations

from pathlib import Path

from launch import LaunchContext, LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from hvtir_vibration.live.bringup_plan import BringupOptions, NodePlan, plan

ARGUMENTS = {
    "namespace": ("", "namespace of every node and topic, e.g. robot1"),
    "params_dir": ("", "folder with <node>.yaml params files (empty: the shipped config/params)"),
    "params_file": ("", "a params file every node is given after its own, e.g. the shipped "
                    "config/params/low_rate.yaml (empty: none)"),
    "simulated": ("false", "emulated sensors measuring an offset model, and a rotor command source"),
    "offsets": ("", "with simulated: comma-separated offsets of the measured model, e.g. contact.stiffness*=0.8"),
    "profile": ("", "with simulated: 'landing' or a rotor profile CSV file (empty: the params file's)"),
    "observer": ("true", "start the contact force observer (observer_node)"),
}


def _flag(name: str, text: str) -> bool:
    lowered = text.strip().lower()
    if lowered not in ("true", "false"):
        raise ValueError(f"launch argument {name}:={text!r} must be true or false")
    return lowered == "true"


def options(context: LaunchContext) -> BringupOptions:
    """The launch arguments as bringup's options."""
    def value(name: str) -> str:
        return LaunchConfiguration(name).perform(context)

    return BringupOptions(
        simulated=_flag("simulated", value("simulated")),
        params_dir=Path(value("params_dir")) if value("params_dir") else None,
        offsets=tuple(o.strip() for o in value("offsets").split(",") if o.strip()),
        profile=value("profile") or None,
        observer=_flag("observer", value("observer")),
        in_process=False,
    )


def parameters(node: NodePlan, params_file: str) -> list[str | dict]:
    """What ``node`` is given, later winning: its params file, the plan's overrides, then ``params_file``
    if any (as bringup gives its --ros-args after them)."""
    return [str(node.params_file), dict(node.overrides), *([params_file] if params_file else [])]


def _nodes(context: LaunchContext) -> list[Node]:
    namespace = LaunchConfiguration("namespace").perform(context)
    params_file = LaunchConfiguration("params_file").perform(context)
    return [
        Node(
            package="hvtir_vibration", executable=node.name, name=node.name, namespace=namespace,
            parameters=parameters(node, params_file), output="screen", emulate_tty=True,
        )
        for node in plan(options(context)).nodes
    ]


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription([
        *(DeclareLaunchArgument(name, default_value=default, description=description)
          for name, (default, description) in ARGUMENTS.items()),
        OpaqueFunction(function=_nodes),
    ])
