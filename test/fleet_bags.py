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

"""Bags for the fleet tests: the sample bag, a short synthetic landing of another seed, and junk."""
from __future__ import annotations

import shutil
from pathlib import Path

from hvtir_vibration.replay.samplebag import SampleBagRecipe, write_sample_bag

ROOT = Path(__file__).resolve().parent.parent
SAMPLE = ROOT / "bags" / "landing_synthetic"
LAB = ROOT / "config" / "hvtir_lab.yaml"
#: A short landing (1.7 s), so that a test replays it in a fraction of a second.
SHORT = SampleBagRecipe(seed=7, extra_hover_s=1.0, landing_hold_s=0.1, landing_ramp_s=0.4, landing_stopped_s=0.2)


def make_fleet(folder: Path) -> list[Path]:
    """``folder`` holding two good bags and one that is not a bag's bytes; returns them in sorted order."""
    folder.mkdir(parents=True)
    shutil.copytree(SAMPLE, folder / "a_sample")
    write_sample_bag(folder / "b_short", SHORT, LAB)
    junk = folder / "c_junk"
    junk.mkdir()
    (junk / "c_junk.mcap").write_bytes(b"not an mcap file" * 64)
    return [folder / "a_sample", folder / "b_short", junk]
