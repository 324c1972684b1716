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

"""Samples handed from a publishing node to a consumer in the same process, without DDS."""
from __future__ import annotations

import threading
from collections import deque

import numpy as np

from hvtir_vibration.arrays import FloatArray, IntArray


class HandedSamples:
    """Samples an :class:`EncodedStream` of the same process handed over, kept as a keep-last reader keeps them.

    Like the DDS reader it replaces, it keeps the last ``depth`` samples; unlike it, it
    counts what it dropped.  The publisher may hand from another thread (``imu_node``'s bus
    readers), hence the lock.  ROS-free, so that CI tests it.
    """

    def __init__(self, depth: int):
        self.depth = depth
        self.dropped = 0
        self._lock = threading.Lock()
        self._stamps: deque[IntArray] = deque()
        self._values: deque[FloatArray] = deque()
        self._count = 0

    def put(self, stamps_ns: IntArray, values: FloatArray) -> None:
        # numpy's work outside the lock: a thread that blocks on a held lock gives up the
        # interpreter and waits for it again behind the busy threads (py-spy: 4 % of bringup's
        # executor thread on take_all's lock, with the copies and concatenations inside it)
        stamps, values = np.array(stamps_ns, dtype=np.int64), np.array(values, dtype=float)
        with self._lock:
            self._put(stamps, values)

    def _put(self, stamps_ns: IntArray, values: FloatArray) -> None:
        self._stamps.append(stamps_ns)
        self._values.append(values)
        self._count += len(stamps_ns)
        while self._count > self.depth:
            excess = self._count - self.depth
            oldest = len(self._stamps[0])
            if oldest <= excess:
                self._stamps.popleft()
                self._values.popleft()
                self._count -= oldest
                self.dropped += oldest
            else:
                self._stamps[0] = self._stamps[0][excess:]
                self._values[0] = self._values[0][excess:]
                self._count -= excess
                self.dropped += excess

    def take_all(self) -> tuple[IntArray, FloatArray] | None:
        """(stamps (K,) ns, values (K, n)) of every sample held, oldest first; None when empty."""
        with self._lock:
            if not self._stamps:
                return None
            stamps, values = self._stamps, self._values
            self._stamps, self._values, self._count = deque(), deque(), 0
        return np.concatenate(stamps), np.concatenate(values)
