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

"""Pairing predicted (grid) and measured (sensor stamps) samples: interpolation, waiting, counting."""
import dataclasses
import math

import numpy as np
import pytest

from hvtir_vibration.compare import Comparator, MeasuredVibration, Series, steady_hover
from hvtir_vibration.live.pairing import CommandHistory, LivePair, PairSettings, metric_labels, metric_values
from hvtir_vibration.mounting import Mounting

G = 9.81
T0 = 1_700_000_000_000_000_000
MS = 1_000_000


def vibration(t_s):
    return 0.5 * np.sin(2 * np.pi * 12.0 * t_s) + 0.2 * np.sin(2 * np.pi * 31.0 * t_s)


def as_accel(v):
    """Vertical vibration -> specific force of a +z-up sensor."""
    return np.column_stack([np.zeros_like(v), np.zeros_like(v), v + G])


def make_pair(**settings):
    return LivePair("gripper", MeasuredVibration(Mounting.up_axis("+z"), gravity_mps2=G), PairSettings(**settings))


def grid(n, start=0):
    return T0 + (start + np.arange(n)) * MS


def test_measured_waits_for_the_prediction_and_is_interpolated_at_its_stamps():
    pair = make_pair()
    meas_ns = T0 + 300_000 + np.arange(400) * MS  # 0.3 ms off the grid, within max_wait_s
    pair.add_measured(meas_ns, as_accel(vibration((meas_ns - T0) / 1e9)))
    assert pair.drain() == 0  # no prediction yet: nothing paired, nothing lost
    pred_ns = grid(402)
    pair.add_predicted(pred_ns, as_accel(vibration((pred_ns - T0) / 1e9)))
    assert pair.drain() == 400
    m = pair.comparator.sliding_metrics()
    assert m.n == 400
    assert m.rmse < 2e-3  # linear interpolation error of a 31 Hz tone on a 1 ms grid
    assert m.pearson_r > 0.9999
    assert pair.counters.timed_out == pair.counters.before_prediction == 0


def test_partial_coverage_pairs_what_is_covered_and_keeps_the_rest():
    pair = make_pair()
    meas_ns = T0 + 500_000 + np.arange(100) * MS
    pair.add_measured(meas_ns, as_accel(np.zeros(100)))
    pair.add_predicted(grid(51), as_accel(np.zeros(51)))
    assert pair.drain() == 50  # measured stamps up to 49.5 ms; the rest waits
    pair.add_predicted(grid(49, start=51), as_accel(np.zeros(49)))
    assert pair.drain() == 49  # the last one (99.5 ms) is beyond the prediction
    assert pair.counters.paired == 99


def test_samples_older_than_the_prediction_are_counted_not_paired():
    pair = make_pair(history_s=0.05, max_wait_s=0.05)
    pair.add_predicted(grid(200), as_accel(np.zeros(200)))  # keeps only the last 50 ms
    pair.add_measured(grid(10, start=5) + 1, as_accel(np.zeros(10)))
    assert pair.drain() == 0
    assert pair.counters.before_prediction == 10


def test_uncovered_samples_time_out_after_max_wait():
    pair = make_pair(max_wait_s=0.1)
    pair.add_measured(grid(300), as_accel(np.zeros(300)))  # 0.3 s of measurement, no prediction
    pair.drain()
    assert pair.counters.timed_out == 199  # all but the newest 0.1 s (101 samples)
    pair.add_predicted(grid(301), as_accel(np.zeros(301)))
    assert pair.drain() == 101


def test_out_of_order_and_restarts():
    pair = make_pair()
    pair.add_measured(grid(10), as_accel(np.zeros(10)))
    pair.add_measured(grid(3), as_accel(np.zeros(3)))  # a few ms back: out of order
    assert pair.counters.out_of_order == 3
    pair.add_measured(grid(3, start=5000), as_accel(np.zeros(3)))
    pair.add_measured(grid(3), as_accel(np.zeros(3)))  # 5 s back: the bag looped
    assert pair.counters.restarts == 1
    assert pair.epoch_ns == T0


