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

"""The synthetic bag: reproducible bit for bit, small, and made as its recipe says."""
from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from hvtir_vibration import topics
from hvtir_vibration.cli import main
from hvtir_vibration.mounting import Mounting
from hvtir_vibration.paths import shipped_config
from hvtir_vibration.replay.bagio import BagReader
from hvtir_vibration.replay.samplebag import SampleBagRecipe, write_sample_bag

LAB = shipped_config("hvtir_lab.yaml")
SHORT = SampleBagRecipe(extra_hover_s=0.2, landing_hold_s=0.1, landing_ramp_s=0.2, landing_stopped_s=0.1)


def digests(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir())}


def test_same_seed_same_bytes_other_seed_other_bytes(tmp_path: Path) -> None:
    for run in ("a", "b"):
        write_sample_bag(tmp_path / run / "bag", SHORT, LAB)
    write_sample_bag(tmp_path / "c" / "bag", SampleBagRecipe(**{**SHORT.__dict__, "seed": 1}), LAB)
    assert digests(tmp_path / "a" / "bag") == digests(tmp_path / "b" / "bag")
    assert digests(tmp_path / "a" / "bag")["bag.mcap"] != digests(tmp_path / "c" / "bag")["bag.mcap"]


SHIPPED = Path(__file__).resolve().parent.parent / "bags" / "landing_synthetic"


def test_the_command_regenerates_the_shipped_bag_bit_for_bit(tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    from importlib.metadata import version

    # rosbags writes its name and version into the mcap header: another version writes other bytes
    writer = f"rosbags-{version('rosbags')}".encode()
    if writer not in (SHIPPED / "landing_synthetic.mcap").read_bytes()[:256]:
        pytest.skip(f"the shipped bag was written by another rosbags than {writer.decode()}")
    assert main(["make-sample-bag", str(tmp_path / "landing_synthetic")]) == 0
    assert digests(tmp_path / "landing_synthetic") == digests(SHIPPED)
    assert digests(SHIPPED)["landing_synthetic.mcap"] in capsys.readouterr().out


def test_shipped_sample_bag_is_small_and_marked_synthetic() -> None:
    bag = SHIPPED
    assert sum(p.stat().st_size for p in bag.iterdir()) <= 5 * 2**20
    assert "hvtir_vibration.synthetic: 'true'" in (bag / "metadata.yaml").read_text()


def test_readings_carry_the_recipe_gain_mounting_and_offset(tmp_path: Path) -> None:
    recording = write_sample_bag(tmp_path / "bag", SHORT, LAB)
    with BagReader(tmp_path / "bag") as bag:
        imus, commands = bag.read([topics.measured_imu(s.sensor) for s in SHORT.sensors],
                                  topics.ROTOR_COMMAND, topics.ROTOR_JOINTS)
    assert len(commands) == round(SHORT.duration_s * SHORT.command_rate_hz) + 1
    for sensor in SHORT.sensors:
        record = imus[topics.measured_imu(sensor.sensor)]
        t = (record.stamp_ns - SHORT.start_ns) / 1e9
        assert np.allclose(t, recording.truth_time_s + SHORT.time_offset_s, atol=1e-9)
        up = Mounting.up_axis(sensor.up).vertical(record.accel_mps2)
        # Mean vertical reading = (1 + gain) * truth mean + a bias within the datasheet's 0.08 g.
        expected = (1 + sensor.vertical_gain_error) * recording.truth_specific_force[sensor.point].mean()
        assert abs(up.mean() - expected) < 0.08 * 9.81
