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

"""Replay of a synthetic bag finds what the bag was made with (MODEL.md §8 metrics via compare).

The recipe's sensors read the lab model's points with +10 % gain on the gripper's vertical
axis, 3 ms late, through the MPU6050 noise model (≈0.027 m/s² rms after the 44 Hz DLPF).

Which metric can show the gain: in hover the vibration is the rotor unbalance, a ≈0.34 m/s²
sinusoid.  Its IQR (1.41 × amplitude) is widened by white noise only by about
(σ/A)²/2 ≈ 0.3 %, and the quartiles of ~1400 samples scatter by well under 1 %; the
structural perturbation of the recipe changes the hover IQR by < 1 %.  A tolerance of 0.03
on the IQR ratio is thus several times the expected error, yet a third of the 0.10 gain.
The max ratio cannot show it at this noise level: the peak of 1400 noisy samples is
raised by ~2-3 σ ≈ 0.06-0.08 m/s² (+15-25 %), which the test checks as such.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from hvtir_vibration.model import load_config
from hvtir_vibration.paths import shipped_config
from hvtir_vibration.replay.run import PairResult, ReplayResult, replay
from hvtir_vibration.replay.samplebag import SampleBagRecipe, write_sample_bag
from hvtir_vibration.replay.settings import load_settings

LAB = shipped_config("hvtir_lab.yaml")
RECIPE = SampleBagRecipe(extra_hover_s=1.0, landing_hold_s=0.5, landing_ramp_s=0.3, landing_stopped_s=0.1)
HOVER_WINDOW = (0.1, 1.5)


@pytest.fixture(scope="module")
def hover_result(tmp_path_factory: pytest.TempPathFactory) -> ReplayResult:
    bag = tmp_path_factory.mktemp("replay") / "bag"
    write_sample_bag(bag, RECIPE, LAB)
    settings = dataclasses.replace(load_settings(shipped_config("replay.yaml")), window_s=HOVER_WINDOW)
    return replay(bag, load_config(LAB), settings)


def by_sensor(result: ReplayResult) -> dict[str, PairResult]:
    return {p.pair.sensor: p for p in result.pairs}


def test_known_gain_shows_as_the_gripper_iqr_ratio(hover_result: ReplayResult) -> None:
    pairs = by_sensor(hover_result)
    assert pairs["gripper"].metrics.iqr_ratio == pytest.approx(0.10, abs=0.03)
    assert pairs["line_e"].metrics.iqr_ratio == pytest.approx(0.0, abs=0.03)
    assert pairs["line_f"].metrics.iqr_ratio == pytest.approx(0.0, abs=0.03)


def test_known_time_offset_is_found_on_every_pair(hover_result: ReplayResult) -> None:
    for pair in hover_result.pairs:
        assert pair.metrics.lag_s == pytest.approx(RECIPE.time_offset_s, abs=0.5e-3)
        assert pair.metrics.pearson_r > 0.95


def test_noise_raises_the_measured_peak(hover_result: ReplayResult) -> None:
    for pair in hover_result.pairs:
        gain = 1.0 + next(s.vertical_gain_error for s in RECIPE.sensors if s.sensor == pair.pair.sensor)
        assert gain * 1.0 < 1.0 + pair.metrics.max_ratio < gain * 1.45


def test_mounting_and_bias_are_removed(hover_result: ReplayResult) -> None:
    for pair in hover_result.pairs:
        t0, t1 = HOVER_WINDOW
        inside = (pair.measured.stamp_s > t0) & (pair.measured.stamp_s < t1)
        assert abs(np.mean(pair.measured.values[inside])) < 0.01


def test_model_starts_in_hover_at_the_first_command(hover_result: ReplayResult) -> None:
    assert hover_result.prediction.time_s[0] == pytest.approx(1e-3)
    assert np.allclose(hover_result.prediction.rotor_speed_rads[0], hover_result.commands.speeds_rads[0])


def test_shipped_sample_bag_shows_its_gain_and_offset() -> None:
    bag = Path(__file__).resolve().parent.parent / "bags" / "landing_synthetic"
    settings = dataclasses.replace(load_settings(shipped_config("replay.yaml")), window_s=HOVER_WINDOW)
    pairs = by_sensor(replay(bag, load_config(LAB), settings))
    assert pairs["gripper"].metrics.iqr_ratio == pytest.approx(0.10, abs=0.03)
    assert pairs["line_e"].metrics.iqr_ratio == pytest.approx(0.0, abs=0.03)
    assert all(p.metrics.lag_s == pytest.approx(0.003, abs=0.5e-3) for p in pairs.values())


def test_the_default_window_is_the_deceleration_found_in_the_commands() -> None:
    from hvtir_vibration.model import CommandTrack, LandingProfile
    from hvtir_vibration.compare import deceleration_window

    stamps = np.arange(0, 601) * 0.01  # commands at 100 Hz
    landing = LandingProfile(174.4, hold_s=1.5, ramp_s=2.0, stopped_s=2.5)
    track = CommandTrack(stamps, landing.speeds_at(stamps))
    start, end = deceleration_window(track.time_s, track.speeds_rads)
    assert start == pytest.approx(1.5) and end == pytest.approx(3.5)
    hovering = CommandTrack(stamps, np.full((stamps.size, 4), 174.4))
    assert deceleration_window(hovering.time_s, hovering.speeds_rads) is None
    slowing = CommandTrack(stamps, np.linspace(174.4, 100.0, stamps.size)[:, None].repeat(4, axis=1))
    # the rotors never stop: no landing in these commands
    assert deceleration_window(slowing.time_s, slowing.speeds_rads) is None


def test_replay_compares_the_deceleration_unless_a_window_is_set(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    write_sample_bag(bag, RECIPE, LAB)
    result = replay(bag, load_config(LAB), load_settings(shipped_config("replay.yaml")))
    hold_end = RECIPE.extra_hover_s + RECIPE.landing_hold_s
    assert result.window_s == pytest.approx((hold_end, hold_end + RECIPE.landing_ramp_s), abs=0.011)
    assert result.window_kind.startswith("the deceleration")


def test_a_low_pass_one_sensor_cannot_take_fails_that_pair_alone() -> None:
    """A 60 Hz low-pass on a 100 Hz sensor: the filter's ConfigError went past the pair's handler and
    ended the whole replay, the other sensors' results lost."""
    from hvtir_vibration.compare import Comparator
    from hvtir_vibration.model import HeldSpeeds, VibrationModel
    from hvtir_vibration.mounting import Mounting
    from hvtir_vibration.replay.bagio import ImuRecord
    from hvtir_vibration.replay.errors import ReplayError
    from hvtir_vibration.replay.run import compare_pair
    from hvtir_vibration.replay.settings import SensorPair

    lab = load_config(shipped_config("hvtir_lab.yaml"))
    model = VibrationModel(lab)
    prediction = model.advance(1000, HeldSpeeds(model.hover_speeds))
    stamps = np.arange(1, 100, dtype=np.int64) * 10_000_000  # 100 Hz
    record = ImuRecord("imu", stamps, np.tile([0.0, 0.0, 9.81], (len(stamps), 1)), 0)
    pair = SensorPair("gripper", "imu", "gripper_e", Mounting.up_axis("+z"))
    comparator = Comparator(window_s=(0.1, 0.9), lowpass_hz=60.0)
    with pytest.raises(ReplayError, match="sensor 'gripper'.*Nyquist"):
        compare_pair(pair, record, prediction, 0, comparator, None, lab.gravity)
