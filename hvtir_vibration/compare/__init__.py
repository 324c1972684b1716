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

"""Prediction against measurement: vibration, alignment, error metrics (ROS-free).

Data flow: accelerometer samples -> :class:`MeasuredVibration` (mounting, gravity, still
bias) and a virtual IMU's specific force -> :func:`predicted_vibration`; then
:class:`Comparator` (interpolate onto the measured times, :func:`best_lag`, common
:func:`low_pass`) -> :func:`pair_metrics` -> :class:`PairMetrics`.  The live node feeds
aligned samples to a :class:`StreamingComparator` (a sliding window, the batch numbers on
it) and summarises each landing that :class:`LandingDetector` finds with a :class:`Comparator`.

Lag sign everywhere: lag_s > 0 means the measurement lags the prediction.
"""
from hvtir_vibration.compare.align import LagEstimate, best_lag, interpolate
from hvtir_vibration.compare.errors import CompareError
from hvtir_vibration.compare.landing import (
    LandingDetector, deceleration, deceleration_window, first_steady_stretch_end, steady_hover,
)
from hvtir_vibration.compare.metrics import MIN_SAMPLES, PairMetrics, below_noise, pair_metrics, without_ratios
from hvtir_vibration.compare.pipeline import AlignedPair, Comparator
from hvtir_vibration.compare.series import Series
from hvtir_vibration.compare.streaming import StreamingComparator
from hvtir_vibration.compare.vibration import (
    GRAVITY_MPS2,
    MeasuredVibration,
    StillBias,
    low_pass,
    mean_in_interval,
    predicted_vibration,
)

__all__ = [
    "GRAVITY_MPS2",
    "MIN_SAMPLES",
    "AlignedPair",
    "CompareError",
    "Comparator",
    "LandingDetector",
    "LagEstimate",
    "MeasuredVibration",
    "PairMetrics",
    "Series",
    "StillBias",
    "StreamingComparator",
    "best_lag",
    "deceleration",
    "deceleration_window",
    "first_steady_stretch_end",
    "steady_hover",
    "interpolate",
    "low_pass",
    "mean_in_interval",
    "pair_metrics",
    "predicted_vibration",
    "without_ratios",
    "below_noise",
]
