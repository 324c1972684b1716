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

"""The simulated source's robot in a process of its own, its chips behind a stand-in for i2c-dev.

On a robot the chips are silicon, and a FIFO read blocks in the kernel's ioctl with Python's
GIL released: the node's interpreter pays for the driver only.  Emulated in the node's
process, the robot (an offset model stepped at 1 kHz, a datasheet signal chain per chip)
made its samples on the node's interpreter instead: 0.3 of a core of ``bringup``'s one
core on 2026-12-18's VM, and the bus readers queued for the GIL behind it.  So the
simulated source runs it as a child process (``python -m hvtir_vibration.live.simulated_robot``)
with a socket per I2C bus.  The driver is given a :class:`RemoteBus`, which has smbus2's
methods: each transfer is a round trip that blocks its bus reader as the ioctl would,
and the chips see it at the time of the node's clock sent with it.

The rotor commands and contacts the node receives are sent with the next poll of a bus,
before its transfers (as ``BusReader.before_poll`` hands them over in process), so the
robot's model has them before its chips are read and rarely rewinds.  If the child dies,
every transfer fails with EIO: the sensors go down on ``/diagnostics`` and the node runs on.
"""
from __future__ import annotations

import contextlib
import ctypes
import errno
import math
import os
import pickle
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.conversions import NS_PER_S
from hvtir_vibration.errors import HvtirError
from hvtir_vibration.live.gc_pauses import freeze_startup
from hvtir_vibration.live.imu_poller import SensorSettings
from hvtir_vibration.live.model_stepper import ModelStepper
from hvtir_vibration.live.simulated_imu import TruthModel, emulated_buses
from hvtir_vibration.model import ModelConfig, VibrationModel
from hvtir_vibration.mpu6050 import EmulatedBus
from hvtir_vibration.mpu6050.link import I2C_M_RD

if TYPE_CHECKING:
    from smbus2 import i2c_msg

#: How long :meth:`SimulatedRobot.close` waits for the child to end before it kills it (s).
CLOSE_TIMEOUT_S = 2.0
T = TypeVar("T")
#: The child's program: this module imported by name (run as ``-m`` it would be ``__main__``, and
#: the stats it sends back would unpickle as classes the node does not have).
_CHILD = "import sys; from hvtir_vibration.live.simulated_robot import main; main(sys.argv[1:])"


@dataclass(frozen=True)
class RobotSpec:
    """What the child builds: the "real" robot's model (offsets applied) and its chips."""

    config: ModelConfig
    sensors: tuple[SensorSettings, ...]
    seed: int  # of the chips' errors and noise
    bus_hz: float  # I2C clock at which transfers take their wire time; 0: none
    epoch_ns: int  # the node's clock at 0 s of the chips' clock

    @property
    def buses(self) -> list[int]:
        """The I2C buses, in the order the child's sockets come."""
        return list(dict.fromkeys(sensor.bus for sensor in self.sensors))


@dataclass(frozen=True)
class RobotStats:
    """What the simulated robot has cost and done so far."""

    cpu_s: float  # the child process's CPU
    sampling_cpu_s: float  # of which the chips making their samples
    rewound_inputs: int  # commands stamped inside the span its model had stepped: stepped again
    late_inputs: int  # commands too late to rewind


# -- requests: the node's clock (s since epoch) comes with every transfer ----------------

@dataclass(frozen=True)
class _Read:
    now_s: float
    address: int
    register: int
    length: int


@dataclass(frozen=True)
class _Write:
    now_s: float
    address: int
    register: int
    value: int


@dataclass(frozen=True)
class _Transfer:
    now_s: float
    messages: tuple[tuple[int, int, int, bytes], ...]  # (address, flags, length, bytes written)


@dataclass(frozen=True)
class RotorCommand:
    received_ns: int
    speeds_rads: FloatArray
    stamp_ns: int


@dataclass(frozen=True)
class ContactChange:
    received_ns: int
    gripper: str
    engaged: bool


@dataclass(frozen=True)
class _Inputs:
    commands: tuple[RotorCommand, ...]
    contacts: tuple[ContactChange, ...]


@dataclass(frozen=True)
class _StatsRequest:
    pass


_Request = _Read | _Write | _Transfer | _Inputs | _StatsRequest


@dataclass(frozen=True)
class _Reply:
    value: object = None
    error: tuple[int, str] | None = None  # (errno, text) of the OSError the transfer raised


