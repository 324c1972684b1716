"""``python -m hvtir_vibration bringup``: the ROS 2 node suite in one process (needs rclpy)."""
from __future__ import annotations

import argparse

from hvtir_vibration.errors import HvtirError
from hvtir_vibration.live.bringup import add_arguments as add_bringup_arguments
from hvtir_vibration.live.bringup import plan, split_ros_args


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_bringup_arguments(parser)
    parser.add_argument("ros_args", nargs=argparse.REMAINDER,
                        help="--ros-args ... passed to ROS (e.g. --ros-args -p use_sim_time:=true)")


def run(args: argparse.Namespace) -> int:
    _, ros_args = split_ros_args(args.ros_args)
    bringup = plan(args, ros_args)
    try:
        from hvtir_vibration.nodes.bringup import run as run_nodes
    except ImportError as exc:
        raise HvtirError(
            f"bringup needs ROS 2 Jazzy's rclpy, which is not importable here ({exc}); "
            "source /opt/ros/jazzy/setup.bash and the workspace's install/setup.bash first"
        ) from None
    return run_nodes(bringup)
