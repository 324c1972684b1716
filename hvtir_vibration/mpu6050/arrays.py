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

"""Read-only numpy arrays for the frozen value types of this package."""

from __future__ import annotations

import numpy as np

from hvtir_vibration.arrays import FloatArray


def read_only(array: FloatArray | None) -> FloatArray | None:
    """Make ``array`` immutable in place, so a frozen dataclass holding it stays frozen."""
    if array is not None:
        array.setflags(write=False)
    return array


def vector3(value: object, what: str, error: type[Exception]) -> FloatArray:
    """A read-only copy of ``value`` as three finite floats, or ``error`` naming ``what``."""
    try:
        vector = np.array(value, dtype=float)
    except (TypeError, ValueError):
        vector = np.empty(0)
    if vector.shape != (3,) or not np.all(np.isfinite(vector)):
        raise error(f"{what} must be 3 finite numbers, got {value!r}")
    vector.setflags(write=False)
    return vector
