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

"""imu_node: N MPU6050s (or emulated ones) published as REP 145 ``data_raw`` with FIFO stamps.

Per sensor: ``hvtir/imu/<name>/data_raw`` (Imu) and ``hvtir/imu/<name>/temperature``
(Temperature), both best effort (``runtime.SENSOR_QOS``), the samples as pre-serialised
CDR, published by each I2C bus's reader thread as soon as they are read
(:class:`~hvtir_vibration.live.bus_reader.BusReader`); service ``hvtir/imu/<name>/calibrate``
(Trigger, a coroutine: it awaits the samples the reader gathers); health on /diagnostics.
``source: simulated`` replaces the I2C buses by emulated chips that measure a second,
offset model driven by the rotor commands (a dry run), their transfers taking their wire time;
the chips and their model run in a child process (``live.simulated_robot``), as silicon
beside the node's interpreter rather than on it.
Polling, faults and calibration are :class:`~hvtir_vibration.live.imu_poller.SensorPoller`.
"""
from __future__ import annotations

import functools
import time
from collections.abc import Callable, Generator
from typing import TYPE_CHECKING

import numpy as np
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.subscription import Subscription
from std_srvs.srv import Trigger

from hvtir_vibration import conversions, topics
from hvtir_vibration.arrays import FloatArray, IntArray
from hvtir_vibration.cdr import imu_encoder
from hvtir_vibration.conversions import MessageError
from hvtir_vibration.live.bus_reader import BusReader
from hvtir_vibration.live.imu_poller import (
    CalibrationRun,
    SensorBatch,
    SensorPoller,
    SensorSettings,
    configured_driver,
)
from hvtir_vibration.model.offsets import apply_offsets
from hvtir_vibration.live.simulated_imu import driver_factories
from hvtir_vibration.live.simulated_robot import RobotSpec, SimulatedRobot
from hvtir_vibration.live.specs.imu_node import IMU_NODE, ImuNodeSettings, imu_node_settings, sensor_specs
from hvtir_vibration.model import GRIPPERS, load_config
from hvtir_vibration.live.health import Level, Status
from hvtir_vibration.mpu6050 import Mpu6050, Mpu6050Error
from hvtir_vibration.nodes.ros_types import rclpy_types
from hvtir_vibration.nodes.runtime import (
    STATIC_TRANSFORM_QOS, DiagnosticsPublisher, EncodedStream, PolledGroup, contact_subscription, declare, now_ns,
    polled_commands, publisher, sensor_publisher, spin, streams_status, take_commands,
)

if TYPE_CHECKING:
    from rclpy.publisher import Publisher
    from typing_extensions import Unpack  # typing's own from Python 3.11

    from hvtir_vibration.nodes.runtime import NodeOptions

NODE_NAME = "imu_node"
#: Wait for the calibration samples at most this many times their nominal duration (plus 1 s).
CALIBRATION_PATIENCE = 3.0


class _SensorIo:

    def __init__(self, poller: SensorPoller, data: EncodedStream, temperature: Publisher):
        self.poller = poller
        self.data = data
        self.temperature = temperature


class _Until:
    """Awaitable that is done once ``condition()`` holds: rclpy's executor resumes a waiting
    coroutine on every wake-up (the bus reader wakes it when the samples are in), so no thread
    blocks meanwhile."""

    def __init__(self, condition: Callable[[], bool]):
        self._condition = condition

    def __await__(self) -> Generator[None, None, None]:
        while not self._condition():
            yield


