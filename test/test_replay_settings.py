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

"""Replay settings files: each mistake refused in one message naming the key, before a bag is read."""
import re
from pathlib import Path

import pytest

from hvtir_vibration.errors import ConfigError
from hvtir_vibration.replay.settings import load_settings

GOOD = """\
model:
  dt: 0.001
sensors:
  gripper: {}
"""


def settings_file(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "replay.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def test_the_good_file_loads(tmp_path):
    assert load_settings(settings_file(tmp_path, GOOD)).dt_s == 0.001


@pytest.mark.parametrize(("text", "message"), [
    # YAML keeps the last of two without a word
    (GOOD + "command_topic: a\ncommand_topic: b\n", "the key 'command_topic' is given twice"),
    # YAML reads 1e-3 as a string: "expected a finite number, got 1e-3" told the user a number was none
    (GOOD.replace("0.001", "1e-3"), re.escape("'1e-3' is text: YAML reads 8.6e6 as text: write 8.6e+6")),
    # 1e-9 s asked for 22 GB a second of model samples
    (GOOD.replace("0.001", "1.0e-9"), r"model.dt must be a time step in \[1e-05, 0.1\] s"),
    # found only after the bag was read, the model run and, with --overwrite, the earlier outputs removed
    (GOOD.replace("gripper: {}", "gripper: {point: gripper_g}"), "model point 'gripper_g' is not one of"),
    # both were the root namespace
    (GOOD + "namespace: //\n", "namespace '//': repeated '/'"),
    (GOOD + "namespace: //robot1\n", "namespace '//robot1': repeated '/'"),
    (GOOD + "namespace: false\n", "namespace: expected a ROS namespace such as /robot1, got False"),
])
def test_a_mistake_is_refused_naming_it(tmp_path, text, message):
    with pytest.raises(ConfigError, match=message):
        load_settings(settings_file(tmp_path, text))


def test_a_merge_key_overridden_is_no_repeated_key(tmp_path):
    text = GOOD.replace("model:\n  dt: 0.001", "base: &b\n  dt: 0.002\nmodel:\n  <<: *b\n  dt: 0.001")
    with pytest.raises(ConfigError, match="unknown key 'base'"):  # read whole: the merge is no repetition
        load_settings(settings_file(tmp_path, text))
