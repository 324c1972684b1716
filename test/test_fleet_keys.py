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

"""Content keys: the bag's bytes, the inputs' values and the package version, nothing else."""
from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import numpy as np
import pytest

from fleet_bags import LAB, SAMPLE
from hvtir_vibration.fleet import keys
from hvtir_vibration.model import load_config
from hvtir_vibration.paths import shipped_config
from hvtir_vibration.replay.settings import load_settings

CONFIG = load_config(LAB)
SETTINGS = load_settings(shipped_config("replay.yaml"))


@pytest.fixture
def bag(tmp_path: Path) -> Path:
    return Path(shutil.copytree(SAMPLE, tmp_path / "bag"))


def test_the_same_bytes_elsewhere_under_another_name_keep_their_key(bag: Path, tmp_path: Path) -> None:
    moved = shutil.copytree(bag, tmp_path / "elsewhere" / "renamed")
    assert keys.content_key(bag, CONFIG, SETTINGS) == keys.content_key(moved, CONFIG, SETTINGS)


def test_one_byte_of_the_bag_changes_its_key(bag: Path) -> None:
    before = keys.content_key(bag, CONFIG, SETTINGS)
    storage = bag / "landing_synthetic.mcap"
    data = bytearray(storage.read_bytes())
    data[len(data) // 2] ^= 1
    storage.write_bytes(bytes(data))
    assert keys.content_key(bag, CONFIG, SETTINGS) != before


def test_settings_config_and_version_change_the_key(bag: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    before = keys.content_key(bag, CONFIG, SETTINGS)
    assert keys.content_key(bag, CONFIG, dataclasses.replace(SETTINGS, max_lag_s=0.03)) != before
    stiffer = dataclasses.replace(CONFIG, gravity=CONFIG.gravity + 1e-12)
    assert keys.content_key(bag, stiffer, SETTINGS) != before
    monkeypatch.setattr(keys, "__version__", "0.0.0")
    assert keys.content_key(bag, CONFIG, SETTINGS) != before


def test_a_config_loaded_twice_has_one_key(bag: Path) -> None:
    assert keys.content_key(bag, load_config(LAB), SETTINGS) == keys.content_key(bag, CONFIG, SETTINGS)


def test_canonical_forms_hold_every_element_exactly() -> None:
    big = np.arange(5000.0) / 3.0  # numpy's repr would elide most of it
    assert keys.canonical(big)["values"][4321] == 4321.0 / 3.0
    assert keys.canonical((np.float64(0.1), float("nan"), Path("x"))) == [0.1, "nan", "x"]
    with pytest.raises(TypeError, match="no canonical form for object"):
        keys.canonical(object())
