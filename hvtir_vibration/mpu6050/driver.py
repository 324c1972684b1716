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

"""The MPU6050 driver: init, configuration, burst and FIFO reads, fault recovery.

It follows the register map (RM-MPU-6000A rev 4.2) and the Linux kernel's inv_mpu6050
driver: every multi-byte value comes from one burst (the chip's shadow registers keep a
burst within one sample, two single-byte reads may straddle two), the FIFO is drained in
whole packets after reading its count, an overflowed FIFO is reset with the kernel's
sequence and the samples lost are counted, and a chip found asleep after a fault (it reset
itself) is initialised again.  The caller gets fresh samples or an exception, never a
stale or torn one labelled as new.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable, Generator, Iterator
from dataclasses import replace
from types import TracebackType

import numpy as np

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.mpu6050.config import Mpu6050Config
from hvtir_vibration.mpu6050.errors import (
    Mpu6050BusError,
    Mpu6050ConfigError,
    Mpu6050Error,
    NoDataError,
    WrongDeviceError,
)
from hvtir_vibration.mpu6050.link import BusRead, I2cLink, SmbusLike, TransferInterrupted
from hvtir_vibration.mpu6050.ranges import (
    accel_mps2_per_lsb,
    accel_range_bits,
    gyro_rads_per_lsb,
    gyro_range_bits,
)
from hvtir_vibration.mpu6050.registers import (
    FIFO_SIZE_BYTES,
    GYRO_STARTUP_S,
    KNOWN_RELATIVES,
    MPU6050_WHO_AM_I,
    RESET_SETTLE_S,
    SAMPLE_BURST_LENGTH,
    TEMP_LSB_PER_DEGC,
    TEMP_OFFSET_DEGC,
    Interrupt,
    PwrMgmt1,
    Register,
    UserCtrl,
)
from hvtir_vibration.mpu6050.samples import DriverEvents, FifoBatch, ImuSample, Mpu6050Diagnostics
from hvtir_vibration.mpu6050.timestamps import SampleClock

ADDRESSES = (0x68, 0x69)  # AD0 low / high
#: Reset the FIFO once fewer than this many packets are free: the count and the drain are
#: two transfers, and a FIFO that overflows between them hands out misaligned bytes.
_FIFO_MARGIN_PACKETS = 3
#: Without new data for this many sample periods (and at least the floor), look for a reset.
_STALL_PERIODS = 5
_STALL_FLOOR_S = 0.05


#: A FIFO drain in steps (:meth:`Mpu6050.fifo_drain`): yields reads, is sent bytes, returns the batch.
FifoDrain = Generator[BusRead, bytes, FifoBatch]


def resume_drain(drain: FifoDrain, reply: bytes | Mpu6050BusError | None) -> BusRead | FifoBatch | Exception:
    """Run ``drain`` on to its next read, given the last one's bytes or error (None: start it).

    Returns that read, or what the drain ended with: its batch, or the error it raised.
    """
    try:
        if reply is None:
            return next(drain)
        if isinstance(reply, Mpu6050BusError):
            return drain.throw(reply)
        return drain.send(reply)
    except StopIteration as done:
        batch: FifoBatch = done.value
        return batch
    except Exception as error:  # noqa: BLE001 - even a bug is this chip's outcome: the bus's other drains go on
        return error


class Mpu6050:
    """One MPU6050 on an I2C bus (``smbus2.SMBus`` or anything with its methods).

    Creating the driver initialises the chip (WHO_AM_I read before anything is written,
    DEVICE_RESET, 100 ms wait, wake on the X-gyro PLL, WHO_AM_I again), applies the default
    :class:`Mpu6050Config` once its sensors have started up (the kernel's 60 ms for the gyro,
    whose PLL clocks the chip).  With ``wait_for_reset=False`` it returns after the reset, and
    the reads that come later take each step once it is due (:attr:`waking` until the output
    runs): so does a chip found reset while streaming.  Give ``bus_factory`` (for
    example ``lambda: SMBus(1)``) to let the driver reopen the bus after repeated faults;
    with ``bus=None`` it opens the bus itself and closes it in :meth:`close`.  A bus passed
    in stays the caller's.  One driver per sensor; two sensors share a bus at 0x68 and 0x69.
    """

    def __init__(
        self,
        bus: SmbusLike | None,
        address: int = 0x68,
        *,
        bus_factory: Callable[[], SmbusLike] | None = None,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
        retries: int = 3,
        backoff_s: float = 1e-3,
        wait_for_reset: bool = True,
    ):
        if address not in ADDRESSES:
            raise Mpu6050ConfigError(f"MPU6050 address must be 0x68 or 0x69 (pin AD0), got {address!r}")
        self.address = address
        self._clock = clock
        self._sleep = sleep
        self._link = I2cLink(
            bus, address, bus_factory=bus_factory, sleep=sleep, retries=retries, backoff_s=backoff_s
        )
        self._events = DriverEvents()
        self._faults_checked = 0
        self._pending_overflow = False
        self._pending_lost = 0
        self._closed = False
        self._config = Mpu6050Config()
        self._stamps = SampleClock(self._config.sample_period_s)
        #: the chip's next step towards streaming and when (s, its clock) it is due; None once it streams
        self._next_step: tuple[float, Callable[[], int]] | None = None
        try:
            self._start_reset()
            if wait_for_reset:
                self._wake()
        except BaseException:
            # the bus it opened stays open otherwise: smbus2's descriptor has no finaliser, and a
            # poller reopening an absent chip every second ran out of descriptors in a quarter hour
            with contextlib.suppress(OSError):
                self.close()
            raise

    # -- public API -----------------------------------------------------------------------

    @property
    def config(self) -> Mpu6050Config:
        return self._config

    @property
    def waking(self) -> bool:
        """Whether the chip is still in its reset's 100 ms or its sensors' start-up, its output not yet on."""
        return self._next_step is not None

    @property
    def diagnostics(self) -> Mpu6050Diagnostics:
        return Mpu6050Diagnostics.of(self._link.faults, self._events)

    @property
    def sample_period_estimate_s(self) -> float:
        """The chip's sample period as measured from FIFO reads (nominal until measured)."""
        return self._stamps.period_s

    def configure(
        self,
        accel_range_g: int = 2,
        gyro_range_dps: int = 250,
        dlpf_cfg: int = 3,
        sample_rate_hz: float = 1000.0,
        fifo: bool = True,
        fifo_gyro: bool = False,
    ) -> Mpu6050Config:
        """Set ranges (g, °/s), DLPF_CFG and output rate (Hz); start the FIFO if asked."""
        config = Mpu6050Config(accel_range_g, gyro_range_dps, dlpf_cfg, sample_rate_hz, fifo, fifo_gyro)
        self._ensure_open()
        self._config = config
        if not self.waking:  # else its wake applies it
            self._apply()  # what the FIFO held under the old settings is dropped on purpose
        return config

    def restart_fifo(self) -> None:
        """Empty the FIFO and stream from now on, without counting what it held as lost.

        For a reader that starts later than :meth:`configure` (a node opening several chips
        one after the other, each reset taking 100 ms): what the FIFO gathered before anyone
        read it was never due to anyone, while an overflow during streaming is a loss.
        """
        self._ensure_open()
        if not self._config.fifo:
            raise Mpu6050ConfigError("restart_fifo needs the FIFO: call configure(fifo=True)")
        if not self.waking:  # else its wake starts it
            self._reset_fifo()

    def read_sample(self, timeout_s: float | None = None) -> ImuSample:
        """The next new sample of the data registers (waits for one, up to ``timeout_s``, and for a
        reset's wake)."""
        self._ensure_open()
        if self.waking:
            self._count_events(lost_samples=self._wake())
        if self._check_after_faults():  # it had reset: its reset just started
            self._count_events(lost_samples=self._wake())
        timeout_s = self._stall_timeout_s() if timeout_s is None else timeout_s
        deadline_s = self._clock() + timeout_s
        reinitialised = False
        while True:
            stamp_s = self._clock()
            # INT_STATUS sits right before the data: one burst says whether they are new.
            raw = self._link.read(Register.INT_STATUS, SAMPLE_BURST_LENGTH)
            if raw[0] & Interrupt.FIFO_OFLOW:
                self._pending_overflow = True  # reading INT_STATUS cleared it for read_fifo
            if raw[0] & Interrupt.DATA_RDY:
                return self._parse_sample(stamp_s, raw[1:])
            if self._clock() >= deadline_s:
                if reinitialised or not self._recover_if_reset():
                    raise NoDataError(
                        f"MPU6050 0x{self.address:02x}: no new sample within {timeout_s * 1e3:.0f} ms "
                        "although the chip is awake"
                    )
                self._count_events(lost_samples=self._wake())
                reinitialised = True
                deadline_s = self._clock() + timeout_s
            self._sleep(self._config.sample_period_s / 4.0)

    def read_temperature_c(self) -> float | None:
        """The die temperature (°C) from TEMP_OUT as it stands, without waiting; None while the chip wakes.

        For a reader whose bus other chips share: :meth:`read_sample` waits for new data and sleeps a
        reset's wake, which held a bus reader 210 ms and overflowed the chip beside it.  A chip found
        reset here (a brown-out: its TEMP_OUT then reads the power-on 0) starts its reset, for a later
        read to wake.
        """
        self._ensure_open()
        if not self._awake_now():
            return None
        self._faults_checked = self._link.faults.total  # the PWR_MGMT_1 read below is that check
        if self._recover_if_reset():
            return None
        raw = self._link.read(Register.TEMP_OUT_H, 2)
        return int.from_bytes(raw, "big", signed=True) / TEMP_LSB_PER_DEGC + TEMP_OFFSET_DEGC

    def read_fifo(self) -> FifoBatch:
        """All complete FIFO packets since the last call, with sample-clock stamps (s)."""
        drain = self.fifo_drain()
        outcome = resume_drain(drain, None)
        while isinstance(outcome, BusRead):
            outcome = resume_drain(drain, self._link.perform(outcome))
        if isinstance(outcome, Exception):
            raise outcome
        return outcome

    def fifo_drain(self) -> FifoDrain:
        """:meth:`read_fifo` as steps: it yields each bus read, is sent the bytes, returns the batch.

        Whoever drives it does the reads: :meth:`read_fifo` one by one on the chip's own link,
        :class:`~hvtir_vibration.mpu6050.bus_round.FifoRound` together with the other chips on
        the bus.  A failed read is thrown in (``Mpu6050BusError``; ``TransferInterrupted`` for
        the data, which the drain survives by resynchronising).
        """
        self._ensure_open()
        config = self._config
        if not config.fifo:
            raise Mpu6050ConfigError("read_fifo needs the FIFO: call configure(fifo=True)")
        if not self._awake_now() or self._check_after_faults():  # a chip resetting is not asked how it is
            return self._no_samples()
        # No INT_STATUS read: the kernel learns of an overflow from it in its interrupt, but a
        # polled count says it too (the chip holds it at 1024 once full), and a data read that
        # may have let the FIFO fill is dropped below; a transfer less a poll, a third of them.
        latch_start_s = self._clock()
        count = int.from_bytes((yield BusRead(Register.FIFO_COUNT_H, 2)), "big")
        latch_end_s = self._clock()
        packet = config.fifo_packet_bytes
        if self._pending_overflow or count >= FIFO_SIZE_BYTES - _FIFO_MARGIN_PACKETS * packet:
            self._resync_fifo(overflow=True)
            return self._no_samples(count)
        packets = count // packet
        if packets == 0:
            self._watch_for_stall(latch_end_s)
            return self._no_samples(count)
        try:
            data = yield BusRead(Register.FIFO_R_W, packets * packet, repeatable=False)
        except TransferInterrupted:
            self._resync_fifo(overflow=False)
            return self._no_samples(count)
        if self._filled_in_flight(count, latch_start_s):
            self._resync_fifo(overflow=True)
            return self._no_samples(count)
        words = np.frombuffer(data, dtype=">i2").reshape(packets, packet // 2)
        stamps = self._stamps.stamp(packets, latch_start_s, latch_end_s)
        if stamps[-1] > latch_end_s + self._stamps.period_s:  # a chip 2.5 % fast: 145 ms ahead in 30 s, unsaid
            self._count_events(stamps_ahead_of_reads=1)
        gyro = words[:, 3:6] * self._gyro_scale if config.fifo_gyro else None
        return self._batch(stamps, words[:, :3] * self._accel_scale, gyro, count)

    @property
    def link(self) -> I2cLink:
        """The chip's I2C link: its bus, and the faults counted on it."""
        return self._link

    def close(self) -> None:
        """Release the bus if the driver opened it; later reads raise."""
        if not self._closed:
            self._closed = True
            self._link.close()

    def __enter__(self) -> Mpu6050:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, value: BaseException | None, traceback: TracebackType | None
    ) -> None:
        self.close()

    # -- initialisation -------------------------------------------------------------------

    def _start_reset(self) -> None:
        """DEVICE_RESET, to be woken RESET_SETTLE_S later (:meth:`_wake_chip`).

        The wait is not slept here: a chip reset in the middle of streaming (a brown-out) held
        its bus reader 100 ms, and the other chips on the bus, whose FIFO holds 85 ms with gyro,
        lost 110 samples each (a review's measurement).  A FIFO read wakes it once the time is up.
        """
        self._identify()  # before writing anything to what may be another device
        self._link.write(Register.PWR_MGMT_1, PwrMgmt1.DEVICE_RESET)
        self._next_step = (self._clock() + RESET_SETTLE_S, self._wake_chip)
        # a fault retried on the way is the reset's: checked later, it read a chip still resetting
        self._faults_checked = self._link.faults.total

    def _wake(self) -> int:
        """Take the steps left to streaming, sleeping until each is due; the samples lost."""
        lost = 0
        while self._next_step is not None:
            due_s, step = self._next_step
            left_s = due_s - self._clock()
            if left_s > 0.0:
                self._sleep(left_s)
            lost += step()
        return lost

    def _awake_now(self) -> bool:
        """Whether the chip streams, after taking the steps now due (their losses counted)."""
        while self._next_step is not None and self._clock() >= self._next_step[0]:
            self._count_events(lost_samples=self._next_step[1]())
        return self._next_step is None

    def _wake_chip(self) -> int:
        """Wake the reset chip, to be configured once its sensors have started up (:meth:`_configure_chip`).

        Samples of the start-up are unsettled: the kernel sleeps it before it takes any.  The
        gyro's is waited for even where only the accelerometer is read: the chip is clocked from
        the gyro's PLL, and a later configure may add the gyro to the FIFO.
        """
        self._link.write(Register.PWR_MGMT_1, PwrMgmt1.CLKSEL_PLL_XGYRO)  # SLEEP cleared: awake
        self._identify()  # and it came back from the reset
        self._next_step = (self._clock() + GYRO_STARTUP_S, self._configure_chip)
        return 0

    def _configure_chip(self) -> int:
        lost = self._apply()  # a fault raised here leaves this step due: the next read takes it again
        self._next_step = None
        return lost

    @contextlib.contextmanager
    def _configured_again_if_cut_short(self) -> Iterator[None]:
        """A bus fault part-way through writing the configuration or the FIFO's reset leaves the chip
        half set up (its FIFO off, say), which no read would notice: a chip awake with no data looked
        stalled for ever.  The chip's next step is then its configuration, which the next read takes."""
        try:
            yield
        except Mpu6050BusError:
            self._next_step = (self._clock(), self._configure_chip)
            raise

    def _identify(self) -> None:
        """WrongDeviceError unless the chip answers as an MPU-6050."""
        who_am_i = self._link.read(Register.WHO_AM_I, 1)[0]
        if who_am_i == MPU6050_WHO_AM_I:
            return
        where = f"the device at I2C address 0x{self.address:02x}"
        relative = KNOWN_RELATIVES.get(who_am_i)
        if relative is None:
            raise WrongDeviceError(
                f"{where} answers WHO_AM_I 0x{who_am_i:02x}, which is no MPU6050 (0x68) nor a known "
                "relative; check the address (pin AD0) and the wiring"
            )
        # driven as an MPU-6050 they were wrong where it matters: the MPU-6500 family's FIFO holds 512
        # bytes (a full one went unseen and torn packets out as samples), its temperature is another
        # scale and offset, and its accelerometer's filter is in a register this driver never writes
        raise WrongDeviceError(
            f"{where} is an {relative} (WHO_AM_I 0x{who_am_i:02x}), not an MPU-6050: its FIFO size, "
            "temperature scale and accelerometer filter differ, and this driver does not drive it"
        )

    def _apply(self) -> int:
        """Write the configuration; returns the samples dropped with the FIFO's contents."""
        with self._configured_again_if_cut_short():
            return self._write_configuration()

    def _write_configuration(self) -> int:
        config = self._config
        write = self._link.write
        write(Register.CONFIG, config.dlpf_cfg)
        write(Register.GYRO_CONFIG, gyro_range_bits(config.gyro_range_dps))
        write(Register.ACCEL_CONFIG, accel_range_bits(config.accel_range_g))
        write(Register.SMPLRT_DIV, config.rate_divider)
        self._accel_scale = accel_mps2_per_lsb(config.accel_range_g)
        self._gyro_scale = gyro_rads_per_lsb(config.gyro_range_dps)
        if self._stamps.nominal_period_s != config.sample_period_s:
            self._stamps = SampleClock(config.sample_period_s)
        if config.fifo:
            return self._reset_fifo()
        write(Register.FIFO_EN, 0)
        write(Register.USER_CTRL, 0)
        write(Register.INT_ENABLE, Interrupt.DATA_RDY)
        return 0

    def _reset_fifo(self) -> int:
        """The kernel's FIFO reset sequence; returns how many samples it dropped."""
        with self._configured_again_if_cut_short():
            return self._write_fifo_reset()

    def _write_fifo_reset(self) -> int:
        write = self._link.write
        write(Register.INT_ENABLE, 0)
        write(Register.FIFO_EN, 0)
        write(Register.USER_CTRL, 0)  # FIFO_RESET acts only while FIFO_EN is 0
        write(Register.USER_CTRL, UserCtrl.FIFO_RESET)
        self._link.read(Register.INT_STATUS, 1)  # clear an overflow flagged before the reset
        write(Register.INT_ENABLE, Interrupt.DATA_RDY | Interrupt.FIFO_OFLOW)
        write(Register.USER_CTRL, UserCtrl.FIFO_EN)
        write(Register.FIFO_EN, self._config.fifo_sources)
        # Samples taken since the last one delivered and before the FIFO ran again are gone.
        restarted_s = self._clock()
        dropped = self._stamps.samples_produced_since_last(restarted_s)
        self._pending_overflow = False
        self._stamps.restart(restarted_s)
        return dropped

    # -- recovery -------------------------------------------------------------------------

    def _filled_in_flight(self, count: int, latch_start_s: float) -> bool:
        """Whether the FIFO may have filled up between its count's latch and the end of the data read.

        The chip goes on writing meanwhile; full, it overwrites its oldest bytes, and the packets
        read then straddle two samples.  A poll reads no INT_STATUS, and it would tell only after
        the read anyway, so the samples the chip can have taken since the latch, at the fastest
        rate within tolerance, decide: a read held up that long (on a loaded machine) is thrown
        away, not mislabelled.
        """
        fastest_period_s = self._stamps.period_s * (1.0 - self._stamps.tolerance)
        taken = math.ceil((self._clock() - latch_start_s) / fastest_period_s)
        return count + taken * self._config.fifo_packet_bytes > FIFO_SIZE_BYTES

    def _resync_fifo(self, *, overflow: bool) -> None:
        lost = self._reset_fifo()
        self._count_events(fifo_overflows=int(overflow), fifo_resyncs=1, lost_samples=lost)

    def _check_after_faults(self) -> bool:
        """After any bus fault, check the chip did not reset with it; True if it had."""
        total = self._link.faults.total
        if total == self._faults_checked:
            return False
        self._faults_checked = total
        return self._recover_if_reset()

    def _recover_if_reset(self) -> bool:
        """True if the chip had reset (power-on defaults): reset again, to be woken by a later read."""
        power = self._link.read(Register.PWR_MGMT_1, 1)[0]
        if not power & PwrMgmt1.SLEEP and power & PwrMgmt1.CLKSEL_MASK == PwrMgmt1.CLKSEL_PLL_XGYRO:
            return False
        self._start_reset()
        self._count_events(chip_resets=1)
        self._faults_checked = self._link.faults.total
        return True

    def _watch_for_stall(self, now_s: float) -> None:
        quiet_s = self._stamps.quiet_for_s(now_s)
        if quiet_s > self._stall_timeout_s() and not self._recover_if_reset():
            raise NoDataError(
                f"MPU6050 0x{self.address:02x}: no FIFO data for {quiet_s * 1e3:.0f} ms "
                "although the chip is awake"
            )

    def _stall_timeout_s(self) -> float:
        return max(_STALL_FLOOR_S, _STALL_PERIODS * self._config.sample_period_s)

    # -- helpers --------------------------------------------------------------------------

    def _count_events(self, **increments: int) -> None:
        self._events = replace(
            self._events, **{k: getattr(self._events, k) + v for k, v in increments.items()}
        )
        self._pending_lost += increments.get("lost_samples", 0)

    def _no_samples(self, fifo_bytes: int | None = None) -> FifoBatch:
        """A batch of no samples (with the samples lost, if any, since the last batch)."""
        return self._batch(np.empty(0), np.empty((0, 3)), None, fifo_bytes)

    def _batch(self, stamps: FloatArray, accel: FloatArray, gyro: FloatArray | None,
               fifo_bytes: int | None) -> FifoBatch:
        if gyro is None and self._config.fifo_gyro:
            gyro = np.empty((0, 3))
        lost, self._pending_lost = self._pending_lost, 0
        return FifoBatch(stamp_s=stamps, accel_mps2=accel, gyro_rads=gyro, lost_samples=lost, fifo_bytes=fifo_bytes)

    def _parse_sample(self, stamp_s: float, data: bytes) -> ImuSample:
        words = np.frombuffer(data, dtype=">i2")
        return ImuSample(
            stamp_s=stamp_s,
            accel_mps2=words[0:3] * self._accel_scale,
            gyro_rads=words[4:7] * self._gyro_scale,
            temperature_c=float(words[3]) / TEMP_LSB_PER_DEGC + TEMP_OFFSET_DEGC,
        )

    def _ensure_open(self) -> None:
        if self._closed:
            raise Mpu6050Error(f"MPU6050 0x{self.address:02x}: the driver was closed")
