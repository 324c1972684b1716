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

"""The reference landing scenario (MODEL.md section 6, paper Fig. 11).

Hover for ``hold_s``, then the lift falls linearly to zero over ``ramp_s``
(omega = omega_hover sqrt(1 - ramp), since lift goes with omega^2), then ``stopped_s`` with
the rotors stopped; grippers engaged throughout.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.errors import HvtirError
from hvtir_vibration.model.inputs import ROTOR_COUNT


@dataclass(frozen=True)
class LandingProfile:
    hover_speed_rads: float
    hold_s: float = 0.5
    ramp_s: float = 2.0
    stopped_s: float = 1.5

    def __post_init__(self) -> None:
        if not self.hover_speed_rads > 0:
            raise HvtirError(f"hover speed must be positive, got {self.hover_speed_rads} rad/s")
        # written so that NaN fails too (it passed `< 0`, and a NaN duration raised from numpy later)
        if not (self.hold_s >= 0 and self.ramp_s > 0 and self.stopped_s >= 0
                and math.isfinite(self.hold_s + self.ramp_s + self.stopped_s)):
            raise HvtirError("landing profile: hold and stopped times must be finite and >= 0 s, ramp > 0 s; got "
                             f"hold {self.hold_s!r}, ramp {self.ramp_s!r}, stopped {self.stopped_s!r}")

    @property
    def duration_s(self) -> float:
        return self.hold_s + self.ramp_s + self.stopped_s

    @property
    def ramp_window_s(self) -> tuple[float, float]:
        return self.hold_s, self.hold_s + self.ramp_s

    def lift_fraction(self, time_s: FloatArray) -> FloatArray:
        """Lift as a fraction of hover lift: 1, then linearly down to 0, then 0."""
        ramp = np.clip((np.asarray(time_s, dtype=np.float64) - self.hold_s) / self.ramp_s, 0.0, 1.0)
        return 1.0 - ramp

    def speeds_at(self, time_s: FloatArray) -> FloatArray:
        speed = self.hover_speed_rads * np.sqrt(self.lift_fraction(time_s))
        return np.repeat(speed[:, None], ROTOR_COUNT, axis=1)