class ImuNode(Node):

    def __init__(self, **node_options: Unpack[NodeOptions]):
        super().__init__(NODE_NAME, **node_options)
        node_values = declare(self, IMU_NODE)
        values = dict(node_values)
        for index, name in enumerate(node_values["sensors"]):  # type: ignore[arg-type]
            values.update(declare(self, sensor_specs(str(name), index)))
        settings = imu_node_settings(values)
        self.settings = settings
        self._robot: SimulatedRobot | None = None  # the simulated source's
        #: the simulated robot's rotor commands, subscribed once its chips are read (``_start_readers``)
        self._robot_commands: Subscription | None = None
        factories, self._to_ros_ns = self._sources(settings)
        types = rclpy_types()
        self._types = types
        self.sensors: list[_SensorIo] = []
        for sensor in settings.sensors:
            poller = SensorPoller(sensor, factories[sensor.name], reopen_interval_s=settings.reopen_interval_s)
            io = _SensorIo(
                poller,
                EncodedStream(self, types.Imu, topics.measured_imu(sensor.name), imu_encoder(
                    sensor.frame_id, gyro=sensor.chip.fifo_gyro,
                    accel_stddev_mps2=sensor.accel_stddev_mps2, gyro_stddev_rads=sensor.gyro_stddev_rads,
                )),
                sensor_publisher(self, types.Temperature, topics.measured_temperature(sensor.name)),
            )
            self.sensors.append(io)
            self.create_service(
                Trigger, topics.calibration_service(sensor.name),
                functools.partial(self._calibrate, io),  # a partial of a coroutine stays one for rclpy
                # a pending coroutine holds its mutually exclusive group: not the other timers'
                callback_group=MutuallyExclusiveCallbackGroup(),
            )
        opened = now_ns(self)
        # each sensor frame on the link it is mounted on, latched as tf2's static broadcaster does:
        # a recording keeps the mountings, so replay reads the data as the robot was built
        self._static_transforms = publisher(self, types.TFMessage, topics.TF_STATIC, STATIC_TRANSFORM_QOS)
        self._static_transforms.publish(conversions.static_transforms(
            types, opened, [sensor.mount for sensor in settings.sensors]))
        for io in self.sensors:  # all before the first poll, which restarts their FIFOs together
            io.poller.open(opened)
        self._io = {io.poller.settings.name: io for io in self.sensors}
        self.readers = [
            BusReader(f"i2c-{bus}", [io.poller for io in self.sensors if io.poller.settings.bus == bus],
                      settings.poll_period_s, lambda: now_ns(self), self._to_ros_ns,
                      lambda poller, batch: self._publish(self._io[poller.settings.name], batch),
                      settings.temperature_period_s,
                      # the simulated robot takes its commands just before its chips are read: taken
                      # on the executor's thread, most came after it had stepped past their stamps
                      # (every command rewound it, doubling the emulation's CPU)
                      None if self._robot is None else functools.partial(self._hand_robot_inputs, bus),
                      shared_transfers=settings.shared_transfers)
            for bus in dict.fromkeys(s.bus for s in settings.sensors)
        ]
        self._diagnostics = DiagnosticsPublisher(self)
        self.create_timer(settings.temperature_period_s, self._publish_temperatures)
        self.create_timer(settings.diagnostics_period_s, self._publish_diagnostics)
        # the readers start with the executor, not here: in bringup the nodes built after this one
        # (and the in-process hand-over made after them all) would miss the first samples, and the
        # comparator would count its still interval from a later first sample than a recording does
        self._start_timer = self.create_timer(0.0, self._start_readers)
        self.get_logger().info(
            f"{'simulated' if settings.simulated else 'hardware'} source, sensors "
            + ", ".join(f"{s.name} (i2c-{s.bus} 0x{s.address:02x})" for s in settings.sensors)
        )

    @property
    def encoded_streams(self) -> list[EncodedStream]:
        return [io.data for io in self.sensors]

    # -- sources -------------------------------------------------------------------------
    def _sources(self, settings: ImuNodeSettings) -> tuple[dict[str, Callable[[], Mpu6050]], Callable]:
        if not settings.simulated:
            def to_ros_ns(stamp_s: FloatArray) -> IntArray:
                # driver stamps are time.monotonic(): shift them by the present ROS-minus-monotonic offset
                offset_ns = now_ns(self) - time.monotonic_ns()
                return conversions.seconds_to_ns_array(stamp_s) + offset_ns

            return {s.name: _hardware_driver(s) for s in settings.sensors}, to_ros_ns
        config = apply_offsets(load_config(settings.model_config_path), settings.simulated_offsets)
        epoch_ns = now_ns(self)
        robot = SimulatedRobot(
            RobotSpec(config, settings.sensors, settings.simulated_seed, settings.simulated_bus_hz, epoch_ns),
            lambda: now_ns(self))
        self._robot = robot
        for gripper in GRIPPERS:
            contact_subscription(self, gripper, functools.partial(robot.contact, gripper))
        self.get_logger().info("simulated truth model offsets: " + ", ".join(settings.simulated_offsets))
        factories = driver_factories(settings.sensors, {bus: robot.bus(bus) for bus in robot.buses},
                                     robot.clock_s, time.sleep)
        return factories, lambda stamp_s: epoch_ns + conversions.seconds_to_ns_array(stamp_s)

    def _start_readers(self) -> None:
        self.destroy_timer(self._start_timer)
        if self._robot is not None:
            # only now: a rotor profile waits for its subscribers (wait_for_subscribers) before it
            # plays the landing, and one made with the robot counted imu_node as ready while it
            # still opened its chips, 1.9 s on a loaded VM: the comparator's still interval
            # after the first sample then ran into the landing
            self._robot_commands = polled_commands(self, PolledGroup())
        for reader in self.readers:
            reader.start()

    def destroy_node(self) -> None:
        """Stop the bus readers first (they publish on this node's publishers), then their chips and robot."""
        for reader in self.readers:
            reader.stop()
            for poller in reader.pollers:
                poller.close()  # its /dev/i2c-N, left open before
        if self._robot is not None:
            self._robot.close()
        super().destroy_node()

    # -- publishing ----------------------------------------------------------------------
    def _hand_robot_inputs(self, bus: int) -> None:
        """The commands and contacts since the last poll to the simulated robot (on ``bus``'s reader)."""
        robot, subscription = self._robot, self._robot_commands
        assert robot is not None and subscription is not None
        for msg in take_commands(subscription):
            try:
                robot.command(conversions.rotor_speeds(msg, topics.ROTOR_JOINTS, robot.max_speed_rads),
                              conversions.stamp_to_ns(msg.header.stamp))
            except MessageError as exc:
                self.get_logger().warning(f"rotor command ignored: {exc}", throttle_duration_sec=5.0)
        try:
            robot.send_inputs(bus)
            robot.keep_stats(bus, self.settings.diagnostics_period_s)
        except OSError:
            pass  # the robot is gone: its transfers fail next and say so, the reader must go on

    def _publish(self, io: _SensorIo, batch: SensorBatch) -> None:
        """On the bus reader's thread, as soon as a batch is read (rclpy publishers may be used from any thread)."""
        values = batch.accel_mps2 if batch.gyro_rads is None else np.hstack([batch.accel_mps2, batch.gyro_rads])
        try:
            io.data.publish(batch.stamps_ns, values)
        except _rclpy.RCLError:
            # Ctrl-C shuts the context down before destroy_node stops this thread: drop the batch then
            if self.context.ok():
                raise
            return
        run = io.poller.calibration_run
        if run is not None and run.complete and self.executor is not None:
            self.executor.wake()  # the calibrate coroutine waits for the executor's next wake-up

    def _publish_temperatures(self) -> None:
        """The latest temperature each bus reader read (a read here would share the bus with the reader)."""
        for reader in self.readers:
            for poller in reader.pollers:
                latest = reader.temperature(poller.settings.name)
                if latest is not None:
                    self._io[poller.settings.name].temperature.publish(conversions.temperature(
                        self._types, latest[0], poller.settings.frame_id, latest[1]))

    def _publish_diagnostics(self) -> None:
        now = now_ns(self)
        statuses = []
        # by a failure: a reader not started yet is not alive either
        stopped = {id(poller): reader.failure for reader in self.readers if reader.failure for poller in reader.pollers}
        for io in self.sensors:
            with io.poller.lock:
                statuses.append(io.poller.status(now, stopped.get(id(io.poller), ""), node=self.get_name()))
        statuses += [reader.status(self.get_name()) for reader in self.readers]
        statuses.append(streams_status(self.get_name(), self.encoded_streams))
        if self._robot is not None:
            statuses.append(self._simulation_status(self._robot))
        self._diagnostics.publish(now, statuses)

    def _simulation_status(self, robot: SimulatedRobot) -> Status:
        """What the simulated robot's process costs (none of it on this node's interpreter)."""
        name = f"{self.get_name()}: simulated source"
        if not robot.alive:
            return Status(Level.ERROR, name, "simulated robot process down: its sensors fail with EIO")
        stats = robot.latest_stats  # kept by the bus readers: asking here would wait for a bus
        if stats is None:
            return Status(Level.OK, name, "emulated chips measuring the offset model: no figures yet")
        return Status(Level.OK, name, "emulated chips measuring the offset model, in a process of their own",
                      values={"simulated robot process CPU (cores)": robot.cpu_share(),
                              "emulated sampling CPU total (s)": stats.sampling_cpu_s,
                              "simulated robot: late commands rewound": stats.rewound_inputs,
                              "simulated robot: commands too late to rewind": stats.late_inputs})

    # -- calibration service ---------------------------------------------------------------
    async def _calibrate(self, io: _SensorIo, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """Waits (without blocking the executor) while the bus reader gathers the still samples."""
        poller = io.poller
        if poller.calibration_run is not None:
            response.success, response.message = False, f"{poller.settings.name}: a calibration is already running"
            return response
        run = CalibrationRun(self.settings.calibration_samples)
        with poller.lock:  # its bus reader adds every poll's samples to the run
            poller.calibration_run = run
        patience_s = CALIBRATION_PATIENCE * run.sample_count * poller.settings.chip.sample_period_s + 1.0
        deadline = time.monotonic() + patience_s
        try:
            await _Until(lambda: run.complete or time.monotonic() > deadline)
            if not run.complete:
                response.success = False
                response.message = f"{poller.settings.name}: too few samples arrived ({poller.last_error or 'no data'})"
                return response
            with poller.lock:
                calibration = poller.finish_calibration(run)
        except Mpu6050Error as exc:
            response.success, response.message = False, f"{poller.settings.name}: {exc}"
            return response
        finally:
            with poller.lock:
                poller.calibration_run = None
        response.success = True
        gyro = calibration.gyro_bias_rads
        response.message = (
            f"{poller.settings.name}: accel bias {np.round(calibration.accel_bias_mps2, 4).tolist()} m/s², "
            + ("gyro bias not measured (no gyro in the FIFO)" if gyro is None
               else f"gyro bias {np.round(gyro, 5).tolist()} rad/s")
            + f", saved to {poller.settings.calibration_file}"
        )
        self.get_logger().info(response.message)
        return response


def _hardware_driver(sensor: SensorSettings) -> Callable[[], Mpu6050]:
    def open_driver() -> Mpu6050:
        try:
            from smbus2 import SMBus
        except ImportError as exc:  # raised in the bus reader, it would end its thread: report it instead
            raise Mpu6050Error(f"the hardware source needs smbus2: {exc}") from None

        return configured_driver(
            lambda: Mpu6050(None, sensor.address, bus_factory=lambda: SMBus(sensor.bus), wait_for_reset=False), sensor)

    return open_driver


def main(args: list[str] | None = None) -> int:
    return spin(lambda: [ImuNode()], args)
