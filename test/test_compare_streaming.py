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

"""The streaming comparator gives the batch numbers, whatever the chunking."""
import dataclasses
import math

import numpy as np
import pytest

from hvtir_vibration.compare import CompareError, StreamingComparator, pair_metrics

RATE_HZ = 1000.0


def synthetic_pair(n, seed):
    """Synthetic aligned samples at 1 kHz with a few non-finite values on each side."""
    rng = np.random.default_rng(seed)
    t = 0.5 + np.arange(n) / RATE_HZ
    pred = np.sin(2 * np.pi * 9.0 * t) * np.exp(-t) + 0.1 * rng.normal(size=n)
    meas = 1.2 * pred + 0.2 * rng.normal(size=n)
    pred[rng.choice(n, 5, replace=False)] = np.nan
    meas[rng.choice(n, 5, replace=False)] = np.inf
    return t, pred, meas


def random_chunks(n, rng):
    cuts = np.sort(rng.choice(np.arange(1, n), size=rng.integers(1, 60), replace=False))
    return np.split(np.arange(n), cuts)


def assert_same(a, b):
    for field in dataclasses.fields(a):
        x, y = getattr(a, field.name), getattr(b, field.name)
        assert (math.isnan(x) and math.isnan(y)) or x == pytest.approx(y, rel=1e-12, abs=1e-12), field.name


@pytest.mark.parametrize("seed", range(5))
def test_sliding_window_equals_batch_over_random_chunkings(seed):
    t, pred, meas = synthetic_pair(3000, seed)
    streaming = StreamingComparator(1.75, RATE_HZ, lag_s=0.003)
    for chunk in random_chunks(t.size, np.random.default_rng(100 + seed)):
        streaming.push(t[chunk], pred[chunk], meas[chunk])
    inside = t >= t[-1] - 1.75
    batch = pair_metrics(pred[inside], meas[inside], t[inside], lag_s=0.003)
    assert_same(streaming.sliding_metrics(), batch)
    assert streaming.skipped == int(np.count_nonzero(~(np.isfinite(pred) & np.isfinite(meas))))


def test_sliding_window_equals_batch_on_the_last_w_seconds_sample_by_sample():
    t, pred, meas = synthetic_pair(1200, 7)
    window_s = 0.3
    streaming = StreamingComparator(window_s, RATE_HZ)
    for i in range(t.size):
        streaming.push(t[i], pred[i], meas[i])
        if i % 97 == 96:
            last = t >= t[i] - window_s
            last[i + 1 :] = False
            assert_same(streaming.sliding_metrics(), pair_metrics(pred[last], meas[last], t[last]))
    assert streaming.overrun == 0
    assert streaming.sliding_metrics().n + streaming.sliding_metrics().skipped == 301


def test_sliding_window_in_chunks_larger_than_the_ring():
    t, pred, meas = synthetic_pair(2000, 8)
    streaming = StreamingComparator(0.1, RATE_HZ)
    streaming.push(t[:1500], pred[:1500], meas[:1500])
    streaming.push(t[1500:], pred[1500:], meas[1500:])
    last = t >= t[-1] - 0.1
    assert_same(streaming.sliding_metrics(), pair_metrics(pred[last], meas[last], t[last]))
    assert streaming.overrun == 0


# A ring of 101 samples (0.1 s at 1 kHz) fed 400 samples at 2 kHz: fed in small chunks,
# every sample after the first 101 pushes out one that is still inside its window
# (400 - 101 = 299); fed at once, only the last 0.1 s (201 samples) was ever due, 100 lost.
@pytest.mark.parametrize(("chunk", "lost"), [(1, 299), (7, 299), (400, 100)])
def test_samples_faster_than_the_configured_rate_are_counted_as_overrun(chunk, lost):
    t = np.arange(400) / 2000.0
    streaming = StreamingComparator(0.1, RATE_HZ)
    for i in range(0, t.size, chunk):
        streaming.push(t[i : i + chunk], np.sin(t[i : i + chunk]), np.cos(t[i : i + chunk]))
    metrics = streaming.sliding_metrics()
    assert metrics.n == 101 and streaming.overrun == lost
    assert metrics.t0_s > t[-1] - 0.1  # the window honestly starts later than asked


def test_stamps_must_keep_increasing_across_pushes():
    streaming = StreamingComparator(1.0, RATE_HZ)
    streaming.push(np.array([0.0, 0.001]), np.zeros(2), np.zeros(2))
    with pytest.raises(CompareError, match="does not follow"):
        streaming.push(0.001, 0.0, 0.0)


def test_an_empty_window_raises():
    streaming = StreamingComparator(1.0, RATE_HZ)
    with pytest.raises(CompareError, match="sliding window has no samples"):
        streaming.sliding_metrics()
    streaming.push(np.array([0.0, 0.001, 0.002]), np.zeros(3), np.ones(3))
    assert streaming.sliding_metrics().n == 3


def test_the_sliding_window_never_reaches_back_past_its_length_as_its_ring_wraps():
    """Uneven chunks with gaps into a ring of 11: the samples the ring drops are the window's oldest."""
    rng = np.random.default_rng(0)
    comparator = StreamingComparator(0.010, 1000.0)
    t = 0.0
    for _ in range(200):
        n, gap = int(rng.integers(1, 5)), float(rng.choice([0.001, 0.004]))
        stamps = t + gap * np.arange(1, n + 1)
        t = stamps[-1]
        comparator.push(stamps, rng.normal(size=n), rng.normal(size=n))
        assert comparator.sliding_metrics().t0_s >= t - 0.010 - 1e-12
