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
their options (``commands.bringup``) into :class:`BringupOptions`, and ``launch/hvtir.launch.py``
makes them from its launch arguments; :func:`plan` turns them into the :class:`BringupPlan` that
the rclpy layer (``nodes.bringup``) runs in one process and the launch file as a process per node.
"""
from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml

from hvtir_vibration.errors import ConfigError
from hvtir_vibration.model.offsets import ModelOffset
from hvtir_vibration.paths import shipped_config

#: Every node bringup can start, in the order it starts them (each has config/params/<node>.yaml).
NODES = ("rotor_profile", "model_node", "imu_node", "comparator_node", "observer_node")
#: The nodes that subscribe to the rotor commands when simulated (imu_node for its simulated robot).
COMMAND_CONSUMERS = frozenset({"model_node", "imu_node", "comparator_node", "observer_node"})


@dataclass(frozen=True)
class NodePlan:
    name: str
    params_file: Path
    #: parameter name -> value set over the params file
    overrides: tuple[tuple[str, object], ...] = ()


@dataclass(frozen=True)
class BringupOptions:
    """What the user asked for (bringup's options, or the launch file's arguments)."""

    #: emulated sensors measuring an offset model, and a rotor command source: no hardware
    simulated: bool = False
    #: folder of <node>.yaml params files; None: the shipped config/params
    params_dir: Path | None = None
    #: with ``simulated``: offsets of the measured model, e.g. ``contact.stiffness*=0.8``
    offsets: tuple[str, ...] = ()
    #: with ``simulated``: 'landing' or a rotor profile CSV file; None: the params file's
    profile: str | None = None
    observer: bool = True
    #: hand the 1 kHz streams to their consumers in process rather than over DDS (one process only)
    in_process: bool = True
    #: nodes in processes of their own, which bringup starts and stops: imu_node's bus readers
    #: then never queue for Python's GIL behind the other nodes' callbacks, nor model_node's
    #: ticks behind the observer's (the streams between processes go over DDS)
    own_process: tuple[str, ...] = ()

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> BringupOptions:
        """From the options ``commands.bringup.add_options`` declares."""
        return cls(simulated=args.simulated, params_dir=args.params_dir, offsets=tuple(args.offset),
                   profile=args.profile, observer=not args.no_observer, in_process=not args.over_dds,
                   own_process=(*args.own_process, *(["imu_node"] if args.imu_process else [])))


@dataclass(frozen=True)
class BringupPlan:
    nodes: tuple[NodePlan, ...]
    ros_args: tuple[str, ...]
    #: hand the 1 kHz streams to the comparator in process rather than over DDS
    in_process: bool = True
    #: the nodes bringup runs as processes of their own (the rest share its process)
    own_process: frozenset[str] = frozenset()


def process_arguments(node: NodePlan, ros_args: Sequence[str] = ()) -> list[str]:
    """The command-line arguments that give ``node`` run as a process of its own what bringup gives
    it in process: its params file, then its overrides (which win over it), then ``ros_args``."""
    overrides = [arg for name, value in node.overrides for arg in ("-p", f"{name}:={_yaml_value(value)}")]
    return ["--ros-args", "--params-file", str(node.params_file), *overrides, *ros_args]


def _yaml_value(value: object) -> str:
    """``value`` as a ``-p name:=value`` argument takes it (YAML on one line)."""
    text: str = yaml.safe_dump(value, default_flow_style=True).strip()
    return text.removesuffix("\n...")  # the document end marker safe_dump puts after a lone scalar


def params_file(params_dir: Path | None, node: str) -> Path:
    path = (params_dir / f"{node}.yaml") if params_dir is not None else shipped_config(f"params/{node}.yaml")
    if not path.is_file():
        raise ConfigError(f"params file for {node} not found: {path}")
    return path


def plan(options: BringupOptions, ros_args: Sequence[str] = ()) -> BringupPlan:
    """The nodes to start; a ConfigError for options that cannot go together or a missing params file."""
    if not options.simulated and (options.offsets or options.profile):
        raise ConfigError("--offset and --profile only apply with --simulated")
    for offset in options.offsets:
        ModelOffset.parse(offset)  # refuse a typo before anything starts
    nodes: list[NodePlan] = [NodePlan("model_node", params_file(options.params_dir, "model_node"))]
    imu_overrides: list[tuple[str, object]] = []
    if options.simulated:
        imu_overrides.append(("source", "simulated"))
        if options.offsets:
            imu_overrides.append(("simulated_offsets", list(options.offsets)))
    nodes.append(NodePlan("imu_node", params_file(options.params_dir, "imu_node"), tuple(imu_overrides)))
    nodes.append(NodePlan("comparator_node", params_file(options.params_dir, "comparator_node")))
    if options.observer:
        nodes.append(NodePlan("observer_node", params_file(options.params_dir, "observer_node")))
    if options.simulated:
        profile = (("profile", options.profile),) if options.profile else ()
        # the landing waits for every node to take its commands (imu_node's simulated robot too),
        # which processes of their own take seconds to find
        consumers = (("wait_for_subscribers", sum(n.name in COMMAND_CONSUMERS for n in nodes)),)
        # the command source first: in a shared wake-up its timer runs before the others', so
        # the model and the simulated robot take a command the moment it is stamped instead of
        # a wake-up later (the simulated robot, already stepped past the stamp, would rewind)
        nodes.insert(0, NodePlan("rotor_profile", params_file(options.params_dir, "rotor_profile"),
                                 profile + consumers))
    own_process = frozenset(options.own_process)
    planned = {n.name for n in nodes}
    if own_process - planned:
        raise ConfigError(f"--own-process {', '.join(sorted(own_process - planned))}: not in this bringup"
                          f" (it runs {', '.join(n.name for n in nodes)})")
    if own_process == planned:
        raise ConfigError("--own-process: every node would be apart; the launch file runs a process per node")
    return BringupPlan(tuple(nodes), tuple(ros_args), in_process=options.in_process, own_process=own_process)
