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
import yaml

from hvtir_vibration.cli import main
from hvtir_vibration.errors import ConfigError
from hvtir_vibration.commands.bringup import add_options, split_ros_args
from hvtir_vibration.live.bringup_plan import BringupOptions, plan, process_arguments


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
    # the landing waits for the four nodes that take its commands
    assert dict(nodes["rotor_profile"].overrides) == {"profile": "p.csv", "wait_for_subscribers": 4}
    without_observer = plan(parse(["--simulated", "--no-observer"])).nodes
    assert dict(without_observer[0].overrides) == {"wait_for_subscribers": 3}


def test_own_process_runs_a_node_on_its_own_given_what_it_is_given_in_process():
    assert plan(parse(["--simulated"])).own_process == frozenset()
    assert plan(parse(["--simulated", "--own-process", "observer_node", "--imu-process"])).own_process == {
        "observer_node", "imu_node"}
    p = plan(parse(["--simulated", "--imu-process", "--offset", "contact.stiffness*=0.8", "--offset", "a.b+=1"]),
             ["--ros-args", "-r", "__ns:=/robot1"])
    assert p.own_process == {"imu_node"}
    imu = next(n for n in p.nodes if n.name == "imu_node")
    args = process_arguments(imu, p.ros_args)
    assert args[:3] == ["--ros-args", "--params-file", str(imu.params_file)]
    assert args[-3:] == ["--ros-args", "-r", "__ns:=/robot1"]  # bringup's own ROS arguments last
    overrides = dict(a.split(":=", 1) for a in args[4:-3:2])
    assert args[3:-3:2] == ["-p"] * len(overrides)
    # each value as YAML, as rcl reads a -p value
    assert {k: yaml.safe_load(v) for k, v in overrides.items()} == dict(imu.overrides)
    assert overrides["source"] == "simulated"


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
@pytest.mark.parametrize("ros_args", [[], ["--ros-args", "-p", "use_sim_time:=true", "-r", "__ns:=/robot1"]])
def test_cli_bringup_without_rclpy_says_so(capsys, ros_args):
    assert main(["bringup", "--simulated", *ros_args]) == 2  # the ROS arguments are bringup's, not argparse's
    assert "bringup needs ROS 2 Jazzy, and rclpy is not importable here" in capsys.readouterr().err


@pytest.mark.skipif(importlib.util.find_spec("rclpy") is not None, reason="rclpy is installed here")
@pytest.mark.parametrize("node", ["model_node", "imu_node", "comparator_node", "observer_node", "rotor_profile",
                                  "bringup"])
def test_an_executable_without_rclpy_says_so_in_one_line(capsys, node):
    """The console scripts imported their node module first, which imports rclpy: a traceback."""
    from hvtir_vibration.nodes import entry

    assert getattr(entry, node)() == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {node} needs ROS 2 Jazzy") and err.count("\n") == 1


@pytest.mark.parametrize("args, message", [
    (["--no-observer", "--own-process", "observer_node"], "observer_node: not in this bringup"),
    (["--own-process", "model_node", "--own-process", "imu_node", "--own-process", "comparator_node",
      "--own-process", "observer_node"], "every node would be apart"),
])
def test_own_process_of_a_node_left_out_or_of_every_node_is_refused(args, message):
    with pytest.raises(ConfigError, match=message):
        plan(parse(args))


def test_own_process_takes_only_nodes_that_tell_when_they_are_up(capsys):
    with pytest.raises(SystemExit):
        parse(["--own-process", "rotor_profile"])
    assert "invalid choice: 'rotor_profile'" in capsys.readouterr().err


def test_only_a_missing_ros_module_is_told_to_source_ros():
    """A pip package missing (scipy, rosbags: rosdep's pip keys) was called ROS missing."""
    from hvtir_vibration.nodes.entry import ros_missing

    def missing(name):
        return ros_missing("observer_node", ModuleNotFoundError(f"No module named {name!r}", name=name))

    assert "rclpy is not importable" in missing("rclpy") and "sensor_msgs" in missing("sensor_msgs.msg")
    assert missing("scipy") is None and missing("hvtir_vibration.observe") is None


def _import_cut_short_by_ctrl_c(name, *args, **kwargs):
    """What a Ctrl-C in the first seconds of bringup raised: an extension module's init cut short."""
    try:
        raise KeyboardInterrupt
    except KeyboardInterrupt as interrupt:
        raise ImportError("initialization failed") from interrupt


def test_ctrl_c_while_the_modules_load_ends_in_one_line(capsys, monkeypatch):
    """A Ctrl-C while scipy loaded (bringup's first 3 s on this VM) printed a 40-line traceback."""
    from hvtir_vibration.nodes import entry

    monkeypatch.setattr(importlib, "import_module", _import_cut_short_by_ctrl_c)
    assert main(["simulate"]) == 130
    assert entry.model_node() == 130
    assert entry.own_process_main(1) == 130  # a node in a process of bringup's, stopped as it loads
    assert capsys.readouterr().err == "interrupted\n" * 3


def test_an_import_error_of_its_own_is_not_taken_for_ctrl_c(monkeypatch):
    def broken(name, *args, **kwargs):
        raise ImportError("initialization failed")

    monkeypatch.setattr(importlib, "import_module", broken)
    with pytest.raises(ImportError):
        main(["simulate"])


def test_a_cause_chain_that_loops_is_no_ctrl_c_and_no_hang():
    from hvtir_vibration.cli import cut_short_by_ctrl_c

    error = ImportError("initialization failed")
    error.__cause__ = error  # raise e from e
    assert not cut_short_by_ctrl_c(error)
