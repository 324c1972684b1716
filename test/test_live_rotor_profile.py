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

"""The rotor command source: landing profile timing, profile files, loop and hold."""
import math

import numpy as np
import pytest

from hvtir_vibration.errors import ConfigError
from hvtir_vibration.live.rotor_profile import ProfileClock, ProfilePlayer, load_profile
from hvtir_vibration.model import LandingProfile

S = 1_000_000_000
T0 = 1_700_000_000 * S
HOVER = 174.4


def player(delay=2.0, loop=False):
    landing = LandingProfile(HOVER)
    return ProfilePlayer(landing, landing.duration_s, ProfileClock(delay, loop))


def test_landing_plays_after_the_delay_and_holds_its_end():
    p = player(delay=2.0)
    np.testing.assert_allclose(p.speeds_at(T0), HOVER)  # the first call starts the delay
    np.testing.assert_allclose(p.speeds_at(T0 + 2 * S), HOVER)  # hold phase
    mid_ramp = T0 + int(3.5 * S)  # 1.5 s in: half way down the 2 s lift ramp
    np.testing.assert_allclose(p.speeds_at(mid_ramp), HOVER * math.sqrt(0.5))
    np.testing.assert_allclose(p.speeds_at(T0 + 10 * S), 0.0)
    assert p.finished(T0 + 10 * S) and not p.finished(T0 + 3 * S)


def test_loop_restarts_the_profile():
    p = player(delay=0.0, loop=True)
    p.speeds_at(T0)
    np.testing.assert_allclose(p.speeds_at(T0 + int(5.5 * S)), HOVER * math.sqrt(0.5))  # 4 s + 1.5 s
    assert not p.finished(T0 + 100 * S)


def test_restart_after_a_clock_jump_waits_the_delay_again():
    p = player(delay=1.0)
    p.speeds_at(T0)
    assert p.profile_time_s(T0 + 3 * S) == pytest.approx(2.0)
    p.restart()
    assert p.profile_time_s(T0) == -math.inf  # not begun: the next call begins the delay
    p.speeds_at(T0)
    assert p.profile_time_s(T0) == pytest.approx(-1.0)


def test_the_delay_begins_only_once_the_consumers_are_ready():
    p = player(delay=2.0)
    for waited_s in (0, 5, 30):  # processes of their own still finding each other: hover meanwhile
        np.testing.assert_allclose(p.speeds_at(T0 + waited_s * S, consumers_ready=False), HOVER)
        assert p.profile_time_s(T0 + waited_s * S) == -math.inf and not p.finished(T0 + waited_s * S)
    ready = T0 + 31 * S
    np.testing.assert_allclose(p.speeds_at(ready), HOVER)
    np.testing.assert_allclose(p.speeds_at(ready + int(3.5 * S)), HOVER * math.sqrt(0.5))  # 2 s + 0.5 s + 1 s
    # once begun it plays on, whatever the consumers do later
    np.testing.assert_allclose(p.speeds_at(ready + int(3.5 * S), consumers_ready=False), HOVER * math.sqrt(0.5))


def test_profile_file_is_interpolated(tmp_path):
    path = tmp_path / "profile.csv"
    path.write_text("time_s,rotor_a,rotor_b,rotor_c,rotor_d\n0,100,100,100,100\n2,0,50,100,150\n")
    track, duration = load_profile(path)
    assert duration == 2.0
    np.testing.assert_allclose(track.speeds_at(np.array([1.0]))[0], [50, 75, 100, 125])


@pytest.mark.parametrize(
    "text, reason",
    [
        ("t,a,b,c,d\n0,1,1,1,1\n", "header"),
        ("time_s,rotor_a,rotor_b,rotor_c,rotor_d\n0,1,x,1,1\n", "number"),
        ("time_s,rotor_a,rotor_b,rotor_c,rotor_d\n1,1,1,1,1\n", "first time must be 0"),
        ("time_s,rotor_a,rotor_b,rotor_c,rotor_d\n0,1,1,1,1\n1,-1,1,1,1\n", "negative"),
        ("time_s,rotor_a,rotor_b,rotor_c,rotor_d\n0,1,1,1\n", "values"),
    ],
)
def test_bad_profile_files_are_refused_with_the_reason(tmp_path, text, reason):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ConfigError, match=reason):
        load_profile(path)


def test_missing_profile_file():
    with pytest.raises(ConfigError, match="cannot read rotor profile"):
        load_profile("/nonexistent/profile.csv")


def test_binary_profile_file_is_refused(tmp_path):
    path = tmp_path / "profile.csv"
    path.write_bytes(b"\xff\xfe\x00time_s")
    with pytest.raises(ConfigError, match="not UTF-8 text"):
        load_profile(path)
