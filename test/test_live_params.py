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

"""Parameter specs: types, ranges, choices and cross checks refuse bad values with a reason."""
from pathlib import Path

import pytest
import yaml

from hvtir_vibration.errors import ConfigError
from hvtir_vibration.live.params import (
    ParamKind,
    ParamSpec,
    ParamSpecs,
    distinct,
    kind_of,
    misspelled,
    same_length,
)
from hvtir_vibration.live.specs.common import MODEL_POINTS
from hvtir_vibration.live.specs.comparator_node import COMPARATOR_NODE, comparator_node_settings
from hvtir_vibration.live.specs.imu_node import IMU_NODE, imu_node_settings, imu_node_settings_from_file, sensor_specs
from hvtir_vibration.live.specs.model_node import MODEL_NODE, model_node_settings
from hvtir_vibration.live.specs.observer_node import observer_node_settings
from hvtir_vibration.live.specs.rotor_profile import ROTOR_PROFILE_NODE, rotor_profile_settings
from hvtir_vibration.model import load_config
from hvtir_vibration.model.structure import build_structure
from hvtir_vibration.paths import shipped_config

PARAMS_DIR = Path(__file__).resolve().parent.parent / "config" / "params"


def test_kinds_follow_the_default():
    assert kind_of(1.0) is ParamKind.DOUBLE
    assert kind_of(1) is ParamKind.INTEGER
    assert kind_of(True) is ParamKind.BOOL
    assert kind_of(("a",)) is ParamKind.STRING_ARRAY
    assert kind_of((1.0, 2.0)) is ParamKind.DOUBLE_ARRAY
    with pytest.raises(ConfigError, match="empty"):
        kind_of(())


def test_type_mismatches_are_refused_as_rclpy_would():
    spec = ParamSpec("rate_hz", 100.0, "rate", bounds=(1.0, 1000.0))
    assert spec.reason_to_reject(50.0) is None
    assert "type double" in spec.reason_to_reject(50)  # an int for a double, as in YAML "50"
    count = ParamSpec("n", 3, "count", bounds=(0, 6))
    assert "type integer" in count.reason_to_reject(True)  # bool is an int in Python only


def test_bounds_are_inclusive_and_reasons_name_the_parameter():
    spec = ParamSpec("dt_s", 0.001, "step", bounds=(1e-4, 0.01))
    assert spec.reason_to_reject(1e-4) is None and spec.reason_to_reject(0.01) is None
    reason = spec.reason_to_reject(0.02)
    assert reason.startswith("dt_s") and "0.02" in reason
    assert "finite" in spec.reason_to_reject(float("nan"))


def test_array_elements_are_checked_one_by_one():
    spec = ParamSpec("points", ("body",), "points", choices=("body", "line_e"), check=distinct)
    assert spec.reason_to_reject(["line_e", "body"]) is None
    assert "'nope'" in spec.reason_to_reject(["body", "nope"])
    assert "duplicated" in spec.reason_to_reject(["body", "body"])
    assert "list" in spec.reason_to_reject("body")


def test_invalid_default_is_a_spec_error():
    with pytest.raises(ConfigError, match="default"):
        ParamSpec("x", 5.0, "x", bounds=(0.0, 1.0))


def test_updates_let_foreign_names_through_and_cross_check_the_result():
    specs = ParamSpecs(
        [ParamSpec("a", ("x", "y"), "a"), ParamSpec("b", ("1", "2"), "b")], [same_length("a", "b")]
    )
    current = specs.defaults()
    assert specs.reason_to_reject(current, {"use_sim_time": True}) is None
    assert "same length" in specs.reason_to_reject(current, {"a": ["x"]})
    assert specs.reason_to_reject(current, {"a": ["x"], "b": ["1"]}) is None
    # while parameters are declared one by one, the cross checks wait for all of them
    assert specs.reason_to_reject({}, {"a": ["x"]}) is None


def test_validated_refuses_unknown_names():
    with pytest.raises(ConfigError, match="unknown parameters"):
        MODEL_NODE.validated({"dt": 0.001})


@pytest.mark.parametrize(
    "bad, reason",
    [
        ({"dt_s": 0.5}, "dt_s must lie in"),
        ({"imu_points": ("body", "body"), "imu_frames": ("a", "b"), "imu_mountings": ("+z", "+z")}, "duplicated"),
        ({"imu_mountings": ("+z", "+z", "+z", "+z", "up")}, "up axis"),
        ({"imu_frames": ("only_one",)}, "same length"),
        ({"dlpf_cfg": 7}, "dlpf_cfg"),
    ],
)
def test_model_node_refuses_bad_values(bad, reason):
    with pytest.raises(ConfigError, match=reason):
        model_node_settings(bad)


