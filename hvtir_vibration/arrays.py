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

"""The numpy array types the package's signatures use, named once.

``numpy.typing.NDArray`` of the dtype the arrays hold, so that mypy tells a float array
from the int64 nanosecond stamps and the bool masks next to it; the shape stays in the
comments and docstrings, as numpy's typing does not track it.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import TypeAlias

import numpy as np
from numpy.typing import NDArray

#: float64: SI values, seconds, states, matrices
FloatArray: TypeAlias = NDArray[np.float64]
#: int64: nanosecond stamps, counts, indices
IntArray: TypeAlias = NDArray[np.int64]
#: bool: masks
BoolArray: TypeAlias = NDArray[np.bool_]
#: uint8: serialised bytes, register blocks
ByteArray: TypeAlias = NDArray[np.uint8]
#: int16: the chip's ADC counts
CountArray: TypeAlias = NDArray[np.int16]

#: float values as a caller may hold them: a list, a tuple or an array
Floats: TypeAlias = Sequence[float] | FloatArray