def _gone(exc: BaseException) -> OSError:
    """What a transfer raises once the child's socket has failed: EIO, as a bus fault."""
    return OSError(errno.EIO, f"simulated robot gone ({type(exc).__name__}: {exc})")


class _Messages:
    """Pickled objects over a stream socket, each behind its length.

    A message that has arrived whole is taken in one read, as a transfer on a robot returns
    from one ioctl: multiprocessing's ``Connection`` reads a header and then the body, and each
    read gives up Python's GIL, so a bus reader on a busy interpreter queued for it once more
    per transfer than it would on silicon.
    """

    _LENGTH = struct.Struct("<I")

    def __init__(self, sock: socket.socket):
        self._socket = sock
        self._buffer = bytearray()

    def send(self, message: object) -> None:
        data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
        self._socket.sendall(self._LENGTH.pack(len(data)) + data)

    def recv(self) -> object:
        """The next message; EOFError once the other end has closed."""
        while True:
            if len(self._buffer) >= self._LENGTH.size:
                (size,) = self._LENGTH.unpack_from(self._buffer)
                end = self._LENGTH.size + size
                if len(self._buffer) >= end:
                    message = pickle.loads(self._buffer[self._LENGTH.size:end])
                    del self._buffer[:end]
                    return message
            chunk = self._socket.recv(1 << 16)
            if not chunk:
                raise EOFError("the other end closed the socket")
            self._buffer += chunk

    def close(self) -> None:
        self._socket.close()


class _Channel:
    """One socket to the child, used by one thread at a time (its bus reader, or a status request)."""

    def __init__(self, messages: _Messages):
        self._messages = messages
        self._lock = threading.Lock()

    def call(self, request: _Request, kind: type[T]) -> T:
        """The child's answer to ``request``; its ``OSError`` raised here, and EIO if the child is gone."""
        with self._lock:
            try:
                self._messages.send(request)
                reply = self._messages.recv()
            except (OSError, EOFError) as exc:
                raise _gone(exc) from None
        if not isinstance(reply, _Reply):
            raise OSError(errno.EIO, f"simulated robot sent a {type(reply).__name__}, not a reply")
        if reply.error is not None:
            raise OSError(*reply.error)
        if not isinstance(reply.value, kind):
            raise OSError(errno.EIO, f"simulated robot answered {type(reply.value).__name__}, not {kind.__name__}")
        return reply.value

    def tell(self, message: _Request) -> None:
        """Send ``message``, which has no answer (EIO if the child is gone)."""
        with self._lock:
            try:
                self._messages.send(message)
            except OSError as exc:
                raise _gone(exc) from None

    def close(self) -> None:
        with self._lock:
            self._messages.close()


class RemoteBus:
    """One I2C bus of the simulated robot, with the ``smbus2.SMBus`` methods the driver uses."""

    def __init__(self, channel: _Channel, clock_s: Callable[[], float]):
        self._channel = channel
        self._clock_s = clock_s

    def read_i2c_block_data(self, i2c_addr: int, register: int, length: int, force: bool | None = None) -> list[int]:
        return list(self._channel.call(_Read(self._clock_s(), i2c_addr, register, length), bytes))

    def write_byte_data(self, i2c_addr: int, register: int, value: int, force: bool | None = None) -> None:
        self._channel.call(_Write(self._clock_s(), i2c_addr, register, value), type(None))

    def i2c_rdwr(self, *i2c_msgs: i2c_msg) -> None:
        messages = tuple((m.addr, m.flags, m.len, b"" if m.flags & I2C_M_RD else bytes(m)) for m in i2c_msgs)
        reads = self._channel.call(_Transfer(self._clock_s(), messages), list)
        for message, data in zip([m for m in i2c_msgs if m.flags & I2C_M_RD], reads):
            ctypes.memmove(message.buf, bytes(data), message.len)

    def close(self) -> None:
        """Nothing: the bus belongs to the robot, which outlives a driver closed on a fault."""