def test_comparator_pairs_and_windows_are_checked():
    with pytest.raises(ConfigError, match="sensor:point"):
        comparator_node_settings({"pairs": ("gripper",), "mountings": ("+z",)})
    with pytest.raises(ConfigError, match="t0 < t1"):
        comparator_node_settings({"still_interval_s": (5.0, 1.0)})
    settings = comparator_node_settings({"remove_still_bias": True, "still_interval_s": (0.5, 1.0)})
    assert settings.pair.still_interval_s == (0.5, 1.0)
    assert comparator_node_settings({}).pair.still_interval_s == (0.0, 0.5)  # on by default, as replay's bias
    assert comparator_node_settings({"remove_still_bias": False}).pair.still_interval_s is None


def test_sensor_names_must_be_able_to_stand_in_topic_names():
    # a name becomes part of hvtir/imu/<name>/data_raw; rclpy would refuse 'line-e' with a traceback
    with pytest.raises(ConfigError, match="cannot stand in a ROS topic name"):
        imu_node_settings({"sensors": ("gripper", "line-e")})
    with pytest.raises(ConfigError, match="cannot stand in a ROS topic name"):
        comparator_node_settings({"pairs": ("9th:gripper_e",), "mountings": ("+z",)})
    assert imu_node_settings({"sensors": ("gripper_1",)}).sensors[0].name == "gripper_1"


@pytest.mark.parametrize("frame", ["", "/gripper_imu_link", "gripper imu"])
def test_a_frame_id_tf2_cannot_take_is_refused(frame):
    """An empty frame_id was published (REP 145 wants one), and /tf_static carried a child frame '' tf2 drops."""
    with pytest.raises(ConfigError, match="no tf2 frame id"):
        imu_node_settings({"gripper.frame_id": frame})
    with pytest.raises(ConfigError, match="no tf2 frame id"):
        model_node_settings({"imu_frames": (frame, *(f"imu_{i}" for i in range(1, len(MODEL_POINTS))))})
    assert imu_node_settings({"gripper.frame_id": "r1/gripper_imu"}).sensors[0].frame_id == "r1/gripper_imu"


def test_imu_sensors_get_distinct_default_addresses_and_collisions_are_refused():
    settings = imu_node_settings({})
    places = [(s.bus, s.address) for s in settings.sensors]
    assert places == [(1, 0x68), (1, 0x69), (2, 0x68)]
    with pytest.raises(ConfigError, match="already in use"):
        imu_node_settings({"line_e.address": 0x68})
    with pytest.raises(ConfigError, match="sample_rate_hz 333"):
        imu_node_settings({"gripper.sample_rate_hz": 333.0})
    assert "one of" in sensor_specs("x").specs["x.accel_range_g"].reason_to_reject(3)


def test_polls_too_slow_for_a_sensors_fifo_are_refused_naming_the_rate_that_would_do():
    """The FIFO must hold two periods. Gyro in it halves its span (85 ms at 1 kHz): 10 Hz polls lost
    every sample, silently."""
    assert imu_node_settings({"poll_rate_hz": 12.0}).poll_period_s == pytest.approx(1 / 12)  # accel only: 170 ms
    with pytest.raises(ConfigError, match=r"sensor gripper: .*\(accel at 1000 Hz\) holds 170 ms.*11\.8 Hz or more"):
        imu_node_settings({"poll_rate_hz": 10.0})
    with pytest.raises(ConfigError, match=r"sensor gripper: .*accel and gyro.*85 ms.*23\.\d Hz or more"):
        imu_node_settings({"poll_rate_hz": 12.0, "publish_gyro": True})
    assert imu_node_settings({"poll_rate_hz": 25.0, "publish_gyro": True}).poll_period_s == 0.04
    assert imu_node_settings({"poll_rate_hz": 12.0, "publish_gyro": True, "gripper.sample_rate_hz": 500.0,
                              "line_e.sample_rate_hz": 500.0, "line_f.sample_rate_hz": 500.0})  # a slower chip


@pytest.mark.parametrize(
    "node, specs, settings",
    [
        ("model_node", MODEL_NODE, model_node_settings),
        ("comparator_node", COMPARATOR_NODE, comparator_node_settings),
        ("rotor_profile", ROTOR_PROFILE_NODE, rotor_profile_settings),
    ],
)
def test_example_params_files_are_valid(node, specs, settings):
    document = yaml.safe_load((PARAMS_DIR / f"{node}.yaml").read_text())
    # keyed /**, so that a node in a namespace (/robot1/model_node) gets them too
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in document["/**"]["ros__parameters"].items()}
    assert set(values) == set(specs.specs)  # the file shows every parameter
    settings(values)


def _flatten(prefix: str, tree: dict) -> dict:
    flat = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(_flatten(f"{name}.", value))
        else:
            flat[name] = tuple(value) if isinstance(value, list) else value
    return flat


def test_example_imu_params_file_is_valid():
    document = yaml.safe_load((PARAMS_DIR / "imu_node.yaml").read_text())
    values = _flatten("", document["/**"]["ros__parameters"])
    expected = set(IMU_NODE.specs)
    for index, name in enumerate(values["sensors"]):
        expected |= set(sensor_specs(name, index).specs)
    assert set(values) == expected
    assert len(imu_node_settings(values).sensors) == 3


