"""comparator_node: predicted against measured vibration per sensor pair, streamed as metrics.

Subscribes (best effort, as sensor data, so any publisher is heard): ``hvtir/model/<point>/imu``
and ``hvtir/imu/<sensor>/data_raw``.  Publishes per pair ``hvtir/comparator/<sensor>/metrics``
(Float64MultiArray, labels in the layout, reliable depth 10) and the metrics and pairing
counters on /diagnostics.  Pairing is :class:`~hvtir_vibration.live.pairing.LivePair`.
"""
from __future__ import annotations

import math

from rclpy.node import Node
from sensor_msgs.msg import Imu

from hvtir_vibration import conversions, topics
from hvtir_vibration.compare import MeasuredVibration, PairMetrics
from hvtir_vibration.conversions import MessageError
from hvtir_vibration.live.health import FreshnessMonitor, Level, Status
from hvtir_vibration.live.pairing import LivePair, metric_labels, metric_values
from hvtir_vibration.live.specs import COMPARATOR_NODE, ComparedPair, comparator_node_settings
from hvtir_vibration.nodes.ros_types import rclpy_types
from hvtir_vibration.nodes.runtime import (
    COMMAND_QOS, SENSOR_QOS, DiagnosticsPublisher, declare, now_ns, on_dynamic_change, spin,
)

NODE_NAME = "comparator_node"
#: Pairing runs in batches this often (s): per message it would rebuild the prediction arrays at 1 kHz.
DRAIN_PERIOD_S = 0.05
#: Metrics shown on /diagnostics (all of them go to the numeric topic).
_SHOWN = ("max_pred", "max_meas", "max_ratio", "iqr_pred", "iqr_meas", "iqr_ratio", "rmse", "pearson_r", "n")


class _PairIo:
    def __init__(self, pair: LivePair, compared: ComparedPair, timeout_s: float, publisher):  # noqa: ANN001
        self.pair = pair
        self.compared = compared
        self.predicted = FreshnessMonitor(timeout_s)
        self.measured = FreshnessMonitor(timeout_s)
        self.publisher = publisher
        self.rejected = 0


class ComparatorNode(Node):
    def __init__(self, **node_options):  # noqa: ANN003 - rclpy Node keyword options
        super().__init__(NODE_NAME, **node_options)
        settings = comparator_node_settings(declare(self, COMPARATOR_NODE))
        self.settings = settings
        types = rclpy_types()
        self._types = types
        self._labels = metric_labels()
        self.pairs: list[_PairIo] = []
        for compared in settings.pairs:
            vibration = MeasuredVibration(compared.mounting, gravity_mps2=settings.gravity_mps2)
            io = _PairIo(
                LivePair(compared.name, vibration, settings.pair), compared, settings.input_timeout_s,
                self.create_publisher(types.Float64MultiArray, topics.comparison_metrics(compared.name), COMMAND_QOS),
            )
            self.pairs.append(io)
            self.create_subscription(
                Imu, topics.predicted_imu(compared.point), lambda m, io=io: self._on_imu(io, m, True),
                SENSOR_QOS,
            )
            self.create_subscription(
                Imu, topics.measured_imu(compared.sensor), lambda m, io=io: self._on_imu(io, m, False),
                SENSOR_QOS,
            )
        self._diagnostics = DiagnosticsPublisher(self)
        self.create_timer(DRAIN_PERIOD_S, self._drain)
        self.create_timer(settings.report_period_s, self._report)
        on_dynamic_change(self, COMPARATOR_NODE, self._on_parameter)

    def _on_parameter(self, name: str, value: object) -> None:
        if name == "input_timeout_s":
            for io in self.pairs:
                io.predicted.timeout_s = io.measured.timeout_s = float(value)  # type: ignore[arg-type]

    def _on_imu(self, io: _PairIo, msg: Imu, predicted: bool) -> None:
        try:
            stamp_ns, accel = conversions.imu_specific_force(msg)
        except MessageError as exc:
            io.rejected += 1
            self.get_logger().warning(f"{io.pair.name}: Imu ignored: {exc}", throttle_duration_sec=5.0)
            return
        now = now_ns(self)
        if predicted:
            io.predicted.mark(now)
            io.pair.add_predicted([stamp_ns], accel[None, :])
        else:
            io.measured.mark(now)
            io.pair.add_measured([stamp_ns], accel[None, :])

    def _drain(self) -> None:
        for io in self.pairs:
            io.pair.drain()

    def _report(self) -> None:
        now = now_ns(self)
        statuses = []
        for io in self.pairs:
            io.pair.drain()
            metrics = io.pair.metrics()
            io.publisher.publish(conversions.labelled_array(self._types, self._labels, metric_values(metrics)))
            statuses.append(self._status(io, now, metrics))
        self._diagnostics.publish(now, statuses)

    def _status(self, io: _PairIo, now: int, metrics: dict[str, PairMetrics | None]) -> Status:
        c = io.pair.counters
        values: dict[str, object] = {
            "predicted topic": topics.predicted_imu(io.compared.point),
            "measured topic": topics.measured_imu(io.compared.sensor),
            "paired": c.paired, "before prediction": c.before_prediction, "timed out": c.timed_out,
            "out of order": c.out_of_order, "calibrating": c.calibrating, "restarts": c.restarts,
            "rejected messages": io.rejected, "still bias (m/s^2)": io.pair.bias_mps2,
        }
        for window, m in metrics.items():
            for key in _SHOWN:
                values[f"{window} {key}"] = math.nan if m is None else getattr(m, key)
        name = f"{NODE_NAME}: {io.pair.name}"
        stale = [kind for kind, monitor in (("prediction", io.predicted), ("measurement", io.measured))
                 if monitor.is_stale(now)]
        if stale:
            return Status(Level.STALE, name, f"no recent {' and '.join(stale)}", values=values)
        if metrics["sliding"] is None:
            return Status(Level.WARN, name, "pairing: not enough samples yet", values=values)
        return Status(Level.OK, name, "comparing", values=values)


def main(args: list[str] | None = None) -> int:
    return spin(lambda: [ComparatorNode()], args)
