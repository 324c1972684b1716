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

"""Which bags a ``replay`` argument names: one bag, every bag in a folder, or every bag a glob matches.

A rosbag2 bag is a folder holding ``metadata.yaml`` or a storage file (``.mcap``, ``.db3``), or
such a file itself.  A folder of bags is searched one level down only: bags sit side by side,
and a bag's own folder is never searched for more (a glob with ``**`` reaches deeper trees).
"""
from __future__ import annotations

import glob
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from hvtir_vibration.fleet.errors import FleetError
from hvtir_vibration.replay.salvage import split_files

STORAGE_SUFFIXES = (".mcap", ".db3")


@dataclass(frozen=True)
class BagSet:
    """The bags named by one argument, in sorted order; ``fleet`` when it named a folder of bags or a glob."""

    bags: tuple[Path, ...]
    fleet: bool


def is_bag(path: Path) -> bool:
    """A rosbag2 bag folder, or a bare storage file."""
    if path.is_file():
        return path.suffix in STORAGE_SUFFIXES
    if not path.is_dir():
        return False
    return (path / "metadata.yaml").is_file() or any(
        child.is_file() and child.suffix in STORAGE_SUFFIXES for child in path.iterdir())


def _owning_bag(path: Path) -> Path:
    """The bag a matched path is: a storage file in a bag folder (beside its metadata.yaml, or a
    part of its split recording) is that folder, else itself."""
    folder = path.parent
    if path.is_file() and ((folder / "metadata.yaml").is_file() or path in split_files(folder)):
        return folder
    return path


def _distinct(bags: Iterable[Path]) -> tuple[Path, ...]:
    """``bags`` (each already its owning bag) sorted and each once, by where it is; a folder
    left out when bags inside it are there too (it holds landings side by side, not one).

    ``**`` matched a bag folder and the file in it, and ``*/*.mcap`` each part of a split
    recording: one landing counted as several, and identify scored a bag under a fit made on
    its own copy (a review's finding).
    """
    by_place = {bag.resolve(): bag for bag in bags}
    holders = {place.parent for place in by_place}
    return tuple(sorted(bag for place, bag in by_place.items() if place not in holders))


def find_bags(target: str | Path) -> BagSet:
    """The bags ``target`` names.

    A path that is a bag, or that exists but holds no bag, or does not exist and is no glob,
    is one bag as ``replay`` has always read it (replay's own errors then say what is wrong
    with it); a folder holding bags is a fleet of them; anything else is a glob pattern.
    """
    path = Path(target)
    if path.exists() or not glob.has_magic(str(target)):
        if path.is_dir() and not is_bag(path):
            bags = tuple(sorted(child for child in path.iterdir() if child.is_dir() and is_bag(child)))
            if bags:
                return BagSet(bags, fleet=True)
        return BagSet((path,), fleet=False)
    bags = _distinct(_owning_bag(Path(p)) for p in glob.glob(str(target), recursive=True) if is_bag(Path(p)))
    if not bags:
        raise FleetError(f"no rosbag2 bag matches {str(target)!r} (a folder with metadata.yaml, .mcap or .db3 "
                         "files, or such a file)")
    return BagSet(bags, fleet=True)
