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

"""Model behaviours that were found broken; each test states what a correct model must do."""
from pathlib import Path

import numpy as np
import pytest
import yaml

from hvtir_vibration.errors import ConfigError
from hvtir_vibration.model import HeldSpeeds, VibrationModel, config_from_dict, load_config
from hvtir_vibration.model.structure import contact_switch

CONFIG_DIR = Path(__file__).resolve().parents[1] / "config"
DT = 1e-3


@pytest.fixture(scope="module")
def lab():
    return load_config(CONFIG_DIR / "hvtir_lab.yaml")


def test_advance_to_before_the_next_grid_sample_returns_no_samples(lab):
    # A live timer may tick twice within one dt; the second call has nothing to emit.
    model = VibrationModel(lab, dt=DT)
    held = HeldSpeeds(model.hover_speeds)
    model.advance_to(3 * DT, held)
    samples = model.advance_to(3.5 * DT, held)
    assert len(samples) == 0
    assert samples.outputs.shape == (0, len(model.output_names))
    assert len(model.advance_to(4 * DT, held)) == 1


def test_grid_time_at_ros_epoch_counts_as_on_the_grid(lab):
    # ROS stamps are ~1.7e9 s; t_end = start + k dt must give k steps, not k - 1.
    start = 1.7e9
    model = VibrationModel(lab, dt=DT, start_time_s=start)
    late = [k for k in range(1, 200) if model.steps_until(start + k * DT) != k]
    assert late == []


def test_non_utf8_file_is_a_config_error(tmp_path):
    path = tmp_path / "binary.yaml"
    path.write_bytes(b"\xff\xfe\x00 not text")
    with pytest.raises(ConfigError, match="cannot read model config"):
        load_config(path)


def test_air_temperature_at_the_formula_pole_is_refused():
    data = yaml.safe_load((CONFIG_DIR / "hvtir_lab.yaml").read_text(encoding="utf-8"))
    data["rotors"]["air_temperature"] = -273.0  # rho = rho0 * 273 / (273 + T): division by 0
    with pytest.raises(ConfigError, match="rotors.air_temperature"):
        config_from_dict(data)


def test_robot_hanging_from_one_gripper_has_a_bounded_equilibrium(lab):
    # Gripper f open: the robot hangs from e and gravity restores its pitch like a pendulum;
    # it must not return a state of ~1e9 m / rad from a numerically singular K.
    model = VibrationModel(lab, engaged=frozenset({contact_switch("e")}))
    assert np.abs(model.state).max() < 1.0


def test_one_gripper_open_at_hover_stays_small_angle(lab):
    model = VibrationModel(lab, dt=DT)
    model.set_contact("f", False)
    model.advance(3000, HeldSpeeds(model.hover_speeds))
    names = [dof.name for dof in model.structure.dofs]
    tilts = model.state[[names.index("body_tilt_x"), names.index("body_tilt_y")]]
    assert np.abs(tilts).max() < 0.1  # rad: the model is linear in small angles
