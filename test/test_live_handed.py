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

"""Samples handed over in process keep what a keep-last reader keeps, and count what they drop."""
import numpy as np

from hvtir_vibration.live.handed import HandedSamples


def _batch(first: int, count: int) -> tuple[np.ndarray, np.ndarray]:
    stamps = np.arange(first, first + count, dtype=np.int64)
    return stamps, np.column_stack([stamps, -stamps]).astype(float)


def test_everything_put_is_taken_once_in_order():
    queue = HandedSamples(depth=100)
    assert queue.take_all() is None
    queue.put(*_batch(0, 5))
    queue.put(*_batch(5, 3))
    stamps, values = queue.take_all()
    np.testing.assert_array_equal(stamps, np.arange(8))
    np.testing.assert_array_equal(values[:, 1], -np.arange(8))
    assert queue.take_all() is None
    assert queue.dropped == 0


def test_past_its_depth_the_oldest_samples_go_and_are_counted():
    queue = HandedSamples(depth=7)
    queue.put(*_batch(0, 5))
    queue.put(*_batch(5, 5))  # 3 too many: cuts into the first batch
    queue.put(*_batch(10, 6))  # drops the rest of it and one more
    stamps, values = queue.take_all()
    np.testing.assert_array_equal(stamps, np.arange(9, 16))
    np.testing.assert_array_equal(values[:, 0], np.arange(9, 16))
    assert queue.dropped == 9


def test_the_publisher_may_reuse_its_arrays():
    queue = HandedSamples(depth=10)
    stamps, values = _batch(0, 3)
    queue.put(stamps, values)
    values[:] = np.nan
    stamps[:] = -1
    taken_stamps, taken_values = queue.take_all()
    np.testing.assert_array_equal(taken_stamps, [0, 1, 2])
    assert np.all(np.isfinite(taken_values))