def test_the_virtual_imu_choices_are_the_models_acceleration_sites():
    structure = build_structure(load_config(shipped_config("hvtir_lab.yaml")))
    assert MODEL_POINTS == tuple(probe.name for probe in structure.accelerations)


@pytest.mark.parametrize("key", ["/**", "imu_node", "/imu_node", "/robot1/imu_node"])
def test_an_imu_params_file_is_read_under_any_key_rcl_gives_the_node(tmp_path, key):
    path = tmp_path / "imu_node.yaml"
    path.write_text(yaml.safe_dump({key: {"ros__parameters": {"poll_rate_hz": 50.0}}}))
    assert imu_node_settings_from_file(path).poll_period_s == pytest.approx(0.02)


@pytest.mark.parametrize("document", [{"model_node": {"ros__parameters": {}}}, {"/**": {"parameters": {}}}, [1]])
def test_an_imu_params_file_without_its_block_is_one_clear_error(tmp_path, document):
    path = tmp_path / "imu_node.yaml"
    path.write_text(yaml.safe_dump(document))
    with pytest.raises(ConfigError, match="ros__parameters"):
        imu_node_settings_from_file(path)


def test_a_parameter_name_nearly_declared_is_taken_for_a_typo():
    """comand_timeout_s in a params file ran model_node on its default without a word."""
    declared = ["command_timeout_s", "dt_s", "use_sim_time", "gripper.frame_id"]
    given = ["comand_timeout_s", "dt_s", "gripper.frme_id", "sliding_window_s", "sensors",
             "line_f.frame_id"]  # a sensor taken out of sensors, its block kept
    assert misspelled(given, declared) == {"comand_timeout_s": "command_timeout_s",
                                           "gripper.frme_id": "gripper.frame_id"}  # another node's pass


def test_a_checks_rule_is_said_where_ros2_param_describe_shows_it():
    """describe showed 'Read only: true' alone for accel_range_g, which refuses 3 as not one of 2, 4, 8, 16."""
    specs = sensor_specs("x").specs
    assert specs["x.accel_range_g"].rule == "one of [2, 4, 8, 16]"
    assert specs["x.mounting"].rule.startswith("an up axis") and specs["x.frame_id"].rule.startswith("tf2 frame ids")
    assert specs["x.bus"].rule is None  # bounds, no check


def _shipped_values(node: str, overlay: Path | None = None) -> dict:
    """A node's values from its shipped params file, and from ``overlay``'s block for it (keyed /**/<node>) on top."""
    values = _flatten("", yaml.safe_load((PARAMS_DIR / f"{node}.yaml").read_text())["/**"]["ros__parameters"])
    if overlay is not None:
        block = yaml.safe_load(overlay.read_text()).get(f"/**/{node}", {"ros__parameters": {}})
        values.update(_flatten("", block["ros__parameters"]))
    return values


@pytest.mark.parametrize("overlay", [None, PARAMS_DIR / "low_rate.yaml"])
def test_the_sample_rate_timers_share_the_model_ticks_wake_ups(overlay):
    # runtime.align_timers starts them in phase: a period that is a multiple of the model's
    # tick wakes the executor only when the tick does
    tick_s = model_node_settings(_shipped_values("model_node", overlay)).tick_period_s
    others = {
        "comparator drain": comparator_node_settings(_shipped_values("comparator_node", overlay)).drain_period_s,
        "observer tick": observer_node_settings(_shipped_values("observer_node", overlay)).tick_period_s,
        "rotor profile": 1.0 / _shipped_values("rotor_profile", overlay)["rate_hz"],
    }
    for name, period_s in others.items():
        assert period_s / tick_s == pytest.approx(round(period_s / tick_s)) and period_s >= tick_s, name


def test_the_low_rate_overlay_names_each_node_and_only_its_parameters():
    document = yaml.safe_load((PARAMS_DIR / "low_rate.yaml").read_text())
    specs = {"model_node": MODEL_NODE, "imu_node": IMU_NODE, "comparator_node": COMPARATOR_NODE}
    assert set(document) == {f"/**/{node}" for node in specs}
    for node, node_specs in specs.items():
        overrides = document[f"/**/{node}"]["ros__parameters"]
        assert set(overrides) <= set(node_specs.specs), node
        assert any(overrides[k] != node_specs.specs[k].default for k in overrides), node


def test_a_drain_period_that_would_overrun_a_readers_history_is_refused():
    per_sample = {"take_batches": False}
    assert comparator_node_settings({**per_sample, "drain_period_s": 0.02}).drain_period_s == 0.02
    with pytest.raises(ConfigError, match=r"drain_period_s 0\.05 s with 3 pairs .*0\.15 s.*180 messages"):
        comparator_node_settings({**per_sample, "drain_period_s": 0.05})
    assert comparator_node_settings({**per_sample, "drain_period_s": 0.05, "pairs": ["gripper:gripper_e"],
                                     "mountings": ["+z"]}).drain_period_s == 0.05
    assert comparator_node_settings({"drain_period_s": 0.05}).drain_period_s == 0.05  # batches: 5-20 samples each
