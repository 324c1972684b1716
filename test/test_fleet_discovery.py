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

"""Which bags a replay argument names: a bag, a folder of bags, a glob."""
from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from fleet_bags import SAMPLE
from hvtir_vibration.fleet.discovery import find_bags, is_bag
from hvtir_vibration.fleet.errors import FleetError


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    shutil.copytree(SAMPLE, tmp_path / "landing_2")
    (tmp_path / "landing_1").mkdir()
    (tmp_path / "landing_1" / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    (tmp_path / "notes").mkdir()  # neither metadata.yaml nor a storage file
    (tmp_path / "notes" / "readme.txt").write_text("not a bag")
    return tmp_path


def test_a_bag_is_a_folder_with_metadata_or_storage_or_a_storage_file(folder: Path) -> None:
    assert is_bag(folder / "landing_1") and is_bag(folder / "landing_2")
    assert is_bag(folder / "landing_2" / "landing_synthetic.mcap")
    assert not is_bag(folder / "notes") and not is_bag(folder / "notes" / "readme.txt")
    assert not is_bag(folder / "missing")


def test_a_bag_is_one_bag_as_replay_always_read_it(folder: Path) -> None:
    assert find_bags(folder / "landing_2") == find_bags(str(folder / "landing_2"))
    found = find_bags(folder / "landing_2")
    assert (found.bags, found.fleet) == ((folder / "landing_2",), False)
    found = find_bags(folder / "landing_2" / "landing_synthetic.mcap")
    assert not found.fleet


def test_a_folder_of_bags_is_a_fleet_of_its_bag_folders_in_sorted_order(folder: Path) -> None:
    found = find_bags(folder)
    assert found.fleet
    assert found.bags == (folder / "landing_1", folder / "landing_2")


def test_a_glob_is_a_fleet_of_the_bags_it_matches(folder: Path) -> None:
    assert find_bags(str(folder / "landing_*")).bags == (folder / "landing_1", folder / "landing_2")
    assert find_bags(str(folder / "*")).bags == (folder / "landing_1", folder / "landing_2")
    # a storage file beside its metadata.yaml is its folder's bag: each landing once
    assert find_bags(str(folder / "**" / "*.mcap")).bags == (folder / "landing_2",)
    assert find_bags(str(folder / "**")).bags == (folder / "landing_1", folder / "landing_2")


def test_the_parts_of_a_split_recording_are_one_bag(folder: Path) -> None:
    split = folder / "split" / "rec"
    split.mkdir(parents=True)
    for n in range(3):
        shutil.copy(folder / "landing_2" / "landing_synthetic.mcap", split / f"rec_{n}.mcap")
    assert find_bags(str(folder / "split" / "*" / "*.mcap")).bags == (split,)
    bare = folder / "bare"  # landings side by side, not parts of one: each its own bag
    bare.mkdir()
    for name in ("first", "second"):
        shutil.copy(folder / "landing_2" / "landing_synthetic.mcap", bare / f"{name}.mcap")
    assert find_bags(str(bare / "*.mcap")).bags == (bare / "first.mcap", bare / "second.mcap")
    # '**' matches their folder too, which holds two landings, not one bag
    assert find_bags(str(bare / "**")).bags == (bare / "first.mcap", bare / "second.mcap")


def test_a_glob_without_a_bag_is_one_clear_error(folder: Path) -> None:
    with pytest.raises(FleetError, match=r"no rosbag2 bag matches '.*notes\*'"):
        find_bags(str(folder / "notes*"))


def test_what_is_no_bag_and_holds_none_stays_one_bag_for_replays_own_error(folder: Path) -> None:
    assert find_bags(folder / "notes").bags == (folder / "notes",)
    assert find_bags(folder / "missing").bags == (folder / "missing",)


def test_a_folder_holding_storage_files_is_itself_one_bag(folder: Path) -> None:
    (folder / "loose.db3").write_bytes(b"")
    assert find_bags(folder).bags == (folder,) and not find_bags(folder).fleet
