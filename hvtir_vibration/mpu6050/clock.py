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

"""A hand-advanced clock for deterministic tests, dry runs and faster-than-real-time runs."""

from __future__ import annotations


class ManualClock:
    """Time (s) that moves only when told to; ``sleep`` advances it instead of waiting.

    Pass ``clock`` as the driver's and emulator's clock and ``clock.sleep`` as the driver's
    sleep: the driver's waits then cost no wall time and every run repeats exactly.
    """

    def __init__(self, start_s: float = 0.0):
        self._now_s = float(start_s)

    def __call__(self) -> float:
        return self._now_s

    def advance(self, seconds: float) -> None:
        if seconds < 0.0:
            raise ValueError(f"a clock cannot go backwards ({seconds} s)")
        self._now_s += float(seconds)

    def sleep(self, seconds: float) -> None:
        self.advance(max(0.0, float(seconds)))
