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

"""The simulated robot in its own process: the same samples as in process, and a dead child is a bus fault."""
import signal
from dataclasses import replace

import numpy as np
import pytest

from hvtir_vibration.live.health import Level
from hvtir_vibration.live.imu_poller import SensorPoller
from hvtir_vibration.live.model_stepper import ModelStepper
from hvtir_vibration.live.simulated_imu import TruthModel, driver_factories, emulated_buses
from hvtir_vibration.live.simulated_robot import RobotSpec, SimulatedRobot
from hvtir_vibration.live.specs.imu_node import imu_node_settings
from hvtir_vibration.model import VibrationModel, load_config
from hvtir_vibration.model.offsets import apply_offsets
from hvtir_vibration.mpu6050.registers import GYRO_STARTUP_S, RESET_SETTLE_S

T0 = 1_700_000_000_000_000_000
POLL_NS = 10_000_000
SEED = 3


class Clock:
    """The node's clock, moved by hand: the drivers' sleeps (a chip's reset) and the polls move it."""

    def __init__(self):
        self.now = T0

    def sleep(self, seconds):
        self.now += int(seconds * 1e9)

    def s(self):
        return (self.now - T0) / 1e9

    def to_ros_ns(self, stamp_s):
        return T0 + np.round(np.asarray(stamp_s) * 1e9).astype(np.int64)


@pytest.fixture
def spec(tmp_path):
    settings = imu_node_settings({"source": "simulated"})
    sensors = tuple(replace(s, calibration_file=tmp_path / f"{s.name}.yaml") for s in settings.sensors)
    config = apply_offsets(load_config(settings.model_config_path), settings.simulated_offsets)
    return RobotSpec(config, sensors, SEED, 0.0, T0)


@pytest.fixture
def robot(spec):
    clock = Clock()
    made = SimulatedRobot(spec, lambda: clock.now)
    made.test_clock = clock
    yield made
    made.close()


def _stream(pollers, clock, polls, before_round):
    """Accel of every sensor over ``polls`` rounds; ``before_round(round)`` hands the inputs in."""
    accel = {p.settings.name: [] for p in pollers}
    for poll in range(polls):
        clock.now += POLL_NS
        before_round(poll)
        for poller in pollers:
            batch = poller.poll(lambda: clock.now, clock.to_ros_ns)
            if batch is not None:
                accel[poller.settings.name].append(batch.accel_mps2)
    return {name: np.vstack(parts) for name, parts in accel.items()}


def _speeds(poll):
    """A hover that steps down after 0.3 s: the samples must follow the commands on both sides."""
    return np.full(4, 700.0 if poll < 30 else 500.0)


def test_the_child_process_gives_the_samples_the_chips_give_in_process(spec, robot):
    clock = Clock()
    truth = TruthModel(ModelStepper(VibrationModel(spec.config, dt=1e-3), command_timeout_s=1.0), T0)
    buses, _ = emulated_buses(spec.sensors, truth, clock.s, clock.sleep, seed=SEED)
    factories = driver_factories(spec.sensors, buses, clock.s, clock.sleep)
    local = [SensorPoller(s, factories[s.name]) for s in spec.sensors]
    for poller in local:
        poller.open(clock.now)
    clock.sleep(RESET_SETTLE_S)  # the chips' resets, which their first reads then wake

    def hand_in_process(poll):
        with truth.lock:
            truth.stepper.on_command(clock.now, _speeds(poll), clock.now)

    expected = _stream(local, clock, 60, hand_in_process)

    far = robot.test_clock
    buses = {bus: robot.bus(bus) for bus in spec.buses}
    factories = driver_factories(spec.sensors, buses, robot.clock_s, far.sleep)
    remote = [SensorPoller(s, factories[s.name]) for s in spec.sensors]
    for poller in remote:
        poller.open(far.now)
    far.sleep(RESET_SETTLE_S)

    def hand_to_child(poll):
        robot.command(_speeds(poll), far.now)
        for bus in spec.buses:
            robot.send_inputs(bus)

    got = _stream(remote, far, 60, hand_to_child)
    for name, accel in expected.items():
        assert len(accel) > 500
        np.testing.assert_array_equal(got[name], accel)  # the same chips, noise and truth, bit for bit
    assert np.std(expected["gripper"][:, 2][-200:]) != np.std(expected["gripper"][:, 2][:200])
    stats = robot.stats()
    assert stats.cpu_s > 0.0 and 0.0 < stats.sampling_cpu_s <= stats.cpu_s
    # what the diagnostics read: kept by a bus reader between its polls, once a period
    assert robot.latest_stats is None and robot.cpu_share() == 0.0
    robot.keep_stats(spec.buses[0], period_s=60.0)
    first = robot.latest_stats
    robot.keep_stats(spec.buses[-1], period_s=60.0)  # within the period: not asked again
    assert first is not None and robot.latest_stats is first and robot.cpu_share() == 0.0
    robot.keep_stats(spec.buses[-1], period_s=0.0)
    latest = robot.latest_stats
    assert latest is not None and latest is not first and latest.cpu_s >= first.cpu_s
    assert robot.cpu_share() >= 0.0


def test_ctrl_c_is_the_nodes_and_a_dead_robot_is_a_sensor_down(spec, robot):
    clock = robot.test_clock
    factories = driver_factories(spec.sensors, {bus: robot.bus(bus) for bus in spec.buses}, robot.clock_s,
                                 clock.sleep)
    poller = SensorPoller(spec.sensors[0], factories[spec.sensors[0].name], reopen_interval_s=0.5)
    poller.open(clock.now)
    clock.sleep(RESET_SETTLE_S)
    robot._process.send_signal(signal.SIGINT)  # a Ctrl-C reaches the whole process group
    # the first poll after the reset wakes the chip, the first after its start-up starts its FIFO afresh
    for wait_ns in (POLL_NS, int(GYRO_STARTUP_S * 1e9), POLL_NS):
        clock.now += wait_ns
        batch = poller.poll(lambda: clock.now, clock.to_ros_ns)
    assert batch is not None and 9 <= len(batch) <= 10  # a period since the wake, as the chip's phase falls
    assert robot.alive
    robot._process.kill()
    robot._process.wait()
    clock.now += POLL_NS
    assert poller.poll(lambda: clock.now, clock.to_ros_ns) is None
    status = poller.status(clock.now)
    assert status.level is Level.ERROR and "simulated robot gone" in status.message
