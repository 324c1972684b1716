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

"""The suite's quality-of-service choices, ROS-free: the nodes build rclpy profiles from them
(``nodes.runtime``) and the bags we write offer them, as ``ros2 bag record`` would have recorded them.

Deadline, lifespan and liveliness stay at ROS's defaults (infinite, automatic) everywhere.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class QosSpec:
    """Keep-last ``depth``; reliable or best effort; transient local (kept for late joiners) or volatile."""

    depth: int
    reliable: bool
    transient_local: bool = False


#: Commands: every message matters, so reliable; a late joiner needs no history.
COMMAND = QosSpec(10, reliable=True)
#: Rotor commands taken by a node's timer rather than by callbacks: a second of them.
POLLED_COMMAND = QosSpec(100, reliable=True)
#: Gripper contact is a state, not an event: the latest value is kept for a node that starts
#: late (publishers and subscribers must both be transient local for that).  A landing
#: summary is the last word on the last landing, and /tf_static is published like this by
#: tf2_ros's StaticTransformBroadcaster: the same.
LATCHED = QosSpec(1, reliable=True, transient_local=True)
#: Sensor streams: qos_profile_sensor_data's best effort and volatility (so either side talks to
#: any publisher or subscriber of sensor data) with a deeper history than its 5: samples come in
#: bursts (a model tick, a FIFO read) and a depth of 5 would drop the rest of a burst.
SENSOR = QosSpec(200, reliable=False)
#: /diagnostics as diagnostic_aggregator subscribes to it (reliable, depth 10).
DIAGNOSTICS = COMMAND


def unheard(requested: QosSpec, offered: QosSpec) -> str | None:
    """Why a subscription requesting ``requested`` never hears a publisher offering ``offered``; None if it does.

    A subscription that asks for reliable delivery matches only reliable publishers, and
    one that asks for transient local (a latched state) only transient-local ones; DDS
    drops any other pair without a word, so the subscriber hears nothing at all.
    """
    reasons = []
    if requested.reliable and not offered.reliable:
        reasons.append("it is best effort, the subscription reliable")
    if requested.transient_local and not offered.transient_local:
        reasons.append("it is volatile, the subscription transient local")
    return "; ".join(reasons) or None
