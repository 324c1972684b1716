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

"""``python -m hvtir_vibration bringup``: the ROS 2 node suite in one process (needs rclpy)."""
from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from hvtir_vibration.errors import HvtirError
from hvtir_vibration.live.bringup_plan import BringupOptions, plan


#: The nodes bringup can run apart: those that publish /diagnostics, which tells it they are up.
OWN_PROCESS_NODES = ("model_node", "imu_node", "comparator_node", "observer_node")


def add_options(parser: argparse.ArgumentParser) -> None:
    """bringup's own options, shared with ``ros2 run hvtir_vibration bringup`` (``nodes.bringup``)."""
    parser.add_argument("--simulated", action="store_true",
                        help="emulated sensors measuring an offset model, and a rotor command source: no hardware")
    parser.add_argument("--params-dir", type=Path, default=None,
                        help="folder with <node>.yaml params files (default: the shipped config/params)")
    parser.add_argument("--offset", action="append", default=[], metavar="KEY*=F|KEY+=D",
                        help="with --simulated: offset of the measured model (repeatable), e.g. contact.stiffness*=0.8")
    parser.add_argument("--profile", default=None,
                        help="with --simulated: 'landing' (default) or a rotor profile CSV file")
    parser.add_argument("--no-observer", action="store_true",
                        help="leave out the contact force observer (observer_node)")
    parser.add_argument("--over-dds", action="store_true",
                        help="the comparator takes the IMU streams over DDS, as a separate process would, "
                             "rather than being handed them in process (they are published either way)")
    parser.add_argument("--own-process", action="append", default=[], choices=OWN_PROCESS_NODES, metavar="NODE",
                        help="run NODE (" + ", ".join(OWN_PROCESS_NODES) + ") in a process of its own, started "
                             "and stopped by bringup (repeatable): it never waits for Python's GIL behind the "
                             "other nodes' callbacks, nor they behind it; its streams go over DDS")
    parser.add_argument("--imu-process", action="store_true", help="short for --own-process imu_node")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_options(parser)
    # argparse takes "--ros-args" for an option of its own, so it cannot collect them as a
    # remainder: the CLI splits them off first (split_ros_args) and hands them over here
    parser.set_defaults(ros_args=[])
    parser.epilog = "--ros-args ... at the end go to ROS (e.g. --ros-args -p use_sim_time:=true)"


def split_ros_args(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """(our arguments, ROS arguments from ``--ros-args`` on)."""
    argv = list(argv)
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        return argv[:i], argv[i:]
    return argv, []


def run(args: argparse.Namespace) -> int:
    bringup = plan(BringupOptions.from_args(args), args.ros_args)
    from hvtir_vibration.nodes.entry import ros_missing

    try:
        from hvtir_vibration.nodes.bringup import run as run_nodes
    except ImportError as exc:
        message = ros_missing("bringup", exc)
        if message is None:
            raise
        raise HvtirError(message) from None
    status: int = run_nodes(bringup)  # the nodes are not type-checked (no rclpy here)
    return status
