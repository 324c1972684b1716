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

"""The replay's results as a bag: predicted virtual IMUs, contact forces and metrics.

Topics and frames are the live nodes' (``hvtir_vibration.topics``), so the same tools read a
live recording and a replay: predicted IMUs on ``predicted_imu(point)`` (sensor_msgs/Imu in
the frame of the sensor compared with that point, the specific force along its up axis,
as model_node publishes them), the line's force on each gripper on
``contact_wrench(g)`` and, when the observer ran, its estimates on ``observer_wrench(g)`` and
``observer_imu(point)``; the mountings used on /tf_static, as imu_node latches them (each
sensor frame, as its messages name it, on the parent the recording's /tf_static gives it,
else on its point's link); each pair's metrics on ``landing_metrics(sensor)`` as the
comparator publishes a landing's summary (its labelled layout, the window's metrics as
``landing.*``, no sliding window), and as a DiagnosticStatus on /diagnostics, stamped at the
window's end.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hvtir_vibration import conversions, qos, topics
from hvtir_vibration.live.pairing import WindowReport, metric_labels, metric_values
from hvtir_vibration.messages import (
    DIAGNOSTIC_ARRAY,
    FLOAT64_MULTI_ARRAY,
    IMU,
    TF_MESSAGE,
    WRENCH_STAMPED,
    DiagnosticStatusLike,
    MessageTypes,
    rosbags_types,
)
from hvtir_vibration.model import GRIPPERS
from hvtir_vibration.model.statespace import GRAVITY_INPUT  # the input that is g itself
from hvtir_vibration.replay.bagio import BagWriter
from hvtir_vibration.cdr import imu_encoder, wrench_encoder
from hvtir_vibration.replay.run import PairResult, ReplayResult

#: Samples serialised per batch (bounds the memory of serialised bytes).
_BATCH = 10_000


def _status(types: MessageTypes, pair: PairResult) -> DiagnosticStatusLike:
    m = pair.metrics
    ratio = "n/a" if math.isnan(m.max_ratio) else f"{100 * m.max_ratio:+.1f}%"
    return conversions.diagnostic_status(
        types, 0, f"hvtir_vibration replay: {pair.pair.sensor}",
        f"max ratio {ratio}, lag {1e3 * m.lag_s:.1f} ms", pair.pair.sensor,
        {**m.to_dict(), "point": pair.pair.point, "skipped_messages": pair.skipped_messages},
    )


def write_result_bag(path: Path, result: ReplayResult) -> None:
    """Write the result bag (mcap rosbag2 directory) at ``path``, which must not exist."""
    types = rosbags_types()
    prediction = result.prediction
    stamp_ns = result.origin_ns + np.rint(prediction.time_s * conversions.NS_PER_S).astype(np.int64)
    sites: dict[str, PairResult] = {}  # point -> the (first) sensor compared with it
    for pair in result.pairs:
        sites.setdefault(pair.pair.point, pair)
    # in the frame the sensor's own messages name: a robot's frames need not be the live defaults
    imus = {point: imu_encoder(site.mount.child) for point, site in sites.items()}
    wrenches = {g: wrench_encoder(topics.contact_frame(g)) for g in GRIPPERS}
    with BagWriter(path) as bag:
        # the mountings the predictions were rotated by: without them tf2 knows none of the frames
        bag.add_topic(topics.TF_STATIC, TF_MESSAGE, qos.LATCHED)
        mounts = [site.mount for site in sites.values()]
        bag.write(topics.TF_STATIC, result.origin_ns, conversions.static_transforms(types, result.origin_ns, mounts),
                  TF_MESSAGE)
        for point in sites:
            bag.add_topic(topics.predicted_imu(point), IMU, qos.SENSOR)
            if result.observed is not None:
                bag.add_topic(topics.observer_imu(point), IMU, qos.SENSOR)
        for g in GRIPPERS:
            bag.add_topic(topics.contact_wrench(g), WRENCH_STAMPED, qos.SENSOR)
            if result.observed is not None:
                bag.add_topic(topics.observer_wrench(g), WRENCH_STAMPED, qos.SENSOR)
        for pair in result.pairs:
            bag.add_topic(topics.landing_metrics(pair.pair.sensor), FLOAT64_MULTI_ARRAY, qos.LATCHED)
        bag.add_topic(topics.DIAGNOSTICS, DIAGNOSTIC_ARRAY, qos.DIAGNOSTICS)
        for start in range(0, stamp_ns.size, _BATCH):
            rows = slice(start, start + _BATCH)
            ns = stamp_ns[rows]
            streams = []
            for point, encoder in imus.items():
                up = sites[point].mount.mounting.up_in_sensor
                force = prediction.specific_force(point)[rows, None] * up[None, :]
                streams.append((topics.predicted_imu(point), encoder.encode(ns, force)))
                if result.observed is not None:  # the estimated vibration as the specific force it would read
                    estimated = result.observed.estimates.output(point)[rows] + prediction.inputs[rows, GRAVITY_INPUT]
                    streams.append((topics.observer_imu(point), encoder.encode(ns, estimated[:, None] * up[None, :])))
            for g, encoder in wrenches.items():
                streams.append((topics.contact_wrench(g), encoder.encode(ns, prediction.output(f"contact_{g}")[rows])))
                if result.observed is not None:
                    estimate = result.observed.estimates.output(f"contact_{g}")[rows, None]
                    streams.append((topics.observer_wrench(g), encoder.encode(ns, estimate)))
            for k, t in enumerate(ns.tolist()):
                for topic, raws in streams:
                    bag.write_raw(topic, t, raws[k])
        end_ns = result.origin_ns + conversions.seconds_to_ns(result.window_s[1])
        for pair in result.pairs:
            values = metric_values({"sliding": None, "landing": WindowReport(pair.metrics, pair.below_noise)})
            bag.write(topics.landing_metrics(pair.pair.sensor), end_ns,
                      conversions.labelled_array(types, metric_labels(), list(values)), FLOAT64_MULTI_ARRAY)
        bag.write(topics.DIAGNOSTICS, end_ns,
                  conversions.diagnostic_array(types, end_ns, [_status(types, p) for p in result.pairs]),
                  DIAGNOSTIC_ARRAY)