def test_lag_compensation_pairs_the_delayed_measurement_with_the_earlier_prediction():
    lag_ns = 7 * MS
    pred_ns = grid(1100)
    meas_ns = grid(1000, start=50)
    measured = as_accel(vibration((meas_ns - lag_ns - T0) / 1e9))  # the measurement lags by 7 ms
    predicted = as_accel(vibration((pred_ns - T0) / 1e9))
    results = {}
    for lag_s in (0.0, 0.007):
        pair = make_pair(lag_s=lag_s)
        pair.add_predicted(pred_ns, predicted)
        pair.add_measured(meas_ns, measured)
        pair.drain()
        results[lag_s] = pair.comparator.sliding_metrics()
    assert results[0.007].rmse < 1e-9
    assert results[0.0].rmse > 0.1
    assert results[0.007].lag_s == 0.007


def test_still_bias_is_measured_then_removed():
    pair = make_pair(still_interval_s=(0.0, 0.2))
    pred_ns = grid(1001)
    truth = np.where((pred_ns - T0) / 1e9 > 0.3, vibration((pred_ns - T0) / 1e9), 0.0)
    pair.add_predicted(pred_ns, as_accel(truth))
    pair.add_measured(pred_ns[:1000], as_accel(truth[:1000] + 0.35))  # a 0.35 m/s² bias
    pair.drain()
    assert pair.bias_mps2 == pytest.approx(0.35)
    assert pair.counters.calibrating == 201  # 0..200 ms inclusive
    m = pair.comparator.sliding_metrics()
    assert m.n == 799 and m.rmse < 1e-9


def test_the_still_bias_is_the_measurements_even_before_the_prediction_covers_it():
    """The bias belongs to the sensor: taken only from paired samples, a prediction that began
    after the still interval left it empty, and the bias raised out of the comparator's timer
    (it stopped bringup under colcon test on a loaded VM)."""
    pair = make_pair(still_interval_s=(0.0, 0.2), history_s=2.0, max_wait_s=2.0)
    meas_ns = grid(1000)
    truth = vibration((meas_ns - T0) / 1e9)
    pair.add_measured(meas_ns, as_accel(np.where(meas_ns - T0 >= 300 * MS, truth, 0.0) + 0.35))
    assert pair.drain() == 0  # no prediction yet
    pred_ns = grid(700, start=300)  # from 0.3 s on: after the still interval
    pair.add_predicted(pred_ns, as_accel(vibration((pred_ns - T0) / 1e9)))
    assert pair.drain() == 700
    assert pair.bias_mps2 == pytest.approx(0.35)
    assert pair.counters.before_prediction == 300
    assert pair.comparator.sliding_metrics().rmse < 1e-9


def test_the_still_bias_counts_samples_that_timed_out_waiting_for_the_prediction():
    """A model_node started (or found) later than max_wait_s: taken as the prediction covered them,
    the still interval's samples had timed out first and the bias was silently 0."""
    pair = make_pair(still_interval_s=(0.0, 0.2), history_s=2.0, max_wait_s=0.1)
    for start in range(0, 1000, 10):  # 10 ms bursts, drained as they come
        meas_ns = grid(10, start)
        pair.add_measured(meas_ns, as_accel(np.full(10, 0.35)))
        if start >= 500:  # the prediction from 0.5 s on
            pair.add_predicted(meas_ns, as_accel(np.zeros(10)))
        pair.drain()
    assert pair.counters.timed_out > 300
    assert pair.still_samples == 201 and pair.bias_mps2 == pytest.approx(0.35)


def test_a_still_interval_without_finite_samples_removes_no_bias_and_raises_nothing():
    pair = make_pair(still_interval_s=(0.0, 0.2))
    meas_ns = grid(500)
    accel = as_accel(np.zeros(500))
    accel[:250] = np.nan  # the sensor gave nothing usable in the interval
    pair.add_measured(meas_ns, accel)
    pair.add_predicted(grid(501), as_accel(np.zeros(501)))
    pair.drain()
    assert pair.bias_mps2 == 0.0 and pair.still_samples == 0


