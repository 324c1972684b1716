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

"""Health building blocks: freshness, rates, severity."""
import pytest

from hvtir_vibration.live.health import FreshnessMonitor, Level, RateMeter, worst

S = 1_000_000_000


def test_freshness():
    monitor = FreshnessMonitor(0.5)
    assert monitor.is_stale(10 * S) and monitor.age_s(10 * S) is None
    monitor.mark(10 * S)
    assert not monitor.is_stale(10 * S + S // 2)
    assert monitor.is_stale(10 * S + S // 2 + 1)
    monitor.restart()
    assert monitor.is_stale(10 * S) and monitor.received == 1


def test_rate_over_the_window():
    meter = RateMeter(window_s=2.0)
    for k in range(400):
        meter.add(k * S // 100, 10)  # 100 calls/s of 10 samples
    assert meter.rate_hz(4 * S) == pytest.approx(1000.0, rel=0.01)
    assert meter.rate_hz(10 * S) == 0.0


def test_worst_level():
    assert worst([Level.OK, Level.WARN]) is Level.WARN
    assert worst([Level.ERROR, Level.STALE]) is Level.STALE
    assert worst([]) is Level.OK
