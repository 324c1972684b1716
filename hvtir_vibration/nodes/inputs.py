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

"""A 1 kHz IMU stream taken in bulk: its batches or its sensor_msgs/Imu over DDS, or handed over in process."""
from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from sensor_msgs.msg import Imu
from std_msgs.msg import Float64MultiArray

from hvtir_vibration.arrays import FloatArray, IntArray
from hvtir_vibration.batches import batch_topic, decode_batch
from hvtir_vibration.cdr import ACCEL_FIELDS, ImuDecoder
from hvtir_vibration.conversions import NS_PER_S, MessageError, readings
from hvtir_vibration.live.handed import HandedSamples
from hvtir_vibration.live.health import FreshnessMonitor, SpreadMeter
from hvtir_vibration.nodes.runtime import PolledGroup, polled_subscription, take_all

if TYPE_CHECKING:
    from rclpy.node import Node
    from rclpy.subscription import Subscription


def imu_input(node: Node, topic: str, group: PolledGroup, timeout_s: float, *, batched: bool) -> ImuInput:
    """The IMU stream ``topic``, taken as its batches (``<topic>/batch``) or, not ``batched``, message by message."""
    if batched:  # the resolved name, as the publisher's batches follow a remapped stream
        return ImuInput(polled_subscription(node, Float64MultiArray, batch_topic(node.resolve_topic_name(topic)),
                                            group), timeout_s, batched=True)
    return ImuInput(polled_subscription(node, Imu, topic, group), timeout_s, batched=False)


class ImuInput:
    """One 1 kHz IMU stream a node takes in bulk: its source, decoder, freshness and delays.

    The source is a polled subscription to the stream's batches or to its messages, or in
    ``bringup`` the arrays the publishing node of the same process hands over
    (``runtime.connect_in_process``).  A message that cannot be used is counted in
    :attr:`rejected` and :attr:`last_rejection` says why.
    """

    def __init__(self, subscription: Subscription, timeout_s: float, *, batched: bool):
        self.subscription = subscription
        self.batched = batched
        self.handed: HandedSamples | None = None
        self.decoder = ImuDecoder()
        self.freshness = FreshnessMonitor(timeout_s)
        self.delay = SpreadMeter()
        self.rejected = 0
        self.last_rejection = ""

    def take_in_process(self, queue: HandedSamples) -> None:
        self.subscription, self.handed = None, queue

    @property
    def source(self) -> str:
        if self.handed is not None:
            return "in process"
        return "over DDS in batches" if self.batched else "over DDS"

    @property
    def dropped(self) -> int:
        return 0 if self.handed is None else self.handed.dropped

    def take(self, now: int) -> tuple[IntArray, FloatArray] | None:
        """(stamps ns, specific force (K, 3)) of every queued message; bad and non-finite ones are counted, left out.

        ``now`` is the node's clock (ns); the delays are taken on it, the DDS take times, on the
        system clock, moved by its offset from it: under use_sim_time the system clock minus the
        bag's stamps read as a delay of years (a review's finding).
        """
        if self.handed is not None:
            taken = self._take_handed(now)
        else:
            ros_from_system_ns = now - time.time_ns()
            taken = self._take_batches(ros_from_system_ns) if self.batched else self._take_polled(ros_from_system_ns)
        if taken is None:
            return None
        stamps, accel = taken
        finite = readings(accel)  # NaN, or damaged: as replay skips them
        self.rejected += int(np.count_nonzero(~finite))
        if finite.any():  # a source of nothing but NaN or garbage is as silent as none: it goes stale
            self.freshness.mark(now)
        return stamps[finite], accel[finite]

    def _take_handed(self, now: int) -> tuple[IntArray, FloatArray] | None:
        taken = self.handed.take_all()  # type: ignore[union-attr]
        if taken is None:
            return None
        stamps, values = taken
        self.delay.add((now - stamps) / NS_PER_S)
        return stamps, values[:, :3]

    def _take_polled(self, ros_from_system_ns: int) -> tuple[IntArray, FloatArray] | None:
        taken = list(take_all(self.subscription))
        if not taken:
            return None
        stamps, accel, undecodable = self.decoder.decode_valid([raw for raw, _ in taken])
        if not undecodable:  # else the take times no longer line up with the stamps: this batch goes unmeasured
            self.delay.add((np.array([ns for _, ns in taken], dtype=np.int64) + ros_from_system_ns - stamps) / NS_PER_S)
        else:
            self.last_rejection = f"{undecodable} of {len(taken)} messages not a sensor_msgs/Imu"
        self.rejected += undecodable
        return stamps, accel

    def _take_batches(self, ros_from_system_ns: int) -> tuple[IntArray, FloatArray] | None:
        stamps, accel = [], []
        for raw, taken_ns in take_all(self.subscription):
            try:
                batch_stamps, batch_accel = decode_batch(raw, ACCEL_FIELDS)
            except MessageError as exc:
                self.rejected += 1
                self.last_rejection = str(exc)
                continue
            self.delay.add((taken_ns + ros_from_system_ns - batch_stamps) / NS_PER_S)
            stamps.append(batch_stamps)
            accel.append(batch_accel)
        if not stamps:
            return None
        return np.concatenate(stamps), np.concatenate(accel)