def reports(pair, window_ns=(T0, T0 + 99 * MS)):
    return {"sliding": pair.sliding(), "landing": pair.summarise(window_ns, None)}


def test_metric_values_follow_the_labels():
    pair = make_pair()
    labels = metric_labels()
    empty = metric_values(reports(pair))
    assert len(empty) == len(labels) and np.all(np.isnan(empty))
    pair.add_predicted(grid(101), as_accel(vibration(np.arange(101) / 1e3)))
    pair.add_measured(grid(100), as_accel(vibration(np.arange(100) / 1e3)))
    pair.drain()
    values = dict(zip(labels, metric_values(reports(pair))))
    assert values["sliding.n"] == 100 and values["landing.n"] == 100
    assert values["sliding.below_noise"] == 0.0 and values["landing.below_noise"] == 0.0
    assert math.isclose(values["sliding.rmse"], 0.0, abs_tol=1e-12)


def test_a_prediction_within_the_sensor_noise_gets_no_ratios():
    rng = np.random.default_rng(3)
    pair = make_pair(noise_stddev_mps2=0.033)
    t = np.arange(2000) / 1e3
    quiet = 1e-4 * np.sin(2 * np.pi * 27.8 * t)  # rotors stopped: the model barely moves
    pair.add_predicted(grid(2001), as_accel(np.append(quiet, 0.0)))
    pair.add_measured(grid(2000), as_accel(quiet + 0.033 * rng.normal(size=t.size)))
    pair.drain()
    report = pair.sliding()
    assert report.below_noise and report.metrics.n == 2000
    assert all(math.isnan(getattr(report.metrics, k)) for k in ("max_ratio", "iqr_ratio", "nrmse", "pearson_r"))
    assert report.metrics.rmse == pytest.approx(0.033, rel=0.1)  # how much the sensor moved is still told
    loud = make_pair(noise_stddev_mps2=0.033)
    loud.add_predicted(grid(2001), as_accel(np.append(3000 * quiet, 0.0)))
    loud.add_measured(grid(2000), as_accel(3000 * quiet + 0.033 * rng.normal(size=t.size)))
    loud.drain()
    assert not loud.sliding().below_noise and loud.sliding().metrics.pearson_r > 0.9


def test_the_landing_summary_is_replays_comparison_of_the_kept_streams():
    lag_ns = 4 * MS
    pred_ns = grid(3000)
    meas_ns = grid(2990) + 250_000
    t_pred, t_meas = (pred_ns - T0) / 1e9, (meas_ns - T0) / 1e9
    pair = make_pair(still_interval_s=(0.0, 0.2), max_lag_s=0.02, history_s=10.0)  # the sliding window's
    pair.add_predicted(pred_ns, as_accel(vibration(t_pred)))
    for chunk in np.array_split(np.arange(meas_ns.size), 37):  # bursts, as a FIFO delivers them
        pair.add_measured(meas_ns[chunk], as_accel(vibration(t_meas[chunk] - lag_ns / 1e9) + 0.2))
        pair.drain()
    window_ns = (T0 + 1000 * MS, T0 + 2500 * MS)
    assert pair.covers(window_ns[1]) and not pair.covers(T0 + 2990 * MS)
    epoch_ns = meas_ns[0]
    hover_ns = (epoch_ns + 100 * MS, epoch_ns + 900 * MS)  # the steady hover the commands show
    summary = pair.summarise(window_ns, hover_ns).metrics
    # replay's computation on the same samples, in the pair's time base (s since its first measured stamp)
    t_p, t_m = (pred_ns - epoch_ns) / 1e9, (meas_ns - epoch_ns) / 1e9
    measured = vibration(t_meas - lag_ns / 1e9) + 0.2
    bias = measured[(t_m >= 0.1) & (t_m <= 0.9)].mean()
    window_s = tuple((np.array(window_ns) - epoch_ns) / 1e9)
    expected = Comparator(window_s=window_s, max_lag_s=0.02).compare_pair(
        Series(t_p, vibration(t_pred)), Series(t_m, measured - bias))
    for field in dataclasses.fields(expected):  # the same up to the still bias's summation order
        assert getattr(summary, field.name) == pytest.approx(getattr(expected, field.name), rel=1e-9), field.name
    assert summary.lag_s == pytest.approx(0.004, abs=1e-3) and summary.rmse < 0.01


