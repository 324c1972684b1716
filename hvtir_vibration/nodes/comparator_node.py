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

"""comparator_node: predicted against measured vibration per sensor pair, streamed as metrics.

Subscribes (best effort, as sensor data, so any publisher is heard): ``hvtir/model/<point>/imu``
and ``hvtir/imu/<sensor>/data_raw``, taken in bulk, one pair every ``drain_period_s`` (not one
executor callback per message); ``hvtir/rotors/command`` (reliable), where it finds each
landing.  Publishes per pair ``hvtir/comparator/<sensor>/metrics`` (Float64MultiArray,
labels in the layout, reliable depth 10): the sliding window and the last landing;
``hvtir/comparator/<sensor>/landing`` (the same layout, transient local) once per landing;
and the metrics, pairing counters and delays on /diagnostics.  Pairing is
:class:`~hvtir_vibration.live.pairing.LivePair`.
"""
from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping
from typing import TYPE_CHECKING

from rclpy.node import Node
from sensor_msgs.msg import JointState

from hvtir_vibration import conversions, topics
from hvtir_vibration.compare import LandingDetector, MeasuredVibration
from hvtir_vibration.conversions import NS_PER_S
from hvtir_vibration.live.health import Level, Status
from hvtir_vibration.live.model_stepper import command_time_ns
from hvtir_vibration.live.pairing import (
    CommandHistory, LandingSpan, LivePair, WindowReport, metric_labels, metric_values,
)
from hvtir_vibration.live.specs.common import MountedSensor
from hvtir_vibration.live.specs.comparator_node import COMPARATOR_NODE, comparator_node_settings
from hvtir_vibration.model import load_config
from hvtir_vibration.nodes.inputs import ImuInput, imu_input
from hvtir_vibration.nodes.ros_types import rclpy_types
from hvtir_vibration.nodes.runtime import (
    COMMAND_QOS, SUMMARY_QOS, DiagnosticsPublisher, PolledGroup, command_speeds, declare, now_ns,
    on_dynamic_change, polled_commands, publisher, spin, take_commands,
)

if TYPE_CHECKING:
    from rclpy.publisher import Publisher
    from typing_extensions import Unpack  # typing's own from Python 3.11

    from hvtir_vibration.messages import Float64MultiArrayLike
    from hvtir_vibration.nodes.runtime import NodeOptions

NODE_NAME = "comparator_node"
#: Metrics shown on /diagnostics (all of them go to the numeric topic).
_SHOWN = ("max_pred", "max_meas", "max_ratio", "iqr_pred", "iqr_meas", "iqr_ratio", "rmse", "pearson_r", "n")


class _PairIo:
    def __init__(self, pair: LivePair, compared: MountedSensor, predicted: ImuInput, measured: ImuInput,
                 metrics: Publisher, landing: Publisher):
        self.pair = pair
        self.compared = compared
        self.predicted = predicted
        self.measured = measured
        self.metrics = metrics
        self.landing_publisher = landing
        self.landing = WindowReport(None, reason="no landing yet")
        self.sliding = WindowReport(None, reason="not computed yet")


