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

"""Model config loading: every bad value is one ConfigError naming the key (MODEL.md 1-4)."""
import copy
import functools
import math
import re
from pathlib import Path

import pytest
import yaml

from hvtir_vibration.errors import ConfigError
from hvtir_vibration.model import config_from_dict, load_config
from hvtir_vibration.paths import shipped_config

CONFIG_DIR = Path(__file__).resolve().parents[1] / "config"


@pytest.fixture(scope="module")
def lab_data():
    return yaml.safe_load((CONFIG_DIR / "hvtir_lab.yaml").read_text(encoding="utf-8"))


DELETE = object()


def with_value(data, dotted, value):
    """A deep copy of ``data`` with the key at ``dotted`` set (or removed if value is DELETE)."""
    data = copy.deepcopy(data)
    *parents, leaf = dotted.split(".")
    node = data
    for key in parents:
        node = node[key]
    if value is DELETE:
        del node[leaf]
    else:
        node[leaf] = value
    return data


def test_shipped_configs_hold_the_paper_values():
    lab = load_config(CONFIG_DIR / "hvtir_lab.yaml")
    field = load_config(CONFIG_DIR / "hvtir_field.yaml")
    assert lab.robot.total_mass == pytest.approx(12.8)
    assert lab.robot.body.tilt_inertia == pytest.approx(6.8 * (0.32**2 + 0.12**2) / 12)
    assert lab.line.segment_length == 1.0 and field.line.segment_length == 1.0
    assert lab.line.contact_positions == (1.0, 2.0)
    assert field.line.contact_positions == (49.5, 50.5)
    # Hover speed from F = C_F rho n^2 D^4 at 31.85 N, rho at 15 degC: MODEL.md says ~174.4 rad/s.
    rho = 1.293 * 273.0 / 288.0
    n = math.sqrt(31.85 / (0.1 * rho * 0.762**4))
    assert lab.rotors.hover_speed == pytest.approx(2 * math.pi * n, rel=1e-12)
    assert lab.rotors.hover_speed == pytest.approx(174.4, abs=0.05)


@pytest.mark.parametrize(
    ("dotted", "value", "message"),
    [
        ("colour", "red", "unknown key 'colour'"),
        ("robot.body.colour", "red", "unknown key 'robot.body.colour'"),
        ("robot.body.mass", DELETE, "missing key 'robot.body.mass'"),
        ("line", DELETE, "missing key 'line'"),
        ("robot.body.mass", 0.0, "robot.body.mass: must be positive"),
        ("robot.gripper.mass", -1.2, "robot.gripper.mass: must be positive"),
        ("contact.stiffness", 0, "contact.stiffness: must be positive"),
        ("line.segment_stiffness", -416330.0, "line.segment_stiffness: must be positive"),
        ("robot.rotor_arm.damping", -1.0, "robot.rotor_arm.damping: must not be negative"),
        ("line.contact_positions", [0.0, 2.0], "gripper e at 0.0 m lies outside the span"),
        ("line.contact_positions", [1.0, 3.5], "gripper f at 3.5 m lies outside the span"),
        ("line.contact_positions", [2.0, 1.0], "gripper e must come before gripper f"),
        ("line.contact_positions", [1.0], "line.contact_positions: expected 2 values"),
        ("line.segments", 1, "line.segments: must be at least 2"),
        ("line.segments", 2.5, "line.segments: expected an integer"),
        ("rotors.hover_lift", math.nan, "rotors.hover_lift: must be finite"),
        ("rotors.hover_lift", math.inf, "rotors.hover_lift: must be finite"),
        ("gravity", 10 ** 400, "gravity: must be finite, got 1000"),  # a float overflows: OverflowError
        ("robot.body", {1: 2, "foo": 3}, "unknown key 'robot.body.1'"),  # a number against text: TypeError
        ("rotors.unbalance_phases", [0.0, 0.0, math.nan, 0.0], "rotors.unbalance_phases[2]: must be finite"),
        ("robot.rotor_component.stiffness", "8.6e6", "'8.6e6' is text, not a number"),
        ("robot.rotor_component.stiffness", "stiff", "expected a number, got 'stiff'"),
        ("robot.rotor_component.damping", True, "expected a number, got True"),
        ("robot", None, "robot: expected a mapping"),
    ],
)
def test_bad_values_name_the_key(lab_data, dotted, value, message):
    if isinstance(value, dict):  # keys added to the section, not put in its place
        value = {**functools.reduce(lambda d, k: d[k], dotted.split("."), lab_data), **value}
    with pytest.raises(ConfigError, match=re.escape(message)):
        config_from_dict(with_value(lab_data, dotted, value))


@pytest.mark.parametrize(
    ("written", "message"),
    [
        # PyYAML (YAML 1.1) needs a dot and a signed exponent to read a float.
        (("8.6e+6", "8.6e6"), r"robot\.rotor_component\.stiffness: '8\.6e6' is text"),
        (("gravity: 9.81", "gravity: .nan"), r"gravity: must be finite"),
    ],
)
def test_yaml_text_is_checked_as_written(tmp_path, written, message):
    text = (CONFIG_DIR / "hvtir_lab.yaml").read_text(encoding="utf-8")
    path = tmp_path / "edited.yaml"
    path.write_text(text.replace(*written), encoding="utf-8")
    with pytest.raises(ConfigError, match=message):
        load_config(path)


def test_missing_file_is_named(tmp_path):
    path = tmp_path / "absent.yaml"
    with pytest.raises(ConfigError, match=rf"cannot read model config {re.escape(str(path))}"):
        load_config(path)


def test_directory_is_unreadable(tmp_path):
    with pytest.raises(ConfigError, match="cannot read model config"):
        load_config(tmp_path)


def test_broken_yaml_is_named(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("gravity: [9.81\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_config(path)


def test_a_line_of_more_segments_than_the_model_can_hold_is_refused(tmp_path):
    """100 000 asked for 75 GB; 400 digits raised OverflowError with a traceback (a review's finding)."""
    text = shipped_config("hvtir_lab.yaml").read_text(encoding="utf-8")
    for segments in ("100000", "1" + "0" * 400):
        path = tmp_path / "many.yaml"
        path.write_text(re.sub(r"segments: \d+", f"segments: {segments}", text), encoding="utf-8")
        with pytest.raises(ConfigError, match="line.segments: must be at most 1000"):
            load_config(path)


def test_a_key_given_twice_is_refused(tmp_path):
    text = shipped_config("hvtir_lab.yaml").read_text(encoding="utf-8")
    path = tmp_path / "twice.yaml"
    path.write_text(text.replace("line:\n", "line:\n  segments: 4\n", 1), encoding="utf-8")
    with pytest.raises(ConfigError, match="the key 'segments' is given twice"):
        load_config(path)


def test_a_config_out_of_any_physical_range_is_refused_when_the_model_is_built(tmp_path):
    """A damping of 1e300 passed every check and the model's samples were NaN: replay blamed the
    signals ("a constant or all-nan signal"), not the config (a review's finding)."""
    from hvtir_vibration.model import VibrationModel

    text = shipped_config("hvtir_lab.yaml").read_text(encoding="utf-8")
    path = tmp_path / "wild.yaml"
    assert text.count("  damping: 46.0 ") == 1  # the contact's
    path.write_text(text.replace("  damping: 46.0 ", "  damping: 1.0e+300 "), encoding="utf-8")
    config = load_config(path)
    assert config.contact.damping == 1e300
    with pytest.raises(ConfigError, match="cannot be stepped at dt = 0.001 s.*a mass near 0, or a stiffness"):
        VibrationModel(config)