def test_a_landing_older_than_the_history_is_not_summarised():
    pair = make_pair(history_s=1.0)
    pair.add_predicted(grid(3000), as_accel(np.zeros(3000)))
    pair.add_measured(grid(3000), as_accel(np.zeros(3000)))
    report = pair.summarise((T0, T0 + 500 * MS), None)
    assert report.metrics is None and "history_s = 1 s" in report.reason


def _filled_pair(**settings):
    pair = make_pair(history_s=10.0, **settings)
    t_s = (grid(3000) - T0) / 1e9
    pair.add_predicted(grid(3000), as_accel(vibration(t_s)))
    pair.add_measured(grid(3000), as_accel(vibration(t_s)))
    pair.drain()
    return pair


def test_a_landing_window_that_ends_before_it_starts_is_reported_not_raised():
    """An unstamped stop command during a stamped hover once gave the window (stamp, 0)."""
    report = _filled_pair().summarise((T0 + 1000 * MS, 0), None)
    assert report.metrics is None and "ends at or before its start" in report.reason


def test_a_summary_the_settings_cannot_give_says_why_rather_than_raising():
    """A low-pass past the samples' Nyquist frequency is the pair's setting, found at its first landing."""
    report = _filled_pair(lowpass_hz=600.0).summarise((T0 + 1000 * MS, T0 + 2000 * MS), None)
    assert report.metrics is None and "Nyquist" in report.reason


def test_the_landing_bias_is_taken_over_the_hover_replay_finds_in_the_commands():
    """Commands at 100 Hz: a speed change at 1 s, hover from there, the deceleration from 4 s."""
    k = np.arange(500)
    speeds = np.repeat(np.where(k < 100, 150.0, np.where(k < 400, 170.0, 170.0 - (k - 400))), 4).reshape(500, 4)
    history = CommandHistory(history_s=60.0)
    for i in k:
        history.add(T0 + int(i) * 10 * MS, speeds[i])
    still = history.hover_before_ns(T0 + 399 * 10 * MS)  # from the last command at hover
    expected = steady_hover(k * 0.01, speeds, 3.99)  # as replay calls it: s since the first command
    assert still == (T0 + round(expected[0] * 1e9), T0 + round(expected[1] * 1e9))
    assert still[0] == T0 + 1100 * MS  # from the change at 1 s, settled 0.1 s
    assert history.hover_before_ns(T0 + 1150 * MS) is None  # too short a hover before it: no bias
    history.add(T0, np.full(4, 170.0))  # the clock jumped back: the old commands are no hover of the new run
    assert history.hover_before_ns(T0 + 10 * MS) is None
    for i in range(1, 60):  # the new run's own hover, at another speed from 10 ms on: settled 0.1 s after
        history.add(T0 + i * 10 * MS, np.full(4, 150.0))
    assert history.hover_before_ns(T0 + 590 * MS) == (T0 + 110 * MS, T0 + 590 * MS)  # kept, 100 ms


