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

"""Records of replayed bags kept as small JSON files named by their content key.

A re-run finds a bag's record by its key (``fleet.keys``: the bag's bytes, config, settings and
package version) and skips the bag.  Only bags that were replayed are kept: a failure is tried
again, since what failed may have been the machine (a full disk, a worker killed) and not the bag.
"""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from hvtir_vibration.fleet.record import BagRecord
from hvtir_vibration.paths import write_whole


class ResultCache:
    """``folder/<key>.json``, one per replayed bag."""

    def __init__(self, folder: Path):
        self.folder = folder

    def path(self, key: str) -> Path:
        return self.folder / f"{key}.json"

    def load(self, key: str, bag: str) -> BagRecord | None:
        """The record of ``key``, found now at ``bag``; None if there is none, or it is unreadable or
        another format's (then it is computed again and overwritten)."""
        try:
            record = BagRecord.from_dict(json.loads(self.path(key).read_text()))
        except (OSError, ValueError, KeyError, TypeError):
            return None
        if record.key != key or record.reason is not None:
            return None
        return dataclasses.replace(record, bag=bag)

    def store(self, record: BagRecord) -> None:
        """Write ``record`` whole or not at all: a run stopped while writing leaves no half file to trust."""
        self.folder.mkdir(parents=True, exist_ok=True)
        write_whole(self.path(record.key), json.dumps(record.to_dict(), indent=1, allow_nan=False) + "\n")
