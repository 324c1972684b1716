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

"""FIFO stamps follow the chip's sample clock: no drift, no backward jumps, late reads or not."""

import numpy as np
import pytest

from hvtir_vibration.mpu6050 import ManualClock, Mpu6050, Mpu6050Emulator, SampleClock, at_rest

PERIOD_S = 1e-3


def read_times(rng, duration_s=6.0):
    """A poller every 10 ms with scheduling jitter and, now and then, a read 40 ms late."""
    gaps = 0.010 + rng.uniform(-0.002, 0.002, int(duration_s / 0.010))
    gaps[rng.choice(len(gaps), size=len(gaps) // 50, replace=False)] += 0.040
    return np.cumsum(gaps)


def check_stamps(stamps, truth, true_period_s, max_error_periods=0.6, drift=True):
    spacing = np.diff(stamps)
    assert np.all(spacing > 0.0)
    assert np.all(np.abs(spacing / PERIOD_S - 1.0) < 0.021 + 0.011)  # within tolerance of the estimate
    error = stamps - truth
    settled = truth > truth[0] + 1.0
    assert np.max(np.abs(error[settled])) < max_error_periods * true_period_s
    if drift:
        first, last = error[settled][:1000], error[settled][-1000:]
        assert abs(np.mean(last) - np.mean(first)) < 0.2 * true_period_s  # no drift


@pytest.mark.parametrize("rate_error", [-0.01, -0.003, 0.0, 0.005, 0.01])
def test_sample_clock_alone_tracks_a_chip_off_by_up_to_one_percent(rate_error):
    rng = np.random.default_rng(7)
    true_period_s = PERIOD_S / (1 + rate_error)
    estimator = SampleClock(PERIOD_S)
    estimator.restart(0.0)
    delivered, stamps = 0, []
    for t in read_times(rng):
        available = int(np.floor(t / true_period_s))  # samples taken at k * true period, k >= 1
        stamps.append(estimator.stamp(available - delivered, t, t))
        delivered = available
    stamps = np.concatenate(stamps)
    check_stamps(stamps, true_period_s * np.arange(1, len(stamps) + 1), true_period_s)
    assert estimator.period_s == pytest.approx(true_period_s, rel=5e-4)


@pytest.mark.parametrize("rate_error", [-0.01, 0.01])
def test_driver_stamps_against_an_emulator_whose_clock_is_one_percent_off(rate_error):
    clock = ManualClock()
    chip = Mpu6050Emulator(at_rest(), clock=clock, rate_error=rate_error, seed=3)
    driver = Mpu6050(chip, clock=clock, sleep=clock.sleep)
    started_s = clock()
    batches = []
    for t in read_times(np.random.default_rng(11)):
        clock.advance(started_s + t - clock())
        batches.append(driver.read_fifo())
    assert sum(b.lost_samples for b in batches) == 0
    stamps = np.concatenate([b.stamp_s for b in batches])
    check_stamps(stamps, chip.fifo_sample_times_s(len(stamps)), chip.sample_period_s)


def test_a_count_read_stalled_on_the_bus_does_not_pull_the_stamps():
    """A FIFO_COUNT read that takes 4 ms says little of when it latched: it only bounds the stamps.

    Here the stalls come in runs (every read stalls for a while, then none): during a run the
    stamps sit where the bound of the stalled reads leaves them, after it the short reads pull
    them half a period before their reads.  So the error moves by 0.2 period between the two,
    within 0.3 period of the truth throughout (0.44 when the stalled reads bounded nothing).
    """
    clock = ManualClock()
    chip = Mpu6050Emulator(at_rest(), clock=clock, seed=5)

    class StallingBus:

        def __getattr__(self, name):
            return getattr(chip, name)

        def read_i2c_block_data(self, address, register, length, force=None):
            stall = register == 0x72 and int(clock() * 1000) % 7 == 0
            if stall:
                clock.advance(0.004)
            return chip.read_i2c_block_data(address, register, length)

    driver = Mpu6050(StallingBus(), clock=clock, sleep=clock.sleep)
    clock.advance(0.0003)  # reads off the chip's ticks: whether a read on a tick sees it is a float's rounding
    stamps = []
    for _ in range(400):
        clock.advance(0.010)
        stamps.append(driver.read_fifo().stamp_s)
    stamps = np.concatenate(stamps)
    check_stamps(stamps, chip.fifo_sample_times_s(len(stamps)), chip.sample_period_s, max_error_periods=0.3,
                 drift=False)


@pytest.mark.parametrize("rate_error", [-0.01, 0.01])
def test_stamps_stay_within_their_reads_when_every_count_read_is_held_up(rate_error):
    """On a loaded machine every FIFO_COUNT read can take longer than a period (the bus, then the
    interpreter): none says where in it the count latched, but each bounds the newest sample to
    (start - period, end].  Trusting none of them, the stamps drifted with the chip's rate error
    (60 ms in these 6 s) and ran ahead of the reads that delivered them."""
    clock = ManualClock()
    chip = Mpu6050Emulator(at_rest(), clock=clock, rate_error=rate_error, seed=5)

    class HeldUpBus:

        def __getattr__(self, name):
            return getattr(chip, name)

        def read_i2c_block_data(self, address, register, length, force=None):
            data = chip.read_i2c_block_data(address, register, length)  # latched at the read's start
            if register == 0x72:
                clock.advance(0.003)
            return data

    driver = Mpu6050(HeldUpBus(), clock=clock, sleep=clock.sleep)
    stamps, ends = [], []
    for _ in range(600):
        clock.advance(0.010)
        batch = driver.read_fifo()
        stamps.append(batch.stamp_s)
        ends.append(np.full(len(batch), clock()))
    stamps, ends = np.concatenate(stamps), np.concatenate(ends)
    # the spacing stays within tolerance: a read bringing a sample more than the stamps expect
    # runs them ahead for a read or two, by less than a period
    assert np.all(stamps <= ends + PERIOD_S)
    assert np.all(np.diff(stamps) > 0.0)
    error = stamps - chip.fifo_sample_times_s(len(stamps))
    assert np.max(np.abs(error[len(error) // 2:])) < 0.003 + PERIOD_S  # within the reads' own length


def test_losses_are_counted_from_the_last_stamp():
    estimator = SampleClock(PERIOD_S)
    estimator.restart(0.0)
    assert estimator.samples_produced_since_last(0.0105) == 10
    estimator.stamp(10, 0.0105, 0.0105)
    assert estimator.samples_produced_since_last(0.0505) == pytest.approx(40, abs=1)


@pytest.mark.parametrize(("rate_error", "ahead"), [(0.01, False), (0.025, True)])
def test_a_chip_further_off_its_rate_than_the_stamps_follow_is_counted(rate_error, ahead):
    """Past the tolerance (2 %) the stamps drift away from the reads without bound (145 ms in 30 s at
    2.5 %), and nothing said so: the reads they run ahead of are counted."""
    clock = ManualClock()
    chip = Mpu6050Emulator(at_rest(), clock=clock, rate_error=rate_error, seed=5)
    driver = Mpu6050(chip, clock=clock, sleep=clock.sleep)
    for _ in range(600):
        clock.advance(0.010)
        driver.read_fifo()
    assert (driver.diagnostics.stamps_ahead_of_reads > 0) is ahead


@pytest.mark.parametrize("rate_hz", [200.0, 500.0])
def test_stamps_follow_a_chip_configured_off_the_default_rate(rate_hz):
    """configure() at another rate rebuilds the stamp clock: kept at 1 kHz, 15 s of reads at
    200 Hz ended 11.9 s off the chip's sample times."""
    clock = ManualClock()
    chip = Mpu6050Emulator(at_rest(), clock=clock, seed=3)
    driver = Mpu6050(chip, clock=clock, sleep=clock.sleep)
    driver.configure(sample_rate_hz=rate_hz)
    stamps = []
    for _ in range(300):
        clock.advance(0.05)
        stamps.append(driver.read_fifo().stamp_s)
    stamps = np.concatenate(stamps)
    assert np.median(np.diff(stamps)) == pytest.approx(1.0 / rate_hz, rel=1e-3)
    assert np.max(np.abs(stamps - chip.fifo_sample_times_s(len(stamps)))) < 0.005  # within a read's span


def test_after_a_restart_no_stamp_goes_back_past_the_restart_or_one_already_given():
    """A FIFO reset (a resync) at 11 ms, then a first read held up 10 ms: its first stamp was 7 ms,
    behind the 10 ms already issued, with the floor removed."""
    clock = SampleClock(1e-3)
    clock.restart(0.0)
    before = clock.stamp(10, 0.0105, 0.0105)
    clock.restart(0.0110)
    after = clock.stamp(10, 0.0115, 0.0215)
    assert after[0] >= max(0.0110, before[-1])
    assert np.all(np.diff(after) > 0)
