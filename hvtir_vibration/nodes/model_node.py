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

"""model_node: the HVTIR-line model stepped to ROS time, publishing virtual IMUs and contact forces.

Subscribes: rotor commands (JointState, reliable, taken at each tick: each counts from its
stamp), gripper contact (Bool, reliable, transient local).  Publishes per grid sample, as
pre-serialised CDR: ``hvtir/model/<point>/imu`` (Imu, best effort: ``runtime.SENSOR_QOS``)
and ``hvtir/model/contact_<e|f>/wrench`` (WrenchStamped, the same QoS); health on /diagnostics.
All timing, stale and clock-jump logic is :class:`~hvtir_vibration.live.model_stepper.ModelStepper`.
"""
from __future__ import annotations

import functools
import time
from typing import TYPE_CHECKING

from rclpy.node import Node
from sensor_msgs.msg import JointState

from hvtir_vibration import conversions, topics
from hvtir_vibration.cdr import imu_encoder, wrench_encoder
from hvtir_vibration.conversions import MessageError
from hvtir_vibration.errors import HvtirError
from hvtir_vibration.live.health import Level, RateMeter, SinceLastReport, SpreadMeter, Status
from hvtir_vibration.live.model_stepper import ModelStepper, Restart, StepBatch
from hvtir_vibration.live.specs.model_node import MODEL_NODE, model_node_settings
from hvtir_vibration.model import GRIPPERS, VibrationModel, load_config
from hvtir_vibration.nodes.ros_types import rclpy_types
from hvtir_vibration.nodes.runtime import (
    DiagnosticsPublisher, EncodedStream, PolledGroup, contact_subscription, declare, now_ns, on_dynamic_change,
    polled_commands, spin, streams_status, take_commands,
)

if TYPE_CHECKING:
    from typing_extensions import Unpack  # typing's own from Python 3.11

    from hvtir_vibration.nodes.runtime import NodeOptions

NODE_NAME = "model_node"


class _Channel:
    """One published stream and the model column it carries."""

    def __init__(self, stream: EncodedStream, column: int):
        self.stream = stream
        self.column = column


