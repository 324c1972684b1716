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

"""What bringup starts, and that the CLI says clearly when rclpy is missing."""
import argparse
import importlib.util

import pytest

from hvtir_vibration.cli import main
from hvtir_vibration.errors import ConfigError
from hvtir_vibration.commands.bringup import add_options, split_ros_args
from hvtir_vibration.live.bringup_plan import BringupOptions, plan


def parse(argv):
    parser = argparse.ArgumentParser()
    add_options(parser)
    return BringupOptions.from_args(parser.parse_args(argv))


def test_real_robot_plan_has_four_nodes_with_their_params_files():
    p = plan(parse([]))
    assert [n.name for n in p.nodes] == ["model_node", "imu_node", "comparator_node", "observer_node"]
    assert "observer_node" not in [n.name for n in plan(parse(["--no-observer"])).nodes]
    assert all(n.params_file.name == f"{n.name}.yaml" and n.params_file.is_file() for n in p.nodes)
    assert all(not n.overrides for n in p.nodes)


def test_simulated_plan_adds_the_command_source_and_switches_the_sensors():
    p = plan(parse(["--simulated", "--offset", "contact.stiffness*=0.8", "--profile", "p.csv"]))
    nodes = {n.name: n for n in p.nodes}
    assert list(nodes) == ["rotor_profile", "model_node", "imu_node", "comparator_node", "observer_node"]
    assert dict(nodes["imu_node"].overrides) == {"source": "simulated", "simulated_offsets": ["contact.stiffness*=0.8"]}
    assert dict(nodes["rotor_profile"].overrides) == {"profile": "p.csv"}


def test_bad_options_are_refused_before_anything_starts(tmp_path):
    with pytest.raises(ConfigError, match="only apply with --simulated"):
        plan(parse(["--offset", "contact.stiffness*=0.8"]))
    with pytest.raises(ConfigError, match="must look like"):
        plan(parse(["--simulated", "--offset", "stiffness"]))
    with pytest.raises(ConfigError, match="params file for model_node not found"):
        plan(parse(["--params-dir", str(tmp_path)]))


def test_ros_args_are_split_off():
    assert split_ros_args(["--simulated", "--ros-args", "-p", "use_sim_time:=true"]) == (
        ["--simulated"], ["--ros-args", "-p", "use_sim_time:=true"])


@pytest.mark.skipif(importlib.util.find_spec("rclpy") is not None, reason="rclpy is installed here")
def test_cli_bringup_without_rclpy_says_so(capsys):
    assert main(["bringup", "--simulated"]) == 2
    assert "needs ROS 2 Jazzy's rclpy" in capsys.readouterr().err
