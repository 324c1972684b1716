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

No launch file: each node gets the arguments a node of its own process gets
(``bringup_plan.process_arguments``: its params file, the plan's overrides, then the user's
``--ros-args``, each winning over the one before) as its own ``cli_args``, and all spin on one
single-threaded executor; Ctrl-C stops them cleanly (``runtime.spin``).  The comparator is
handed the 1 kHz streams it compares (and the observer those it fuses) in process
(``runtime.connect_in_process``) unless ``--over-dds``; they are published on their topics either way.
With ``--own-process NODE`` (``--imu-process`` for imu_node) a node runs as a child process
instead (:func:`start_own_process`), its streams over DDS.
"""
from __future__ import annotations

import argparse
import ctypes
import os
import signal
import subprocess
import sys
import time
from collections.abc import Sequence

from rclpy.node import Node, NodeNameNonExistentError

from hvtir_vibration.cli import INTERRUPTED_EXIT_CODE
from hvtir_vibration.errors import HvtirError
from hvtir_vibration.commands.bringup import add_options, split_ros_args
from hvtir_vibration.live.bringup_plan import BringupOptions, BringupPlan, NodePlan, plan, process_arguments
from hvtir_vibration.nodes.comparator_node import ComparatorNode
from hvtir_vibration.nodes.imu_node import ImuNode
from hvtir_vibration.nodes.model_node import ModelNode
from hvtir_vibration.nodes.observer_node import ObserverNode
from hvtir_vibration.nodes.rotor_profile import RotorProfileNode
from hvtir_vibration.nodes.runtime import connect_in_process, spin

_CLASSES = {"model_node": ModelNode, "imu_node": ImuNode, "comparator_node": ComparatorNode,
            "observer_node": ObserverNode, "rotor_profile": RotorProfileNode}


#: How long a node's own process has to end on SIGINT before it is killed (s).
STOP_TIMEOUT_S = 5.0
#: How long bringup waits for a node's own process to come up before it goes on without (s).
OWN_PROCESS_START_TIMEOUT_S = 30.0
_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def make_nodes(bringup: BringupPlan) -> list[Node]:
    """The nodes that share bringup's process (those of ``own_process`` left out)."""
    nodes: list[Node] = []
    for node in (n for n in bringup.nodes if n.name not in bringup.own_process):
        # the user's --ros-args as its own, after its file: as global arguments (rclpy.init's) they lost
        # to the node's params file in process and won over it in a process of its own
        nodes.append(_CLASSES[node.name](cli_args=process_arguments(node, bringup.ros_args)))
    if bringup.in_process:
        handed = connect_in_process(nodes)
        if handed:
            nodes[0].get_logger().info(f"{len(handed)} streams handed to their consumers in process: "
                                       + ", ".join(handed))
    return nodes


def run(bringup: BringupPlan) -> int:
    children = [(node.name, start_own_process(node, bringup.ros_args)) for node in bringup.nodes
                if node.name in bringup.own_process]

    def make() -> list[Node]:
        nodes = make_nodes(bringup)
        for name, child in children:
            wait_for_own_process(nodes[0], name, child)
        return nodes

    try:
        return spin(make, [sys.argv[0], *bringup.ros_args])
    finally:  # Ctrl-C is ignored by now (spin's clean-up), so nothing cuts the stopping short
        for name, child in children:
            stop_own_process(name, child)


def start_own_process(node: NodePlan, ros_args: Sequence[str]) -> subprocess.Popen[bytes]:
    """``node`` as a child process, given what it would be given in process.

    In a session of its own, so Ctrl-C reaches bringup alone, which ends it (once); and told
    to end with bringup however that ends (``own_process_main``), so no sensor node outlives it.
    """
    program = ("import sys; from hvtir_vibration.nodes.entry import own_process_main; "
               f"sys.exit(own_process_main({os.getpid()}))")
    return subprocess.Popen([sys.executable, "-c", program, node.name, *process_arguments(node, ros_args)],
                            start_new_session=True)


def wait_for_own_process(node: Node, name: str, child: subprocess.Popen[bytes]) -> None:
    """Until node ``name`` (``child``) publishes /diagnostics, which every node of the suite sets up
    last: before the rest spin and the landing's hover starts.  Its process imports and builds
    while this one does; the comparator found no measured samples in a landing that started first.
    """
    deadline = time.monotonic() + OWN_PROCESS_START_TIMEOUT_S
    while child.poll() is None and time.monotonic() < deadline:
        try:
            published = node.get_publisher_names_and_types_by_node(name, node.get_namespace())
        except NodeNameNonExistentError:
            published = []
        if any(topic.endswith("/diagnostics") for topic, _ in published):
            return
        time.sleep(0.1)
    if child.poll() is not None:
        raise HvtirError(f"{name}'s process ended as it started (exit code {child.returncode}; its error is above)")
    node.get_logger().warning(f"{name}'s process is not up after {OWN_PROCESS_START_TIMEOUT_S:g} s: going on")


def stop_own_process(name: str, child: subprocess.Popen[bytes]) -> None:
    """SIGINT (the node shuts down as on Ctrl-C), and a kill if it has not ended within STOP_TIMEOUT_S."""
    if child.poll() is None:
        child.send_signal(signal.SIGINT)
        try:
            child.wait(STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
    if child.returncode not in (0, -signal.SIGINT, INTERRUPTED_EXIT_CODE):  # the last: stopped while it loaded
        print(f"bringup: {name}'s process ended with exit code {child.returncode}", file=sys.stderr)


def own_process_main(parent_pid: int) -> int:
    """A child's program: SIGINT when bringup dies (Linux's parent-death signal), then the node's main."""
    ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGINT)
    if os.getppid() != parent_pid:  # bringup died before the signal was set
        sys.exit(1)
    name, *args = sys.argv[1:]
    sys.exit(spin(lambda: [_CLASSES[name]()], [sys.argv[0], *args]))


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
