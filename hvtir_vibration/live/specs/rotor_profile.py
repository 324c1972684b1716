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

"""rotor_profile's parameters and the settings they make."""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from hvtir_vibration.live.params import ParamSpec, ParamSpecs, Value, integer, number
from hvtir_vibration.live.rotor_profile import ProfileClock
from hvtir_vibration.live.specs.common import MODEL_CONFIG, model_config_path


ROTOR_PROFILE_NODE = ParamSpecs(
    [
        ParamSpec("profile", "landing", "'landing' (MODEL.md §6) or a CSV file time_s,rotor_a..rotor_d (s, rad/s)"),
        MODEL_CONFIG,
        ParamSpec("rate_hz", 100.0, "command publish rate (Hz)", bounds=(1.0, 1000.0)),
        ParamSpec("start_delay_s", 2.0, "hover this long before the profile starts (s)", bounds=(0.0, 3600.0)),
        ParamSpec("wait_for_subscribers", 0,
                  "hover until this many subscriptions to the command topic are matched, then start the delay",
                  bounds=(0, 64)),
        ParamSpec("loop", False, "restart the profile at its end instead of holding the last command"),
        ParamSpec("hold_s", 0.5, "landing profile: hover time before the ramp (s)", bounds=(0.0, 600.0)),
        ParamSpec("ramp_s", 2.0, "landing profile: lift ramp-down time (s)", bounds=(0.01, 600.0)),
        ParamSpec("stopped_s", 1.5, "landing profile: time with rotors stopped (s)", bounds=(0.0, 600.0)),
    ]
)


@dataclass(frozen=True)
class RotorProfileSettings:
    profile: str
    config_path: Path
    period_s: float
    clock: ProfileClock
    wait_for_subscribers: int
    hold_s: float
    ramp_s: float
    stopped_s: float


def rotor_profile_settings(values: Mapping[str, Value]) -> RotorProfileSettings:
    v = ROTOR_PROFILE_NODE.validated(values)
    return RotorProfileSettings(
        profile=str(v["profile"]),
        config_path=model_config_path(str(v["model_config"])),
        period_s=1.0 / number(v["rate_hz"]),
        clock=ProfileClock(number(v["start_delay_s"]), bool(v["loop"])),
        wait_for_subscribers=integer(v["wait_for_subscribers"]),
        hold_s=number(v["hold_s"]),
        ramp_s=number(v["ramp_s"]),
        stopped_s=number(v["stopped_s"]),
    )
