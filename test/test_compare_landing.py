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

"""Finding the landing (the rotors' deceleration) in the commands, command by command and in a track."""
import numpy as np
import pytest

from hvtir_vibration.compare import LandingDetector, deceleration_window, first_steady_stretch_end, steady_hover
from hvtir_vibration.compare.landing import BACK_S
from hvtir_vibration.model import LandingProfile
from hvtir_vibration.replay.run import relative_s  # as replay makes the times it gives the detector

HOVER = 174.4


def feed(detector, stamps_s, speeds):
    """The windows (s) the detector finds in commands stamped ``stamps_s`` (s), given it in ns."""
    stamps_ns = np.rint(np.asarray(stamps_s) * 1e9).astype(np.int64).tolist()
    found = [w for t, s in zip(stamps_ns, speeds) if (w := detector.on_command(t, s)) is not None]
    return [(start / 1e9, stop / 1e9) for start, stop in found]


def test_the_streaming_detector_finds_each_landing_once():
    stamps = np.arange(0, 1201) * 0.01
    profile = LandingProfile(HOVER, hold_s=1.5, ramp_s=2.0, stopped_s=2.5)
    speeds = np.vstack([profile.speeds_at(stamps[:601]), profile.speeds_at(stamps[:600])])  # two landings
    detector = LandingDetector()
    windows = feed(detector, stamps, speeds)
    assert len(windows) == 2
    assert windows[0] == pytest.approx((1.5, 3.5)) and windows[1] == pytest.approx((7.51, 9.51))
    # each landing closed: the rotors staying stopped open no third one
    assert feed(detector, stamps[-1] + 0.01 * np.arange(1, 50), np.zeros((49, 4))) == []


def test_a_dip_back_to_hover_is_no_landing():
    stamps = np.arange(0, 400) * 0.01
    mean = np.full(stamps.size, HOVER)
    mean[100:150] = 0.9 * HOVER  # slowed, then back at hover
    mean[250:] = np.linspace(HOVER, 0.0, 150)
    windows = feed(LandingDetector(), stamps, mean[:, None].repeat(4, axis=1))
    assert windows == [pytest.approx((2.50, 3.99))]  # from the last command at hover


def test_a_track_that_starts_spinning_up_uses_the_fastest_command_as_hover():
    stamps = np.arange(0, 500) * 0.01
    mean = np.concatenate([np.linspace(100.0, HOVER, 100), np.full(200, HOVER), np.linspace(HOVER, 0.0, 200)])
    assert deceleration_window(stamps, mean[:, None].repeat(4, axis=1)) == pytest.approx((3.00, 4.99))


def _profile_commands(start_s: float = 0.0):
    """Hover 0..1.5 s, a ramp down to 0 by 3.5 s, then stopped (100 Hz), from ``start_s`` on."""
    t = np.arange(0.0, 5.0, 0.01)
    mean = np.interp(t, [0.0, 1.5, 3.5, 5.0], [174.4, 174.4, 0.0, 0.0])
    keep = t >= start_s
    return t[keep], np.repeat(mean[keep, None], 4, axis=1)


def test_the_steady_hover_before_the_landing_is_found_in_the_commands():
    t, speeds = _profile_commands()
    window = deceleration_window(t, speeds)
    assert steady_hover(t, speeds, window[0]) == pytest.approx((0.1, 1.5))


def test_a_recording_that_begins_inside_the_landing_has_no_steady_hover():
    t, speeds = _profile_commands(start_s=2.0)
    window = deceleration_window(t, speeds)
    assert window is not None and steady_hover(t, speeds, window[0]) is None


def test_a_speed_change_before_the_landing_starts_the_stretch_after_it():
    t, speeds = _profile_commands()
    speeds[t < 0.6] *= 0.95  # a climb to hover speed at 0.6 s
    assert steady_hover(t, speeds, 1.5) == pytest.approx((0.7, 1.5))
    assert first_steady_stretch_end(t, speeds) == pytest.approx(0.6)


