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

from hvtir_vibration.live.health import FreshnessMonitor, Level, RateMeter, SinceLastReport, Status, StatusLog, worst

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


def test_a_status_is_logged_when_it_turns_bad_and_when_it_recovers_not_every_period():
    log = StatusLog(grace_s=5.0, min_interval_s=10.0)
    s = 1_000_000_000

    def at(t_s, level, message="m", name="imu_node: gripper"):
        return [(line.level, line.text) for line in log.lines(t_s * s, [Status(level, name, message)])]

    assert at(0, Level.STALE, "no samples yet") == []  # the start-up's
    assert at(4, Level.WARN, "the sliding window has no samples yet") == []
    assert at(5, Level.OK, "streaming") == []  # first seen after the start-up, and no news
    assert at(6, Level.WARN, "260 samples lost") == [(Level.WARN, "imu_node: gripper: 260 samples lost")]
    assert at(7, Level.WARN, "198 samples lost") == []  # the same level: /diagnostics has the count
    assert at(8, Level.OK, "streaming") == [(Level.OK, "imu_node: gripper: streaming")]
    assert at(9, Level.WARN, "12 samples lost") == []  # within 10 s of the last problem logged
    assert at(10, Level.OK, "streaming") == []  # nor its recovery
    assert at(11, Level.ERROR, "sensor down: EIO") == [(Level.ERROR, "imu_node: gripper: sensor down: EIO")]
    assert at(12, Level.OK, "streaming") == [(Level.OK, "imu_node: gripper: streaming")]
    assert at(13, Level.STALE, "no samples for 1 s") == []  # 2 s after the ERROR's line
    assert at(6, Level.OK, "streaming") == []  # the clock jumped back; the stale was not logged
    assert at(7, Level.STALE, "no samples for 1 s") == [  # a clock that jumped back: time enough
        (Level.STALE, "imu_node: gripper: no samples for 1 s")]
    assert at(30, Level.WARN, "uncalibrated", name="imu_node: line_e") == [
        (Level.WARN, "imu_node: line_e: uncalibrated")]  # first seen after the start-up, and bad


def test_a_problem_held_back_by_the_interval_that_lasts_is_logged_once_it_is_over():
    """WARN, OK, WARN within 10 s: the second was held back, and then, its level taken, never
    changed again: the console's last word was OK while the status stayed WARN."""
    log = StatusLog(grace_s=5.0, min_interval_s=10.0)

    def at(t_s, level):
        return [line.text for line in log.lines(t_s * S, [Status(level, "imu_node: line_e", f"{level.name} at {t_s}")])]

    assert at(0, Level.OK) == [] and at(5, Level.OK) == []
    assert at(6, Level.WARN) == ["imu_node: line_e: WARN at 6"]
    assert at(7, Level.OK) == ["imu_node: line_e: OK at 7"]
    assert [at(t, Level.WARN) for t in range(8, 16)] == [[]] * 8  # within 10 s of the last problem logged
    assert at(16, Level.WARN) == ["imu_node: line_e: WARN at 16"]
    assert [at(t, Level.WARN) for t in range(17, 40)] == [[]] * 23  # logged once: the same level since
    assert at(40, Level.OK) == ["imu_node: line_e: OK at 40"]


def test_a_count_since_the_last_report_is_what_it_grew_by_since():
    since = SinceLastReport()
    assert since.take(3) == 3 and since.take(3) == 0 and since.take(5) == 2
    assert since.take(1) == -4  # a count that started again (a sensor's new driver): no growth to report