class ComparatorNode(Node):

    def __init__(self, **node_options: Unpack[NodeOptions]):
        super().__init__(NODE_NAME, **node_options)
        settings = comparator_node_settings(declare(self, COMPARATOR_NODE))
        self.settings = settings
        types = rclpy_types()
        self._types = types
        self._labels = metric_labels()
        polled = PolledGroup()
        self.pairs: list[_PairIo] = []
        for compared in settings.pairs:
            vibration = MeasuredVibration(compared.mounting, gravity_mps2=settings.gravity_mps2)
            timeout = settings.input_timeout_s
            self.pairs.append(_PairIo(
                LivePair(compared.name, vibration, settings.pair), compared,
                imu_input(self, topics.predicted_imu(compared.point), polled, timeout, batched=settings.take_batches),
                imu_input(self, topics.measured_imu(compared.sensor), polled, timeout, batched=settings.take_batches),
                publisher(self, types.Float64MultiArray, topics.comparison_metrics(compared.name), COMMAND_QOS),
                publisher(self, types.Float64MultiArray, topics.landing_metrics(compared.name), SUMMARY_QOS),
            ))
        self._turn = 0  # drains so far: whose turn it is
        self._landings = LandingDetector()
        self._command_history = CommandHistory(settings.pair.history_s)
        self._pending_landing: LandingSpan | None = None  # waiting for every stream to pass its end
        self._summaries_due: list[tuple[_PairIo, LandingSpan]] = []
        self.landings = 0
        #: the last landing's deceleration as the commands gave it (s): its summary spans the samples in it
        self.landing_duration_s = math.nan
        self.rejected_commands = 0
        #: commands past it are refused, as model_node, observer_node and replay refuse them: one kept
        #: here moved the landing's bias interval away from replay's
        self._max_speed_rads = load_config(settings.config_path).rotors.max_speed
        self._commands = polled_commands(self, polled)
        self._diagnostics = DiagnosticsPublisher(self)
        self._drain_cost_max_s = 0.0
        #: a pair's sliding metrics (~1 ms for 10 s at 1 kHz) are computed once per report, in its
        #: turn: every fourth turn (5.5 times a second) they were half of the comparator's CPU
        # never longer than a report: rounded to the nearest turn, a drain of 20 ms gave one report in 50
        # of 1 s the sliding metrics of the one before
        self._sliding_every = max(1, int(settings.report_period_s / (settings.drain_period_s * len(self.pairs))))
        # one pair a drain: short callbacks, since the single executor thread also runs the model's ticks
        self.create_timer(settings.drain_period_s, self._drain)
        self.create_timer(settings.report_period_s, self._report)
        on_dynamic_change(self, COMPARATOR_NODE, self._on_parameter)

    @property
    def in_process_inputs(self) -> list[ImuInput]:
        return [stream for io in self.pairs for stream in (io.predicted, io.measured)]

    def _on_parameter(self, name: str, value: object) -> None:
        if name == "input_timeout_s":
            # the settings too: a landing's summary waits for silent inputs as long as they count as fresh
            self.settings = dataclasses.replace(self.settings, input_timeout_s=float(value))  # type: ignore[arg-type]
            for io in self.pairs:
                for stream in (io.predicted, io.measured):
                    stream.freshness.timeout_s = self.settings.input_timeout_s

    def _on_command(self, msg: JointState, now: int) -> None:
        speeds = command_speeds(self, msg, self._max_speed_rads)
        if speeds is None:
            self.rejected_commands += 1
            return
        stamp_ns = command_time_ns(conversions.stamp_to_ns(msg.header.stamp), now)
        self._command_history.add(stamp_ns, speeds)
        window = self._landings.on_command(stamp_ns, speeds)
        if window is not None:
            start_ns = int(window[0])
            removes_bias = self.settings.pair.still_interval_s is not None  # remove_still_bias
            still = self._command_history.hover_before_ns(start_ns) if removes_bias else None
            self._pending_landing = LandingSpan((start_ns, int(window[1])), still)

    def _drain(self) -> None:
        started = time.perf_counter()
        now = now_ns(self)
        for command in take_commands(self._commands):
            self._on_command(command, now)
        turn, self._turn = self._turn, self._turn + 1
        io = self.pairs[turn % len(self.pairs)]
        for stream, add in ((io.predicted, io.pair.add_predicted), (io.measured, io.pair.add_measured)):
            taken = stream.take(now)
            if taken is not None:
                add(*taken)
        io.pair.drain()
        if turn // len(self.pairs) % self._sliding_every == 0:
            io.sliding = io.pair.sliding()
        pending = self._pending_landing
        if pending is not None:
            # every stream past the landing's end, or one of them silent: summarise what there is
            overdue = now - pending.window_ns[1] > self.settings.input_timeout_s * NS_PER_S
            if overdue or all(io.pair.covers(pending.window_ns[1]) for io in self.pairs):
                self.landings += 1
                self.landing_duration_s = (pending.window_ns[1] - pending.window_ns[0]) / NS_PER_S
                self._summaries_due = [(io, pending) for io in self.pairs]
                self._pending_landing = None
        if self._summaries_due:  # one pair per drain too: a lag search over a landing takes milliseconds
            self._summarise(*self._summaries_due.pop(0))
        self._drain_cost_max_s = max(self._drain_cost_max_s, time.perf_counter() - started)

    def _summarise(self, io: _PairIo, landing: LandingSpan) -> None:
        """One pair's summary of a landing (the bias over the hover before it): published, and logged on one line."""
        duration_s = (landing.window_ns[1] - landing.window_ns[0]) / NS_PER_S
        io.landing = io.pair.summarise(landing.window_ns, landing.still_ns)
        io.landing_publisher.publish(self._array({"sliding": None, "landing": io.landing}))
        m = io.landing.metrics
        if m is None:
            self.get_logger().warning(f"landing {self.landings} ({duration_s:.2f} s), {io.pair.name}: "
                                      f"no summary: {io.landing.reason}")
            return
        ratios = ("below noise: no ratios" if io.landing.below_noise else
                  f"max ratio {m.max_ratio:+.1%}, IQR ratio {m.iqr_ratio:+.1%}, r {m.pearson_r:.3f}")
        self.get_logger().info(
            f"landing {self.landings} ({duration_s:.2f} s), {io.pair.name}: max pred {m.max_pred:.4f} "
            f"meas {m.max_meas:.4f} m/s², IQR pred {m.iqr_pred:.4f} meas {m.iqr_meas:.4f} m/s², "
            f"RMSE {m.rmse:.4f} m/s², lag {m.lag_s * 1e3:.1f} ms, {ratios}"
        )

    def _array(self, reports: Mapping[str, WindowReport | None]) -> Float64MultiArrayLike:
        return conversions.labelled_array(self._types, self._labels, metric_values(reports))

    def _report(self) -> None:
        now = now_ns(self)
        statuses = []
        for io in self.pairs:
            reports = {"sliding": io.sliding, "landing": io.landing}
            io.metrics.publish(self._array(reports))
            statuses.append(self._status(io, now, reports))
        self._diagnostics.publish(now, statuses)

    def _status(self, io: _PairIo, now: int, reports: dict[str, WindowReport]) -> Status:
        c = io.pair.counters
        values: dict[str, object] = {
            "predicted topic": topics.predicted_imu(io.compared.point),
            "measured topic": topics.measured_imu(io.compared.sensor),
            "measured": c.measured, "paired": c.paired,
            "paired share": (c.paired + c.calibrating) / c.measured if c.measured else math.nan,
            "before prediction": c.before_prediction,
            "timed out": c.timed_out, "out of order": c.out_of_order, "calibrating": c.calibrating,
            "restarts": c.restarts, "rejected messages": io.predicted.rejected + io.measured.rejected,
            "last rejected": io.predicted.last_rejection or io.measured.last_rejection,
            "taken": " and ".join(f"{kind} {stream.source}" for kind, stream in
                                  (("prediction", io.predicted), ("measurement", io.measured))),
            "dropped in process (queue full)": io.predicted.dropped + io.measured.dropped,
            "still bias (m/s^2)": io.pair.bias_mps2, "still interval samples": io.pair.still_samples,
            "landings": self.landings, "last landing (s)": self.landing_duration_s,
            "max drain cost (s)": self._drain_cost_max_s,
            **io.predicted.delay.report("prediction stamp-to-take"),
            **io.measured.delay.report("measurement stamp-to-take"),
        }
        for window, report in reports.items():
            values[f"{window} below noise"] = report.below_noise
            for key in _SHOWN:
                values[f"{window} {key}"] = math.nan if report.metrics is None else getattr(report.metrics, key)
        name = f"{self.get_name()}: {io.pair.name}"
        stale = [kind for kind, stream in (("prediction", io.predicted), ("measurement", io.measured))
                 if stream.freshness.is_stale(now)]
        sliding = reports["sliding"]
        if stale:
            return Status(Level.STALE, name, f"no recent {' and '.join(stale)}", values=values)
        if sliding.metrics is None:
            return Status(Level.WARN, name, f"pairing: {sliding.reason}", values=values)
        if sliding.below_noise:
            return Status(Level.OK, name, "below noise: the prediction is within the sensor noise, no ratios",
                          values=values)
        return Status(Level.OK, name, "comparing", values=values)


def main(args: list[str] | None = None) -> int:
    return spin(lambda: [ComparatorNode()], args)
