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

"""rotor_profile: plays the MODEL.md §6 landing profile (or a profile file) as rotor commands.

Publishes ``hvtir/rotors/command`` (JointState, one joint per rotor, rad/s; reliable depth 10)
at ``rate_hz``; playback is :class:`~hvtir_vibration.live.rotor_profile.ProfilePlayer`, its
start delay begun once ``wait_for_subscribers`` subscriptions to the topic are matched.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from rclpy.node import Node

from hvtir_vibration import conversions, topics
from hvtir_vibration.live.rotor_profile import ProfilePlayer, load_profile
from hvtir_vibration.live.specs.rotor_profile import ROTOR_PROFILE_NODE, rotor_profile_settings
from hvtir_vibration.model import LandingProfile, SpeedSchedule, load_config
from hvtir_vibration.nodes.ros_types import rclpy_types
from hvtir_vibration.nodes.runtime import COMMAND_QOS, declare, now_ns, publisher, spin

if TYPE_CHECKING:
    from typing_extensions import Unpack  # typing's own from Python 3.11

    from hvtir_vibration.nodes.runtime import NodeOptions

NODE_NAME = "rotor_profile"


class RotorProfileNode(Node):

    def __init__(self, **node_options: Unpack[NodeOptions]):
        super().__init__(NODE_NAME, **node_options)
        settings = rotor_profile_settings(declare(self, ROTOR_PROFILE_NODE))
        if settings.profile == "landing":
            hover = load_config(settings.config_path).rotors.hover_speed
            landing = LandingProfile(hover, settings.hold_s, settings.ramp_s, settings.stopped_s)
            schedule: SpeedSchedule = landing
            duration = landing.duration_s
        else:
            schedule, duration = load_profile(settings.profile)
        self.player = ProfilePlayer(schedule, duration, settings.clock)
        self._types = rclpy_types()
        self._publisher = publisher(self, self._types.JointState, topics.ROTOR_COMMAND, COMMAND_QOS)
        self._announced_end = False
        self._wait_for = settings.wait_for_subscribers
        self._consumers_ready = self._wait_for == 0
        self._last_ns = 0
        self.create_timer(settings.period_s, self._publish)
        waits = f"{self._wait_for} subscribers to {topics.ROTOR_COMMAND} and " if self._wait_for else ""
        self.get_logger().info(
            f"playing {settings.profile!r} ({duration:g} s) after {waits}{settings.clock.start_delay_s:g} s"
            + (", looped" if settings.clock.loop else "")
        )

    def _publish(self) -> None:
        now = now_ns(self)
        if now <= 0:
            return  # sim time not started
        if now < self._last_ns:
            self.player.restart()  # the clock jumped back: play again from the start
        self._last_ns = now
        if not self._consumers_ready and self._publisher.get_subscription_count() >= self._wait_for:
            self._consumers_ready = True
            self.get_logger().info(f"{self._wait_for} subscribers to {topics.ROTOR_COMMAND}: the start delay begins")
        speeds = self.player.speeds_at(now, consumers_ready=self._consumers_ready)
        self._publisher.publish(conversions.joint_state(self._types, now, topics.ROTOR_JOINTS, speeds))
        if not self._announced_end and self.player.finished(now):
            self._announced_end = True
            self.get_logger().info("profile finished: holding its last command")


def main(args: list[str] | None = None) -> int:
    return spin(lambda: [RotorProfileNode()], args)
