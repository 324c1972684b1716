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
