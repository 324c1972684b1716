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

"""Offsets of the simulated robot's model: scale, add, and refuse what the schema refuses."""
import pytest

from hvtir_vibration.errors import ConfigError
from hvtir_vibration.model.offsets import ModelOffset, apply_offsets
from hvtir_vibration.model import load_config
from hvtir_vibration.paths import shipped_config


@pytest.fixture(scope="module")
def config():
    return load_config(shipped_config("hvtir_lab.yaml"))


def test_scale_and_add(config):
    changed = apply_offsets(config, ["contact.stiffness*=0.5", "robot.hang_depth+=0.1", "line.segments*=2"])
    assert changed.contact.stiffness == pytest.approx(config.contact.stiffness * 0.5)
    assert changed.robot.hang_depth == pytest.approx(config.robot.hang_depth + 0.1)
    assert changed.line.segments == 6 and isinstance(changed.line.segments, int)
    assert config.contact.stiffness == 35.3e6  # the original is untouched


@pytest.mark.parametrize(
    "offset, reason",
    [
        ("contact.stiffness*=-1", "must be positive"),
        ("contact.nope*=1", "no key 'contact.nope'"),
        ("line.segments*=1.5", "integer"),
        ("rotors.unbalance_phases*=2", "not a single number"),
        ("stiffness=2", "must look like"),
    ],
)
def test_bad_offsets_name_the_problem(config, offset, reason):
    with pytest.raises(ConfigError, match=reason):
        apply_offsets(config, [offset])


def test_offset_text_round_trips():
    assert str(ModelOffset.parse(" contact.damping += 4 ")) == "contact.damping+=4"


def test_offsets_are_validated_once_applied_not_on_the_way():
    """Section by section each config in between was validated: a span halved and then quadrupled
    (6 m in the end) was refused for the 1.5 m between, without the offsets' prefix."""
    lab = load_config(shipped_config("hvtir_lab.yaml"))
    assert apply_offsets(lab, ["line.span*=0.5", "line.span*=4"]).line.span == pytest.approx(2 * lab.line.span)
    with pytest.raises(ConfigError, match="the model offsets make the config invalid: rotors.air_temperature"):
        apply_offsets(lab, ["rotors.air_temperature+=-300"])
