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

"""observer_node: the gripper–line contact force estimated live from the measured IMUs.

Subscribes: ``hvtir/imu/<sensor>/data_raw`` (taken in bulk, or in ``bringup`` handed over in
process), rotor commands (reliable, taken at each tick), gripper contact (transient local).
Publishes per grid sample, as far as every sensor's samples reach (at most ``lag_s`` behind
ROS time), as pre-serialised CDR: ``hvtir/observer/contact_<e|f>/wrench`` (WrenchStamped,
force.z N, positive when the line carries the robot: the model's convention and frames) and
``hvtir/observer/<sensor>/innovation`` (Vector3Stamped: x innovation m/s², y NIS, z its
predicted 1σ m/s²); /diagnostics with each sensor's NIS against its chi-square band, bias,
missing and late samples, and the rotors' unbalance error the observer has learned.  The logic
is :class:`~hvtir_vibration.live.observer_stepper.ObserverStepper`.
"""
from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState

from hvtir_vibration import conversions, topics
from hvtir_vibration.cdr import vector3_encoder, wrench_encoder
from hvtir_vibration.errors import HvtirError
from hvtir_vibration.live.health import Level, SinceLastReport, Status
from hvtir_vibration.live.model_stepper import ModelStepper
from hvtir_vibration.live.observer_stepper import ObserverBatch, ObserverStepper, contact_force_level
from hvtir_vibration.live.specs.observer_node import OBSERVER_NODE, observer_node_settings
from hvtir_vibration.model import GRIPPERS, VibrationModel, load_config
from hvtir_vibration.nodes.inputs import ImuInput, imu_input
from hvtir_vibration.nodes.ros_types import rclpy_types
from hvtir_vibration.nodes.runtime import (
    DiagnosticsPublisher, EncodedStream, PolledGroup, command_speeds, contact_subscription, declare, now_ns,
    polled_commands, spin, streams_status, take_commands,
)
from hvtir_vibration.observe.kalman import ContactForceObserver, block_for_batches
from hvtir_vibration.observe.nis import NisWindow, nis_verdict
from hvtir_vibration.observe.system import ObservedSensor
from hvtir_vibration.observe.unbalance import UNBALANCE_ERROR, unbalance_mismatch

if TYPE_CHECKING:
    from typing_extensions import Unpack  # typing's own from Python 3.11

    from hvtir_vibration.nodes.runtime import NodeOptions

NODE_NAME = "observer_node"