def _jittery_landing(jitter: float, climb: bool = False, rate_hz: float = 100.0, ramp_s: float = 2.0):
    """Commands at ``rate_hz``: (a climb at 1.05 x hover for 2 s,) hover, the ramp from 8 s over
    ``ramp_s``, 1 s stopped; each rotor's command ``jitter`` (a share, uniform) about its value."""
    t = np.arange(0.0, 9.0 + ramp_s, 1.0 / rate_hz)
    speeds = LandingProfile(HOVER, hold_s=8.0, ramp_s=ramp_s, stopped_s=1.0).speeds_at(t)
    if climb:
        speeds[t < 2.0] *= 1.05
    return t, speeds * (1.0 + np.random.default_rng(2).uniform(-jitter, jitter, speeds.shape))


@pytest.mark.parametrize("jitter, climb, rate_hz, ramp_s", [
    (0.01, False, 100.0, 2.0), (0.005, False, 100.0, 2.0), (0.0, True, 100.0, 2.0),
    (0.0, False, 1000.0, 20.0), (0.0, False, 500.0, 40.0), (0.01, False, 100.0, 40.0), (0.01, False, 1000.0, 4.0),
])
def test_the_landing_starts_where_the_ramp_does_whatever_came_before_it(jitter, climb, rate_hz, ramp_s):
    """Measured from the fastest command since the start, jitter of ±1 % opened the window at 5.56 s
    and a climb before the hover at 1.9 s, against the ramp's 8 s; a median over 50 commands, not
    over half a second, opened a 20 s ramp at 1 kHz 7.8 s late.  Found now within BACK_S of the
    ramp's start, plus the time the ramp takes to lose 0.1 % of hover (0.002 of the ramp: a lift
    ramp loses speed as sqrt) and, with jitter, twice the jitter's share of the 4 rotors' mean
    (±1 % a rotor: 0.6 %, 0.012 of the ramp) before a BACK_S median stays below hover."""
    t, speeds = _jittery_landing(jitter, climb, rate_hz, ramp_s)
    start, stop = deceleration_window(t, speeds)
    assert -BACK_S <= start - 8.0 <= (0.002 + 1.2 * jitter) * ramp_s + BACK_S
    assert stop == pytest.approx(8.0 + ramp_s)
    assert steady_hover(t, speeds, start) == pytest.approx((2.1 if climb else 0.1, start))


def test_a_clock_sent_back_starts_the_detector_again():
    """A looped bag: the old clock's commands stayed in the detector's spans and every later
    window was dropped at once (one landing found in three loops)."""
    stamps = np.arange(0, 601) * 0.01
    speeds = LandingProfile(HOVER, hold_s=1.5, ramp_s=2.0, stopped_s=2.5).speeds_at(stamps)
    detector = LandingDetector()
    windows = [w for _ in range(3) for w in feed(detector, stamps, speeds)]
    assert windows == [pytest.approx((1.5, 3.5))] * 3


def test_ros_time_in_ns_gives_the_window_seconds_give():
    """At stamps near 1.7e18 ns a float64 step is 256 ns, and a float span's edge rounded apart from
    replay's in s: commands on exact periods (sim time), each HOVER_S after another, fell in a
    span live and out of it offline, and the live window opened up to 0.3 s from replay's."""
    for seed in range(40):  # the old code's windows differed at 4 of these (a review's sweep: 6 of 100)
        rng = np.random.default_rng(1000 + seed)
        base = 1_700_000_000_000_000_000 + int(rng.integers(0, 10**12)) // 1_000_000 * 1_000_000
        stamps = base + np.arange(550, dtype=np.int64) * 20_000_000  # 50 Hz
        t = relative_s(stamps, int(stamps[0]))
        speeds = LandingProfile(HOVER, hold_s=8.0, ramp_s=2.0, stopped_s=1.0).speeds_at(t)
        speeds = speeds * (1 + rng.uniform(-0.01, 0.01, speeds.shape))
        detector = LandingDetector()
        live = [w for ns, v in zip(stamps.tolist(), speeds) if (w := detector.on_command(ns, v)) is not None]
        assert len(live) == 1
        assert relative_s(np.array(live[0]), int(stamps[0])).tolist() == list(deceleration_window(t, speeds))