def test_a_gap_in_the_prediction_is_skipped_and_counted_not_bridged():
    """model_node restarted after a stall past max_catch_up_s skips a stretch of its grid: the
    measured samples there were paired with a line across it, in the sliding window and the
    landing summary alike, and counted paired; those no prediction covered before they left the
    history were dropped under no counter (a review's findings)."""
    pair = make_pair(history_s=60.0, max_lag_s=0.02)
    for k in range(0, 8000, 15):  # 8 s, a drain every 15 ms
        now = T0 + k * MS
        grid = np.arange(now - 14 * MS, now + 1, MS, dtype=np.int64)
        kept = ~((grid > T0 + 3000 * MS) & (grid < T0 + 4500 * MS))
        pair.add_predicted(grid[kept], as_accel(vibration((grid[kept] - T0) / 1e9)))
        measured = grid - MS + 400_000
        pair.add_measured(measured, as_accel(vibration((measured - T0) / 1e9)))
        pair.drain()
    sliding = pair.sliding().metrics  # the last 10 s, the gap in them: its edges alone were paired across
    assert sliding is not None and sliding.pearson_r > 0.999 and sliding.skipped > 400
    summary = pair.summarise((T0 + 2000 * MS, T0 + 6000 * MS), None).metrics
    assert summary is not None and summary.pearson_r > 0.999
    assert summary.skipped == pytest.approx(1500, abs=20) and summary.n == pytest.approx(2500, abs=20)
    c = pair.counters
    assert c.paired + c.timed_out + c.before_prediction + c.out_of_order + c.calibrating == c.measured


def test_a_landing_that_opens_before_the_first_sample_is_summarised_over_the_samples_in_it():
    """A suite started during a landing: its summary was refused as 'before the kept history',
    while replay of the same recording compares the part of the window that has samples."""
    pred_t, meas_t = T0 + np.arange(2, 2600) * MS, T0 + np.arange(5, 2600) * MS + 300_000
    pair = make_pair(max_lag_s=0.02)
    pair.add_predicted(pred_t, as_accel(vibration((pred_t - T0) / 1e9)))
    pair.add_measured(meas_t, as_accel(vibration((meas_t - T0) / 1e9)))
    live = pair.summarise((T0, T0 + 2000 * MS), None).metrics
    assert live is not None
    expected = Comparator(window_s=(0.0, 2.0), max_lag_s=0.02).compare_pair(
        Series((pred_t - T0) / 1e9, vibration((pred_t - T0) / 1e9)),
        Series((meas_t - T0) / 1e9, vibration((meas_t - T0) / 1e9)))
    assert live.n == expected.n and live.rmse == pytest.approx(expected.rmse, rel=1e-9)
    # a window older than what the history kept is another matter: its start was dropped
    pair.add_measured(meas_t + 61_000 * MS, as_accel(vibration((meas_t - T0) / 1e9)))
    assert "before the kept history" in pair.summarise((T0 + 60_000 * MS, T0 + 62_000 * MS), None).reason


def test_a_prediction_that_starts_again_earlier_pairs_the_measurement_against_its_new_run():
    """The model restarted with the clock sent back 1 s: its new samples overlap the old run's stamps."""
    pair = make_pair()
    pair.add_predicted(grid(2000), as_accel(np.full(2000, 5.0)))  # the first run, to T0 + 2 s
    new_ns = grid(1500, start=1000)
    pair.add_predicted(new_ns, as_accel(vibration((new_ns - T0) / 1e9)))
    meas_ns = T0 + 1500 * MS + 300_000 + np.arange(500) * MS
    pair.add_measured(meas_ns, as_accel(vibration((meas_ns - T0) / 1e9)))
    assert pair.drain() == 500  # the old run's 5 m/s² would give an RMSE of 5
    assert pair.comparator.sliding_metrics().rmse < 2e-3


def test_measured_samples_aged_out_of_the_history_unpaired_are_counted():
    """A measured clock that leaps 5 s ahead: the samples before it age out of a 1 s history unpaired."""
    pair = make_pair(history_s=1.0, max_wait_s=0.5)
    pair.add_measured(grid(300), as_accel(np.zeros(300)))  # no prediction for them yet
    pair.add_measured(grid(10, start=5000), as_accel(np.zeros(10)))
    pair.add_predicted(grid(20, start=5000), as_accel(np.zeros(20)))
    pair.drain()
    c = pair.counters
    assert (c.paired, c.timed_out) == (10, 300)
    assert c.paired + c.timed_out + c.before_prediction + c.out_of_order + c.calibrating == c.measured == 310
