"""Pairing predicted (grid) and measured (sensor stamps) samples: interpolation, waiting, counting."""
import math

import numpy as np
import pytest

from hvtir_vibration.compare import MeasuredVibration
from hvtir_vibration.live.pairing import LivePair, PairSettings, metric_labels, metric_values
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
    m = pair.comparator.landing_metrics()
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
    pair = make_pair(prediction_history_s=0.05)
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
        results[lag_s] = pair.comparator.landing_metrics()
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
    m = pair.comparator.landing_metrics()
    assert m.n == 799 and m.rmse < 1e-9


def test_metric_values_follow_the_labels():
    pair = make_pair()
    labels = metric_labels()
    empty = metric_values(pair.metrics())
    assert len(empty) == len(labels) and np.all(np.isnan(empty))
    pair.add_predicted(grid(101), as_accel(vibration(np.arange(101) / 1e3)))
    pair.add_measured(grid(100), as_accel(vibration(np.arange(100) / 1e3)))
    pair.drain()
    values = dict(zip(labels, metric_values(pair.metrics())))
    assert values["sliding.n"] == 100 and values["landing.n"] == 100
    assert math.isclose(values["sliding.rmse"], 0.0, abs_tol=1e-12)