class SimulatedRobot:
    """The child process, its buses, and the inputs on their way to it."""

    def __init__(self, spec: RobotSpec, clock_ns: Callable[[], int]):
        self.epoch_ns = spec.epoch_ns
        #: rad/s: a faster command is refused before it reaches the child (its model would go NaN)
        self.max_speed_rads = spec.config.rotors.max_speed
        self._clock_ns = clock_ns
        pairs = [socket.socketpair() for _ in spec.buses]
        package_root = str(Path(__file__).resolve().parents[2])
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [package_root, os.environ.get("PYTHONPATH")])))
        self._process = subprocess.Popen(
            [sys.executable, "-c", _CHILD, *(str(theirs.fileno()) for _, theirs in pairs)],
            stdin=subprocess.PIPE, pass_fds=[theirs.fileno() for _, theirs in pairs], env=env,
        )
        assert self._process.stdin is not None
        try:
            with self._process.stdin:
                pickle.dump(spec, self._process.stdin)
        except BrokenPipeError:
            code = self._process.wait()
            raise HvtirError(f"the simulated robot's process ended as it started (exit code {code}; "
                             "its traceback is above)") from None
        self._channels: dict[int, _Channel] = {}
        for bus, (ours, theirs) in zip(spec.buses, pairs):
            theirs.close()
            self._channels[bus] = _Channel(_Messages(ours))
        self._commands: list[RotorCommand] = []
        self._contacts: list[ContactChange] = []
        self._inputs_lock = threading.Lock()
        self._stats_lock = threading.Lock()
        self._stats_asked_at = -math.inf  # monotonic s
        #: (monotonic s, stats) of the child's last two answers to :meth:`keep_stats`, newest last
        self._kept_stats: list[tuple[float, RobotStats]] = []

    @property
    def buses(self) -> list[int]:
        return list(self._channels)

    def clock_s(self) -> float:
        """The chips' and drivers' clock: seconds of the node's clock since ``epoch_ns``."""
        return (self._clock_ns() - self.epoch_ns) / NS_PER_S

    def bus(self, number: int) -> RemoteBus:
        return RemoteBus(self._channels[number], self.clock_s)

    def command(self, speeds_rads: FloatArray, stamp_ns: int) -> None:
        """A rotor command the node received (any thread); the robot gets it with the next poll."""
        with self._inputs_lock:
            self._commands.append(RotorCommand(self._clock_ns(), np.asarray(speeds_rads, dtype=float), int(stamp_ns)))

    def contact(self, gripper: str, engaged: bool) -> None:
        with self._inputs_lock:
            self._contacts.append(ContactChange(self._clock_ns(), gripper, bool(engaged)))

    def send_inputs(self, bus: int) -> None:
        """Hand what came since the last poll to the robot, on ``bus``'s channel (its reader's thread)."""
        with self._inputs_lock:
            commands, self._commands = tuple(self._commands), []
            contacts, self._contacts = tuple(self._contacts), []
        if commands or contacts:  # no answer to wait for: one round trip less per poll
            self._channels[bus].tell(_Inputs(commands, contacts))

    def stats(self, bus: int | None = None) -> RobotStats:
        """The child's answer now, on ``bus``'s channel (default: the first bus's); blocks for its round trip."""
        channel = self._channels[next(iter(self._channels)) if bus is None else bus]
        return channel.call(_StatsRequest(), RobotStats)

    def keep_stats(self, bus: int, period_s: float) -> None:
        """Ask the child for its stats on ``bus``'s reader thread, if the last kept are ``period_s`` old.

        The node's diagnostics read :attr:`latest_stats` rather than ask: asked from the
        executor's thread, the request waited for the channel behind the bus reader's
        transfers and held every callback 5-10 ms (2026-12-18's VM).
        """
        with self._stats_lock:  # not held over the round trip, which the diagnostics would wait for
            if time.monotonic() - self._stats_asked_at < period_s:
                return
            self._stats_asked_at = time.monotonic()
        stats = self.stats(bus)
        with self._stats_lock:
            self._kept_stats = [*self._kept_stats[-1:], (time.monotonic(), stats)]

    @property
    def latest_stats(self) -> RobotStats | None:
        """The child's last answer to :meth:`keep_stats` (None before one)."""
        with self._stats_lock:
            return self._kept_stats[-1][1] if self._kept_stats else None

    def cpu_share(self) -> float:
        """The child's CPU (cores) between its last two answers to :meth:`keep_stats` (0 before two)."""
        with self._stats_lock:
            if len(self._kept_stats) < 2:
                return 0.0
            (then, before), (now, after) = self._kept_stats
        return (after.cpu_s - before.cpu_s) / (now - then) if now > then else 0.0

    @property
    def alive(self) -> bool:
        return self._process.poll() is None

    def close(self) -> None:
        """End the child: its sockets close, it leaves; killed if it has not within CLOSE_TIMEOUT_S."""
        for channel in self._channels.values():
            channel.close()
        try:
            self._process.wait(CLOSE_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            self._process.kill()
            self._process.wait()


# -- the child ---------------------------------------------------------------------------

class _Robot:
    """The child's side: the model, the chips of every bus, and what each request does."""

    def __init__(self, spec: RobotSpec):
        self._now = threading.local()  # per bus thread: the node's time its request came with
        self._now.s = 0.0
        self.truth = TruthModel(ModelStepper(VibrationModel(spec.config, dt=1e-3), command_timeout_s=1.0),
                                spec.epoch_ns)
        self.buses, self.chips = emulated_buses(spec.sensors, self.truth, self._clock_s, time.sleep,
                                                spec.seed, spec.bus_hz)

    def _clock_s(self) -> float:
        return float(getattr(self._now, "s", 0.0))

    def take_inputs(self, inputs: _Inputs) -> None:
        with self.truth.lock:
            for change in inputs.contacts:
                self.truth.stepper.on_contact(change.received_ns, change.gripper, change.engaged)
            for command in inputs.commands:
                self.truth.stepper.on_command(command.received_ns, command.speeds_rads, command.stamp_ns)

    def answer(self, bus: EmulatedBus, request: _Read | _Write | _Transfer | _StatsRequest) -> object:
        if isinstance(request, _StatsRequest):
            stepper = self.truth.stepper
            return RobotStats(time.process_time(), sum(chip.sampling_cpu_s for chip in self.chips.values()),
                              stepper.rewound_inputs, stepper.late_inputs)
        self._now.s = request.now_s
        if isinstance(request, _Read):
            return bytes(bus.read_i2c_block_data(request.address, request.register, request.length))
        if isinstance(request, _Write):
            bus.write_byte_data(request.address, request.register, request.value)
            return None
        from smbus2 import i2c_msg  # as the driver's link does: only where a combined transfer is made

        messages = [i2c_msg.read(address, length) if flags & I2C_M_RD else i2c_msg.write(address, payload)
                    for address, flags, length, payload in request.messages]
        bus.i2c_rdwr(*messages)
        return [bytes(m) for m in messages if m.flags & I2C_M_RD]


def _serve(robot: _Robot, bus: EmulatedBus, messages: _Messages) -> None:
    """Answer one bus's requests until the node closes its socket."""
    with contextlib.suppress(EOFError, OSError):
        while True:
            request = messages.recv()
            if isinstance(request, _Inputs):  # told, not asked: nothing to answer, nor to fail
                try:
                    robot.take_inputs(request)
                except Exception as exc:  # noqa: BLE001 - the robot runs on with the inputs it had
                    print(f"simulated robot: inputs ignored: {type(exc).__name__}: {exc}", file=sys.stderr)
                continue
            if not isinstance(request, (_Read, _Write, _Transfer, _StatsRequest)):
                messages.send(_Reply(error=(errno.EIO, f"simulated robot: no such request {type(request).__name__}")))
                continue
            try:
                reply = _Reply(robot.answer(bus, request))
            except OSError as exc:
                reply = _Reply(error=(exc.errno or errno.EIO, exc.strerror or str(exc)))
            except Exception as exc:  # noqa: BLE001 - the node sees it as a bus fault and goes on
                reply = _Reply(error=(errno.EIO, f"simulated robot: {type(exc).__name__}: {exc}"))
            messages.send(reply)


def main(fds: Sequence[str]) -> None:
    """The child: the spec from stdin, a thread per bus socket (``fds``, in ``spec.buses`` order)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the node's: it ends us by closing the sockets
    spec = pickle.load(sys.stdin.buffer)
    if not isinstance(spec, RobotSpec):
        raise SystemExit(f"simulated robot: expected a RobotSpec on stdin, got {type(spec).__name__}")
    robot = _Robot(spec)
    freeze_startup()  # the emulated silicon must not stand still for a collection
    threads = [threading.Thread(target=_serve, args=(robot, robot.buses[bus], _Messages(socket.socket(fileno=int(fd)))),
                                daemon=True)
               for bus, fd in zip(spec.buses, fds)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
