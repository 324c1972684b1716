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

"""The contact force observer over a replayed landing: the estimate beside the open-loop prediction.

The observer starts from replay's model at the first command and is corrected by every
compared sensor's samples, interpolated onto replay's grid (``observe.grid``), raw: it
estimates each sensor's bias itself.  Its static part is the model's: a robot at rest
reads g whatever it weighs, so only the dynamic part of the force comes from the sensors.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.compare.metrics import finite_or_none
from hvtir_vibration.conversions import NS_PER_S
from hvtir_vibration.model import GRIPPERS, ModelSamples, VibrationModel
from hvtir_vibration.observe.grid import MAX_GAP_S, SampleBuffer, as_interpolated, side_by_side
from hvtir_vibration.observe.kalman import ContactForceObserver, ObserverSamples
from hvtir_vibration.observe.nis import nis_band, squared_neighbour_correlation
from hvtir_vibration.observe.system import ObservedSensor, ObserverNoise
from hvtir_vibration.observe.unbalance import UNBALANCE_ERROR
from hvtir_vibration.observe.validation import contact_forces, rms_errors
from hvtir_vibration.replay.bagio import ImuRecord
from hvtir_vibration.replay.settings import SensorPair


@dataclass(frozen=True)
class ObservedLanding:
    """The observer's contact force against the open-loop one; NIS per sensor over the window."""

    estimates: ObserverSamples = field(repr=False)
    open_loop_n: FloatArray = field(repr=False)  # (K, 2) the prediction's contact forces, GRIPPERS order
    sensors: tuple[str, ...]
    window_nis: tuple[float, ...]  # mean NIS per sensor over the window
    #: per sensor, the 95 % band of a mean of as many NIS values as it had (NaN without any): one
    #: band for all, that of the sensor with the fewest, called a gripper's 1.29 of 2001 samples
    #: in band beside a sensor of 20 (a review's script)
    nis_bands: tuple[tuple[float, float], ...]
    rms_difference_n: tuple[float, ...]  # per gripper: estimate - open loop over the window, whole force
    rms_dynamic_difference_n: tuple[float, ...]  # the same, dynamic part (less its 50 ms moving mean)
    mean_sigma_n: tuple[float, ...]  # per gripper: the estimate's mean 1 sigma over the window
    #: the rotors' unbalance error (in phase, quadrature; relative to the model's) as learned by the
    #: window's start (the hover before it), and its 1 sigma
    unbalance_error: tuple[float, ...]
    unbalance_sigma: tuple[float, ...]

    def to_dict(self) -> dict[str, object]:
        f = finite_or_none  # a sensor with no reading on the grid has no NIS; a NaN model, no estimate
        return {
            "sensors": {s: {"window_nis": f(n), "nis_band": [f(x) for x in band]}
                        for s, n, band in zip(self.sensors, self.window_nis, self.nis_bands)},
            "grippers": {g: {"rms_difference_n": f(d), "rms_dynamic_difference_n": f(dd), "mean_sigma_n": f(m)}
                         for g, d, dd, m in zip(GRIPPERS, self.rms_difference_n, self.rms_dynamic_difference_n,
                                                self.mean_sigma_n)},
            "static_part": "the model's: accelerometers cannot observe it",
            "unbalance_error": {part: {"value": f(v), "sigma": f(sig)} for part, v, sig in
                                zip(UNBALANCE_ERROR, self.unbalance_error, self.unbalance_sigma)},
        }


def observe(
    model: VibrationModel, dlpf_cfg: int | None, pairs: Sequence[SensorPair], records: Sequence[ImuRecord],
    origin_ns: int, prediction: ModelSamples, window_s: tuple[float, float], noise: ObserverNoise = ObserverNoise(),
) -> ObservedLanding:
    """Run the observer from ``model`` (replay's, at its start) over ``prediction``'s grid with the pairs'
    records (each pair's sensor at its point; stamps counted from ``origin_ns`` as the grid is)."""
    observer = ContactForceObserver(model, [ObservedSensor(p.sensor, p.point) for p in pairs], noise,
                                    dlpf_cfg=dlpf_cfg)
    grid_s = prediction.time_s
    grid_ns = np.rint(grid_s * NS_PER_S).astype(np.int64)
    columns = []
    for pair, record in zip(pairs, records):
        buffer = SampleBuffer()
        buffer.add(record.stamp_ns - origin_ns, pair.mounting.vertical(record.accel_mps2))
        columns.append(buffer.on_grid(grid_ns, int(MAX_GAP_S * NS_PER_S)))
    readings = side_by_side(columns, len(grid_s))
    estimates = as_interpolated(observer.update(prediction, readings.values), readings.noise_share)
    open_loop = contact_forces(prediction.output)
    inside = (grid_s >= window_s[0]) & (grid_s <= window_s[1])
    whole, dynamic = rms_errors(contact_forces(estimates.output), open_loop, inside, model.dt)
    nis = estimates.nis[inside]
    fused = np.isfinite(nis)
    counts = np.count_nonzero(fused, axis=0)
    correlation_sq = np.where(fused, squared_neighbour_correlation(readings.noise_share[inside]), 0.0).sum(axis=0)
    learned = min(int(np.searchsorted(grid_s, window_s[0])), len(grid_s) - 1)

    def floats(values: FloatArray) -> tuple[float, ...]:
        return tuple(float(v) for v in values)

    return ObservedLanding(
        estimates, open_loop, tuple(p.sensor for p in pairs),
        floats(np.where(counts > 0, np.nansum(nis, axis=0) / np.maximum(counts, 1), np.nan)),
        tuple(nis_band(int(count), float(c / count)) if count > 0 else (np.nan, np.nan)
              for count, c in zip(counts, correlation_sq)),
        floats(whole), floats(dynamic), floats(contact_forces(estimates.sigma)[inside].mean(axis=0)),
        floats(estimates.unbalance_error[learned]), floats(estimates.unbalance_sigma[learned]),
    )
