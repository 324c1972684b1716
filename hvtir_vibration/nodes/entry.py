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

"""The executables ``ros2 run`` starts: each node's ``main``, or one line where ROS is missing.

A console script imports its entry point's module before anything else, and a node module
imports rclpy at its top: run without ROS sourced (from the README's virtual environment,
which puts the executables on its PATH), ``bringup`` died with a ModuleNotFoundError
traceback.  Nothing here imports ROS; each function imports its node when called.
"""
from __future__ import annotations

import importlib
import sys
from collections.abc import Callable
from types import ModuleType

from hvtir_vibration.cli import cut_short_by_ctrl_c, interrupted


#: Top-level modules a sourced ROS 2 provides (besides message packages, ``*_msgs``/``*_srvs``).
ROS_MODULES = frozenset({"rclpy", "rosidl_runtime_py", "rosidl_parser", "launch", "launch_ros",
                         "ament_index_python", "builtin_interfaces", "rcl_interfaces", "rosgraph_msgs"})


def ros_missing(what: str, error: ImportError) -> str | None:
    """What to say where ``error`` is a ROS module missing; None where it is another (ours, or a pip
    package such as scipy): its own traceback names it, where "source ROS" would mislead."""
    top = (error.name or "").split(".")[0]
    if top not in ROS_MODULES and not top.endswith(("_msgs", "_srvs")):
        return None
    return (f"{what} needs ROS 2 Jazzy, and {top} is not importable here: source "
            "/opt/ros/jazzy/setup.bash and the workspace's install/setup.bash first")


def _main(node: str, run: Callable[[ModuleType], int] = lambda module: int(module.main())) -> int:
    try:
        module = importlib.import_module(f"hvtir_vibration.nodes.{node}")
    except (KeyboardInterrupt, ImportError) as error:
        if cut_short_by_ctrl_c(error):
            return interrupted()
        assert isinstance(error, ImportError)
        message = ros_missing(node, error)
        if message is None:
            raise
        print(f"error: {message}", file=sys.stderr)
        return 2
    return run(module)


def model_node() -> int:
    return _main("model_node")


def imu_node() -> int:
    return _main("imu_node")


def comparator_node() -> int:
    return _main("comparator_node")


def observer_node() -> int:
    return _main("observer_node")


def rotor_profile() -> int:
    return _main("rotor_profile")


def bringup() -> int:
    return _main("bringup")


def own_process_main(parent_pid: int) -> int:
    """A node in a process of bringup's (``bringup.start_own_process``): stopped while it still
    loaded, as by a Ctrl-C in bringup's first seconds, it printed scipy's traceback."""
    return _main("bringup", lambda module: module.own_process_main(parent_pid))