class ModelNode(Node):

    def __init__(self, **node_options: Unpack[NodeOptions]):
        super().__init__(NODE_NAME, **node_options)
        settings = model_node_settings(declare(self, MODEL_NODE))
        self.settings = settings
        model = VibrationModel(load_config(settings.config_path), dt=settings.dt_s, dlpf_cfg=settings.dlpf_cfg)
        self.stepper = ModelStepper(
            model, command_timeout_s=settings.command_timeout_s, max_catch_up_s=settings.max_catch_up_s
        )
        types = rclpy_types()
        self._imus = [
            (
                _Channel(
                    EncodedStream(self, types.Imu, topics.predicted_imu(imu.point), imu_encoder(imu.frame_id)),
                    model.imu_names.index(imu.point),
                ),
                imu.mounting.up_in_sensor,
            )
            for imu in settings.imus
        ]
        self._wrenches = [
            _Channel(
                EncodedStream(self, types.WrenchStamped, topics.contact_wrench(g),
                              wrench_encoder(topics.contact_frame(g))),
                model.output_names.index(f"contact_{g}"),
            )
            for g in GRIPPERS
        ] if settings.publish_wrench else []
        self.rejected_commands = 0
        self._last_rejection = ""
        self._tick_cost_max_s = 0.0
        self._overruns = 0
        self._step_errors = 0
        self._failed_since, self._over_since = SinceLastReport(), SinceLastReport()
        self._last_step_error = ""
        self._rate = RateMeter()
        self._delay = SpreadMeter()
        self._commands = polled_commands(self, PolledGroup())
        for gripper in GRIPPERS:
            contact_subscription(self, gripper, functools.partial(self._on_contact, gripper))
        self._diagnostics = DiagnosticsPublisher(self)
        self.create_timer(settings.tick_period_s, self._tick)
        self.create_timer(settings.diagnostics_period_s, self._publish_diagnostics)
        on_dynamic_change(self, MODEL_NODE, self._on_parameter)
        self.get_logger().info(
            f"model {settings.config_path} at dt {settings.dt_s * 1e3:g} ms, "
            f"{len(self._imus)} virtual IMUs, command timeout {settings.command_timeout_s:g} s"
        )

    @property
    def encoded_streams(self) -> list[EncodedStream]:
        return [channel.stream for channel, _ in self._imus] + [channel.stream for channel in self._wrenches]

    def _on_parameter(self, name: str, value: object) -> None:
        if name == "command_timeout_s":
            self.stepper.commands.timeout_s = float(value)  # type: ignore[arg-type]

    def _on_command(self, msg: JointState) -> None:
        try:
            speeds = conversions.rotor_speeds(msg, topics.ROTOR_JOINTS, self.stepper.model.config.rotors.max_speed)
        except MessageError as exc:
            self.rejected_commands += 1
            self._last_rejection = str(exc)
            self.get_logger().warning(f"rotor command ignored: {exc}", throttle_duration_sec=5.0)
            return
        self.stepper.on_command(now_ns(self), speeds, conversions.stamp_to_ns(msg.header.stamp))

    def _on_contact(self, gripper: str, engaged: bool) -> None:
        self.stepper.on_contact(now_ns(self), gripper, engaged)

    def _tick(self) -> None:
        started = time.perf_counter()
        for command in take_commands(self._commands):
            self._on_command(command)
        now = now_ns(self)
        try:
            batch = self.stepper.tick(now)
        except HvtirError as exc:  # bad input must not end the node: report it and go on
            self._step_errors += 1
            self._last_step_error = str(exc)
            self.get_logger().error(f"model step failed: {exc}", throttle_duration_sec=5.0)
            return
        if batch is None:
            return
        if batch.restart in (Restart.CLOCK_BACK, Restart.CLOCK_LEAP):
            self.get_logger().warning(f"{batch.restart.value}: model restarted in steady state")
        if len(batch):
            self._publish(batch)
            self._rate.add(now, len(batch))
            self._delay.add((now - batch.stamps_ns) / conversions.NS_PER_S)
        cost = time.perf_counter() - started
        self._tick_cost_max_s = max(self._tick_cost_max_s, cost)
        self._overruns += cost > self.settings.tick_period_s

    def _publish(self, batch: StepBatch) -> None:
        forces = batch.samples.specific_force_mps2
        for channel, up in self._imus:
            channel.stream.publish(batch.stamps_ns, forces[:, channel.column, None] * up[None, :])
        for channel in self._wrenches:
            channel.stream.publish(batch.stamps_ns, batch.samples.outputs[:, channel.column])

    def _publish_diagnostics(self) -> None:
        now = now_ns(self)
        stepper = self.stepper
        restarts = {f"restarts: {r.value}": n for r, n in stepper.restarts.items()}
        failed, over = self._failed_since.take(self._step_errors), self._over_since.take(self._overruns)
        if failed:
            level, message = Level.ERROR, f"{failed} ticks failed since the last report: {self._last_step_error}"
        elif over:
            level, message = Level.WARN, f"{over} ticks over their period since the last report"
        else:
            level, message = Level.OK, "every tick within its period since the last report"
        timing = Status(
            level,
            f"{self.get_name()}: stepping",
            message,
            values={
                "grid rate (Hz)": self._rate.rate_hz(now),
                "samples published": stepper.published,
                "max tick cost (s)": self._tick_cost_max_s,
                "tick period (s)": self.settings.tick_period_s,
                **self._delay.report("sample age at publish"),
                **restarts,
                "failed ticks": self._step_errors,
                "ticks over their period": self._overruns,
                "late commands rewound": stepper.rewound_inputs,
                "commands too late to rewind": stepper.late_inputs,
                "rejected commands": self.rejected_commands,
                "last rejection": self._last_rejection or "none",
            },
        )
        self._diagnostics.publish(now, [timing, stepper.command_status(now, f"{self.get_name()}: rotor commands"),
                                        streams_status(self.get_name(), self.encoded_streams)])


def main(args: list[str] | None = None) -> int:
    return spin(lambda: [ModelNode()], args)
