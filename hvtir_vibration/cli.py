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

"""``hvtir_vibration COMMAND`` (or ``python -m hvtir_vibration COMMAND``): the ROS-free command line.

Each command lives in its own module under ``hvtir_vibration.commands`` with two
functions, ``add_arguments(parser)`` and ``run(args) -> int``; this module only
dispatches.  Command modules keep their heavy imports inside ``run`` so that building
the parser stays cheap.
"""
from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from hvtir_vibration.errors import HvtirError

#: command name -> (module under hvtir_vibration.commands, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "simulate": ("simulate", "run the reference landing scenario and summarise each output"),
    "modes": ("modes", "natural frequencies and static deflection/contact forces"),
    "bringup": ("bringup", "start the ROS 2 nodes in one process (needs rclpy); --simulated for a desk dry run"),
    "replay": ("replay", "run the model on a landing bag's rotor commands and compare with its IMUs"),
    "identify": ("identify", "fit model parameters to landing bags, with intervals and a held-out check"),
    "make-sample-bag": ("make_sample_bag", "write the synthetic landing bag (bit for bit from a seed)"),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hvtir_vibration",
        description="HVTIR-line coupled landing vibration: model, MPU6050, comparator.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module_name, help_text) in COMMANDS.items():
        module = importlib.import_module(f"hvtir_vibration.commands.{module_name}")
        command_parser = sub.add_parser(name, help=help_text, description=help_text)
        module.add_arguments(command_parser)
        command_parser.set_defaults(_module=module)
    return parser


#: A program's exit code after a Ctrl-C (128 + SIGINT, as a shell gives it).
INTERRUPTED_EXIT_CODE = 130


def cut_short_by_ctrl_c(error: BaseException) -> bool:
    """Whether ``error`` is a Ctrl-C, or what one caused: an extension module whose import it hits
    raises ImportError "initialization failed" from it (scipy's, in the first seconds of bringup)."""
    cause: BaseException | None = error
    seen: set[int] = set()
    while cause is not None and id(cause) not in seen:  # a chain can loop back (raise e from e)
        if isinstance(cause, KeyboardInterrupt):
            return True
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
    return False


def interrupted() -> int:
    """Say in one line that a Ctrl-C ended the program; its exit code."""
    print("interrupted", file=sys.stderr)
    return INTERRUPTED_EXIT_CODE


def main(argv: Sequence[str] | None = None) -> int:
    try:
        return _dispatch(argv)
    except (KeyboardInterrupt, ImportError) as exc:
        if not cut_short_by_ctrl_c(exc):
            raise
        return interrupted()


def _dispatch(argv: Sequence[str] | None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args: list[str] = []
    if argv[:1] == ["bringup"]:
        import hvtir_vibration.nodes  # noqa: F401 - its BLAS limit must come before the commands load numpy
        from hvtir_vibration.commands.bringup import split_ros_args

        argv, ros_args = split_ros_args(argv)  # what argparse would take for options of its own
    args = build_parser().parse_args(argv)
    if ros_args:
        args.ros_args = ros_args
    try:
        return int(args._module.run(args) or 0)
    except HvtirError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into `head` and cut short: not an error
        sys.stderr.close()
        return 0
