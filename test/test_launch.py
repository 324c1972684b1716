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

"""launch/hvtir.launch.py: bringup's plan as a process per node, with namespace and params files."""
import importlib.util
from pathlib import Path

import pytest

pytest.importorskip("launch_ros")

from launch import LaunchContext  # noqa: E402
from launch.actions import DeclareLaunchArgument, OpaqueFunction  # noqa: E402
from launch_ros.actions import Node  # noqa: E402

from hvtir_vibration.live.bringup_plan import BringupOptions, plan  # noqa: E402

LAUNCH_FILE = Path(__file__).resolve().parents[1] / "launch" / "hvtir.launch.py"


@pytest.fixture(scope="module")
def launch_file():
    spec = importlib.util.spec_from_file_location("hvtir_launch", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def context_with(launch_file, **arguments):
    """A launch context holding every declared argument: its default unless given."""
    context = LaunchContext()
    for action in launch_file.generate_launch_description().entities:
        if isinstance(action, DeclareLaunchArgument):
            default = "".join(s.perform(context) for s in action.default_value)
            context.launch_configurations[action.name] = arguments.get(action.name, default)
    return context


def test_it_declares_its_arguments_and_plans_its_nodes_late(launch_file):
    entities = launch_file.generate_launch_description().entities
    declared = {a.name for a in entities if isinstance(a, DeclareLaunchArgument)}
    assert declared == {"namespace", "params_dir", "params_file", "simulated", "offsets", "profile", "observer"}
    assert any(isinstance(a, OpaqueFunction) for a in entities)  # the plan needs the arguments' values


def test_the_arguments_are_bringups_options(launch_file):
    assert launch_file.options(context_with(launch_file)) == BringupOptions(in_process=False)
    options = launch_file.options(context_with(
        launch_file, simulated="True", offsets="contact.stiffness*=0.8, rotor.unbalance_amplitude*=1.3",
        profile="landing", observer="false", params_dir="/robot/params"))
    assert options == BringupOptions(
        simulated=True, params_dir=Path("/robot/params"), profile="landing", observer=False, in_process=False,
        offsets=("contact.stiffness*=0.8", "rotor.unbalance_amplitude*=1.3"))


def test_a_bad_flag_is_named(launch_file):
    with pytest.raises(ValueError, match="simulated:='yes' must be true or false"):
        launch_file.options(context_with(launch_file, simulated="yes"))


def test_it_starts_a_node_per_planned_node(launch_file):
    context = context_with(launch_file, simulated="true", namespace="robot1")
    nodes = launch_file._nodes(context)
    planned = plan(BringupOptions(simulated=True, in_process=False)).nodes
    assert all(isinstance(n, Node) for n in nodes)
    assert [n.node_executable for n in nodes] == [p.name for p in planned]


def test_a_params_file_argument_comes_after_each_nodes_own_and_its_overrides(launch_file):
    imu = next(n for n in plan(BringupOptions(simulated=True, in_process=False)).nodes if n.name == "imu_node")
    assert launch_file.parameters(imu, "") == [str(imu.params_file), dict(imu.overrides)]
    assert launch_file.parameters(imu, "/robot/low_rate.yaml") == [
        str(imu.params_file), dict(imu.overrides), "/robot/low_rate.yaml"]


def test_every_node_is_given_the_params_file_argument(launch_file, monkeypatch):
    given = {}
    parameters = launch_file.parameters
    monkeypatch.setattr(launch_file, "parameters", lambda node, params_file: given.setdefault(
        node.name, params_file) and parameters(node, params_file))
    launch_file._nodes(context_with(launch_file, simulated="true", params_file="/robot/low_rate.yaml"))
    planned = plan(BringupOptions(simulated=True, in_process=False)).nodes
    assert given == {node.name: "/robot/low_rate.yaml" for node in planned}