class ObserverNode(Node):

    def __init__(self, **node_options: Unpack[NodeOptions]):
        super().__init__(NODE_NAME, **node_options)
        settings = observer_node_settings(declare(self, OBSERVER_NODE))
        self.settings = settings
        # the model only gives the observer its inputs and contact state (the observer carries the
        # state and the DLPF itself): stepping its state was half of a steady tick
        model = VibrationModel(load_config(settings.config_path), inputs_only=True)
        observer = ContactForceObserver(model, [ObservedSensor(i.sensor, i.point) for i in settings.inputs],
                                        settings.noise, dlpf_cfg=settings.dlpf_cfg,
                                        block=block_for_batches(round(settings.tick_period_s / model.dt)))
        stepper = ModelStepper(model, command_timeout_s=settings.command_timeout_s,
                               max_catch_up_s=settings.max_catch_up_s)
        self.core = ObserverStepper(stepper, observer, settings.inputs, lag_s=settings.lag_s,
                                    max_gap_s=settings.max_gap_s)
        types = rclpy_types()
        polled = PolledGroup()
        self._measured = [
            # silent for a second past the longest wait for it: its sensor's status goes STALE
            imu_input(self, topics.measured_imu(i.sensor), polled, settings.lag_s + 1.0, batched=settings.take_batches)
            for i in settings.inputs
        ]
        self._commands = polled_commands(self, polled)
        for gripper in GRIPPERS:
            contact_subscription(self, gripper, lambda engaged, g=gripper: stepper.on_contact(now_ns(self), g, engaged))
        self._wrenches = [EncodedStream(self, types.WrenchStamped, topics.observer_wrench(g),
                                        wrench_encoder(topics.contact_frame(g))) for g in GRIPPERS]
        # an innovation is of the vertical specific force at the sensor's point: in that point's z-up link,
        # whatever frame imu_node names the sensor by
        self._innovations = [EncodedStream(self, types.Vector3Stamped, topics.observer_innovation(i.sensor),
                                           vector3_encoder(topics.mount_link(i.point))) for i in settings.inputs]
        self._nis = [NisWindow(settings.nis_window_s, model.dt) for _ in settings.inputs]
        self._ahead_since = [SinceLastReport() for _ in settings.inputs]
        self._last: ObserverBatch | None = None
        self.rejected_commands = 0
        self._tick_cost_max_s = 0.0
        #: CPU (s, this thread) of the ticks, and (when, how much) at the last report: what the observer adds
        self._busy_s = 0.0
        self._busy_at = (time.monotonic(), 0.0)
        self._step_errors = 0
        self._failed_since = SinceLastReport()
        self._diagnostics = DiagnosticsPublisher(self)
        self.create_timer(settings.tick_period_s, self._tick)
        self.create_timer(settings.diagnostics_period_s, self._publish_diagnostics)
        self.get_logger().info(
            f"contact force observer on {settings.config_path}, sensors "
            + ", ".join(f"{i.sensor} at {i.point}" for i in settings.inputs)
            + f", waiting up to {settings.lag_s * 1e3:g} ms for late samples"
        )

    @property
    def in_process_inputs(self) -> list[ImuInput]:
        return list(self._measured)

    def _on_command(self, msg: JointState) -> None:
        speeds = command_speeds(self, msg, self.core.stepper.model.config.rotors.max_speed)
        if speeds is None:
            self.rejected_commands += 1
            return
        self.core.stepper.on_command(now_ns(self), speeds, conversions.stamp_to_ns(msg.header.stamp))

    def _tick(self) -> None:
        started, cpu = time.perf_counter(), time.thread_time()
        for command in take_commands(self._commands):
            self._on_command(command)
        now = now_ns(self)
        for spec, measured in zip(self.settings.inputs, self._measured):
            taken = measured.take(now)
            if taken is not None:
                self.core.add_measured(spec.sensor, *taken)
        try:
            batch = self.core.tick(now)
        except HvtirError as exc:  # bad input must not end the node
            self._step_errors += 1
            self.get_logger().error(f"observer step failed: {exc}", throttle_duration_sec=5.0)
            return
        if batch is not None and len(batch):
            self._publish(batch)
            self._last = batch
        self._tick_cost_max_s = max(self._tick_cost_max_s, time.perf_counter() - started)
        self._busy_s += time.thread_time() - cpu

    def _publish(self, batch: ObserverBatch) -> None:
        estimates = batch.estimates
        for gripper, stream in zip(GRIPPERS, self._wrenches):
            stream.publish(batch.stamps_ns, estimates.output(f"contact_{gripper}")[:, None])
        for i, stream in enumerate(self._innovations):
            nis = estimates.nis[:, i]
            stream.publish(batch.stamps_ns, np.column_stack(
                [estimates.innovation_mps2[:, i], nis, estimates.innovation_sigma_mps2[:, i]]))
            self._nis[i].add(nis, batch.noise_share[:, i])

    def _publish_diagnostics(self) -> None:
        now = now_ns(self)
        # once per sensor and report: the contact force's status and the sensor's own both go by it
        unfused = [self._unfused_s(i, now) for i in range(len(self.settings.inputs))]
        statuses = [self._sensor_status(i, now, unfused[i]) for i in range(len(self.settings.inputs))]
        last = self._last
        (then, busy_then), wall = self._busy_at, time.monotonic()
        self._busy_at = (wall, self._busy_s)
        values: dict[str, object] = {"CPU of its ticks (cores)": (self._busy_s - busy_then) / max(wall - then, 1e-9),
                                     "max tick cost (s)": self._tick_cost_max_s, "failed ticks": self._step_errors,
                                     "rejected commands": self.rejected_commands,
                                     "longest wait for samples (s)": self.settings.lag_s}
        grid = self.core.stepper.grid_ns
        if grid is not None:
            values["estimates behind ROS time (s)"] = (now - grid) / 1e9
        if last is not None:
            for g in GRIPPERS:
                values[f"contact_{g} force (N)"] = float(last.estimates.output(f"contact_{g}")[-1])
                values[f"contact_{g} 1 sigma (N)"] = float(last.estimates.sigma(f"contact_{g}")[-1])
            for i, part in enumerate(UNBALANCE_ERROR):  # relative to the model's unbalance
                values[f"unbalance error {part}"] = float(last.estimates.unbalance_error[-1, i])
                values[f"unbalance error {part} 1 sigma"] = float(last.estimates.unbalance_sigma[-1, i])
        failed = self._failed_since.take(self._step_errors)
        mismatch = None if last is None else unbalance_mismatch(
            last.estimates.unbalance_error[-1].tolist(), last.estimates.unbalance_sigma[-1].tolist())
        sensors = [spec.sensor for spec in self.settings.inputs]
        silent = [s for s, unfused_s in zip(sensors, unfused) if unfused_s is not None]
        level, message = contact_force_level(last is not None, failed, silent, sensors, mismatch)
        statuses.insert(0, Status(level, f"{self.get_name()}: contact force", message, values=values))
        statuses.append(streams_status(self.get_name(), self._wrenches + self._innovations))
        self._diagnostics.publish(now, statuses)

    def _unfused_s(self, index: int, now: int) -> float | None:
        """How long (s) sensor ``index`` has gone without a reading fused, if longer than it may wait
        for one (lag_s and its timeout; inf: none since the observer's start or restart); None while
        its readings are fused."""
        timeout_s = self._measured[index].freshness.timeout_s
        since = self.core.fusing_since_ns
        if since is None or now - since < timeout_s * 1e9:
            return None  # a start or restart: the observer waits for its sensors first
        fused = self.core.last_fused_ns[self.settings.inputs[index].sensor]
        age_s = math.inf if fused is None else (now - fused) / 1e9
        return age_s if age_s > timeout_s else None

    def _sensor_status(self, index: int, now: int, unfused_s: float | None) -> Status:
        spec = self.settings.inputs[index]
        window = self._nis[index]
        low, high = window.band()
        last = self._last
        values: dict[str, object] = {
            "NIS mean": window.mean(), "NIS band low": low, "NIS band high": high, "NIS samples": window.count,
            "missing samples": int(self.core.observer.missing[index]),
            "late samples dropped": self.core.late[spec.sensor], "received": self.core.received[spec.sensor],
            "samples ahead of ROS time dropped": self.core.ahead[spec.sensor],
            "dropped in process (queue full)": self._measured[index].dropped,
            "rejected messages": self._measured[index].rejected, "last rejected": self._measured[index].last_rejection,
            "taken": self._measured[index].source,
            "bias (m/s^2)": math.nan if last is None else float(last.estimates.bias_mps2[-1, index]),
            **self._measured[index].delay.report("measurement stamp-to-take"),
        }
        name = f"{self.get_name()}: {spec.sensor}"
        freshness = self._measured[index].freshness
        if freshness.is_stale(now):  # its NIS window holds only what came before: it said OK for ever
            age = freshness.age_s(now)
            return Status(Level.STALE, name, "no sample yet" if age is None else f"no sample for {age:.1f} s",
                          values=values)
        if unfused_s is not None:  # they come, yet none is fused: the estimate is the open-loop model's
            since = "none yet" if math.isinf(unfused_s) else f"none for {unfused_s:.1f} s"
            return Status(Level.WARN, name, f"samples arrive but {since} fused: stamped behind the estimates "
                          f"(late samples dropped: {self.core.late[spec.sensor]}) or ahead of ROS time "
                          f"({self.core.ahead[spec.sensor]}): is it on another clock (use_sim_time)?", values=values)
        ahead = self._ahead_since[index].take(self.core.ahead[spec.sensor])
        if ahead:  # they arrive, so the sensor looks fresh, yet none is fused
            return Status(Level.WARN, name, f"{ahead} samples stamped ahead of ROS time by more than "
                          f"{self.settings.lag_s:g} s dropped: is it on another clock (use_sim_time)?", values=values)
        if window.in_band() is None:
            return Status(Level.STALE if window.count == 0 else Level.OK, name, "NIS window filling", values=values)
        level = Level.WARN if window.mean() > high else Level.OK  # the model no longer explains it
        return Status(level, name, f"NIS {nis_verdict(window.mean(), (low, high))}", values=values)


def main(args: list[str] | None = None) -> int:
    return spin(lambda: [ObserverNode()], args)
