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

"""The observer stepped to ROS time: samples off the grid, bursts, late samples and outages."""
from dataclasses import replace

import numpy as np
import pytest

from hvtir_vibration.live.model_stepper import ModelStepper, Restart
from hvtir_vibration.live.health import Level
from hvtir_vibration.live.observer_stepper import START_WARMUP_S, ObserverStepper, contact_force_level
from hvtir_vibration.live.specs.common import MountedSensor
from hvtir_vibration.observe.grid import SampleBuffer, as_interpolated
from hvtir_vibration.model import VibrationModel, load_config
from hvtir_vibration.mounting import Mounting
from hvtir_vibration.observe import kalman
from hvtir_vibration.observe.kalman import ContactForceObserver
from hvtir_vibration.observe.nis import NisWindow
from hvtir_vibration.observe.system import ObserverNoise
from hvtir_vibration.observe.validation import LAB_SENSORS, observe_landing, own_model_landing
from hvtir_vibration.paths import shipped_config

T0 = 1_700_000_000_000_000_000
MS = 1_000_000


@pytest.fixture(scope="module")
def lab():
    return load_config(shipped_config("hvtir_lab.yaml"))


def _rig(lab, lag_s=0.2):
    model = VibrationModel(lab, inputs_only=True)  # as observer_node steps it: the observer carries the state
    stepper = ModelStepper(model, command_timeout_s=1.0)
    observer = ContactForceObserver(model, LAB_SENSORS, dlpf_cfg=3)
    inputs = [MountedSensor(s.name, s.point, Mounting.up_axis("+z")) for s in LAB_SENSORS]
    truth = ModelStepper(VibrationModel(lab, dlpf_cfg=3), command_timeout_s=1.0)
    return ObserverStepper(stepper, observer, inputs, lag_s=lag_s), truth


def _run(rig, truth, polls, skip=lambda k: False, delay_polls=None, first_poll=None, start_ns=T0):
    """Poll every 10 ms from ``start_ns``: the truth's virtual IMUs (on the grid), then an observer tick.

    ``delay_polls``: sensor -> how many polls later its bursts arrive; ``first_poll``: sensor ->
    the poll its first burst is read at (a sensor that starts later).
    Returns the observer's batches and the truth's contact force by stamp.
    """
    batches, true_force, bursts = [], {}, []
    now = start_ns
    truth.tick(now)
    rig.tick(now)
    for k in range(polls):
        now += 10 * MS
        samples = truth.tick(now)
        true_force.update(zip(samples.stamps_ns.tolist(), samples.samples.output("contact_e")))
        if not skip(k):
            for s in [s for s in LAB_SENSORS if k >= (first_poll or {}).get(s.name, 0)]:
                force = samples.samples.specific_force(s.point)
                arrives = k + (delay_polls or {}).get(s.name, 0)
                bursts.append((arrives, s.name, samples.stamps_ns, np.column_stack([0 * force, 0 * force, force])))
        for burst in [b for b in bursts if b[0] <= k]:
            rig.add_measured(*burst[1:])
            bursts.remove(burst)
        batch = rig.tick(now)
        if batch is not None and len(batch):
            batches.append(batch)
    return batches, true_force


def test_bursts_are_fused_on_the_grid_and_the_estimate_follows_the_model(lab):
    rig, truth = _rig(lab)
    batches, true_force = _run(rig, truth, 100)
    forces = np.concatenate([b.estimates.output("contact_e") for b in batches])
    stamps = np.concatenate([b.stamps_ns for b in batches])
    assert np.all(np.diff(stamps) == MS)  # every grid sample once
    assert stamps[-1] == T0 + 100 * 10 * MS  # as far as every sensor's samples reach: here, now
    # only the warm-up before the sensors' first samples went without a measurement
    assert np.all(rig.observer.missing <= START_WARMUP_S * 1e3)
    assert all(n == 0 for n in rig.late.values())
    # the truth is the nominal model: the estimate is its contact force
    later = stamps > T0 + 200 * MS
    truth = np.array([true_force[t] for t in stamps[later].tolist()])
    assert np.max(np.abs(forces[later] - truth)) < 1e-3


def test_the_observer_waits_for_a_late_sensor_up_to_its_lag(lab):
    """One sensor's bursts arrive 120 ms late: none is dropped, the estimates wait for them."""
    rig, truth = _rig(lab)
    batches, _ = _run(rig, truth, 100, delay_polls={"line_f": 12})
    stamps = np.concatenate([b.stamps_ns for b in batches])
    assert np.all(np.diff(stamps) == MS)
    assert T0 + 100 * 10 * MS - stamps[-1] == 120 * MS
    assert all(n == 0 for n in rig.late.values())  # a fixed 50 ms lag dropped every line_f sample
    assert np.all(rig.observer.missing <= START_WARMUP_S * 1e3)  # the warm-up before the first samples only


@pytest.mark.parametrize("ticked_before_clock", [False, True])
def test_sensors_that_start_one_after_another_are_fused_from_where_all_have_samples(lab, textbook_runs,
                                                                                    ticked_before_clock):
    """The warm-up fuses nothing, then every sensor is present: one set of textbook steps, not one
    for each set of sensors present as they start (each held a live node's first ticks), and all
    of the start's: the warm-up, an outage, had cut them to TEXTBOOK_STEPS, the gain 46 % off.
    A tick before /clock arrives (ROS time 0, use_sim_time) does not start the wait for the sensors:
    counted from 0, it had ended at once."""
    rig, truth = _rig(lab)
    if ticked_before_clock:
        assert rig.tick(0) is None
    batches, _ = _run(rig, truth, 60, first_poll={"gripper": 0, "line_e": 3, "line_f": 6})
    stamps = np.concatenate([b.stamps_ns for b in batches])
    assert np.all(np.diff(stamps) == MS)
    fused = np.isfinite(np.concatenate([b.estimates.innovation_mps2 for b in batches]))
    assert np.array_equal(fused.all(axis=1), fused.any(axis=1))  # every sensor or none, at each stamp
    missing = set(rig.observer.missing.tolist())  # the warm-up's, the same for all
    assert len(missing) == 1 and 0 < missing.pop() <= START_WARMUP_S * 1e3
    assert all(run.present.all() for run in textbook_runs)  # a tick's worth each
    start_steps = rig.observer._filters[rig.observer.engaged].start_steps
    assert start_steps > kalman.TEXTBOOK_STEPS
    assert sum(len(run.states) for run in textbook_runs) == start_steps


def test_a_silent_sensor_is_waited_for_only_up_to_the_lag(lab):
    rig, truth = _rig(lab)
    _run(rig, truth, 100, delay_polls={"line_f": 1000})  # its bursts never arrive
    assert T0 + 100 * 10 * MS - rig.stepper.grid_ns == rig.lag_ns
    assert rig.observer.missing[LAB_SENSORS.index(next(s for s in LAB_SENSORS if s.name == "line_f"))] > 700


def test_a_sample_on_the_grid_is_its_reading_whatever_its_neighbours():
    buffer = SampleBuffer()
    stamps = T0 + np.array([0, 1, 2, 3, 5, 6]) * MS  # the 4 ms sample lost
    buffer.add(stamps, np.arange(6.0))
    readings = buffer.on_grid(T0 + np.arange(7) * MS, max_gap_ns=500_000)
    np.testing.assert_array_equal(readings.values, [0, 1, 2, 3, np.nan, 4, 5])  # 5 ms had needed 3 ms near
    np.testing.assert_array_equal(readings.noise_share[[0, 5, 6]], 1.0)


def test_samples_off_the_grid_are_interpolated_onto_it_and_gaps_are_missing():
    buffer = SampleBuffer()
    stamps = T0 + np.array([300_000, 1_300_000, 2_300_000, 6_300_000])  # chip clock, 0.3 ms off; a gap
    buffer.add(stamps[2:], 2.0 * stamps[2:])  # out of order: bursts need not come in order
    buffer.add(stamps[:2], 2.0 * stamps[:2])
    grid = T0 + np.arange(1, 7) * MS
    readings = buffer.on_grid(grid, max_gap_ns=1_500_000)
    values = readings.values
    np.testing.assert_allclose(values[:2], 2.0 * grid[:2])  # linear data, linear interpolation: exact
    assert np.all(np.isnan(values[2:5]))  # more than 1.5 ms from a sample on one side
    assert np.isnan(values[5])  # after the last sample: not yet known
    # 0.7 of a step from the sample before: 0.3² + 0.7² of a sample's own noise
    np.testing.assert_allclose(readings.noise_share[:2], 0.3 ** 2 + 0.7 ** 2)


def test_the_nis_of_readings_interpolated_onto_the_grid_counts_the_noise_they_lost(lab):
    """On a landing drawn from the observer's own model (synthetic) the mean NIS is 1; readings
    interpolated half a step off the grid keep half of each sample's own noise, and their NIS,
    0.5 uncorrected, is 1 again with their share."""
    landing = own_model_landing(lab, seed=1)
    inside = (landing.time_s >= landing.window_s[0]) & (landing.time_s <= landing.window_s[1])
    shifted = landing.measured_mps2.copy()
    shifted[1:] = 0.5 * (landing.measured_mps2[1:] + landing.measured_mps2[:-1])
    estimates, _ = observe_landing(lab, replace(landing, measured_mps2=shifted))
    raw = np.mean(estimates.nis[inside], axis=0)
    corrected = np.mean(as_interpolated(estimates, np.full(estimates.nis.shape, 0.5)).nis[inside], axis=0)
    np.testing.assert_allclose(raw, 0.5, atol=0.04)
    np.testing.assert_allclose(corrected, 1.0, atol=0.08)


def test_a_late_burst_is_counted_and_an_outage_is_a_time_update(lab):
    rig, truth = _rig(lab)
    _run(rig, truth, 50, skip=lambda k: 20 <= k < 30)  # 100 ms without samples
    assert np.all(rig.observer.missing >= 90)
    stamps = np.arange(5) * MS + T0  # stamped long before the grid observed
    rig.add_measured("gripper", stamps, np.zeros((5, 3)))
    assert rig.late["gripper"] == 5


def test_samples_stamped_ahead_of_ros_time_are_counted_and_not_kept(lab):
    """A sensor on another clock (imu_node without use_sim_time): its samples were never fused nor
    forgotten, and the buffer grew by a thousand a second, each burst re-sorting all of it."""
    rig, truth = _rig(lab)
    _run(rig, truth, 20)
    now = T0 + 20 * 10 * MS
    for k in range(1, 51):
        now += 10 * MS
        ahead = now + 3600 * 1000 * MS + np.arange(10) * MS  # an hour ahead
        rig.add_measured("gripper", ahead, np.tile([0.0, 0.0, 9.81], (10, 1)))
        rig.tick(now)
    assert rig.ahead == {"gripper": 500, "line_e": 0, "line_f": 0}
    assert rig.late["gripper"] == 0 and len(rig._buffers["gripper"].stamps) <= 2
    # so from the start: the observer starts where the sensors on its clock are, not an hour on
    rig, truth = _rig(lab)
    now = T0
    for k in range(40):
        now += 10 * MS
        stamps = now - 10 * MS + np.arange(1, 11) * MS
        for s in LAB_SENSORS:
            shift = 3600 * 1000 * MS if s.name == "gripper" else 0
            rig.add_measured(s.name, stamps + shift, np.tile([0.0, 0.0, 9.81], (10, 1)))
        batch = rig.tick(now)
    assert batch is not None and 0 <= now - int(batch.stamps_ns[-1]) <= 210 * MS
    assert rig.stepper.restarts[Restart.CLOCK_BACK] == 0  # started an hour on, it went back from there


def test_a_clock_stepped_back_a_little_loses_no_sample_nor_blames_another_clock(lab):
    """The model waits for a clock stepped back (NTP) a second or less; the samples that had come
    before the step were dropped as 'ahead of ROS time', unfused, and WARNed as another clock's."""
    rig, truth = _rig(lab)
    _run(rig, truth, 100)
    missing = rig.observer.missing.copy()
    now = T0 + 1010 * MS
    samples = truth.tick(now)  # the last samples before the step, not yet fused
    for s in LAB_SENSORS:
        force = samples.samples.specific_force(s.point)
        rig.add_measured(s.name, samples.stamps_ns, np.column_stack([0 * force, 0 * force, force]))
    batches, _ = _run(rig, truth, 100, start_ns=now - 500 * MS)
    assert rig.ahead == dict.fromkeys(rig.ahead, 0) and rig.stepper.restarts[Restart.CLOCK_BACK] == 0
    assert np.all(rig.observer.missing == missing)
    stamps = np.concatenate([b.stamps_ns for b in batches])
    assert np.all(np.diff(stamps) == MS)


def test_the_nis_of_a_consistent_filter_is_in_its_band_and_a_larger_one_is_not():
    rng = np.random.default_rng(4)
    window = NisWindow(window_s=1.0, dt_s=1e-3)
    window.add(rng.standard_normal(500) ** 2)
    assert window.in_band() is None  # not full yet
    window.add(rng.standard_normal(500) ** 2)
    low, high = window.band()
    assert low < 1.0 < high and window.in_band() is True
    window.add((1.5 * rng.standard_normal(1000)) ** 2)  # innovations 1.5 times what the filter expects
    assert window.in_band() is False and window.mean() > high


@pytest.mark.parametrize("weight", [0.0, 0.25, 0.5])
def test_the_nis_band_of_readings_interpolated_onto_the_grid_is_as_wide_as_their_means_spread(weight):
    """A reading a weight w from one sample to the next mixes their noise, and neighbouring readings
    share a sample: their NIS are correlated, and their one-second means spread 1.22 times as
    much at w = 1/2 as the band of independent values allowed (a landing: 15 % outside its 95 %)."""
    share = (1.0 - weight) ** 2 + weight ** 2
    noise = np.random.default_rng(11).standard_normal((2000, 1001))  # 2000 windows of 1000 readings
    nis = ((1.0 - weight) * noise[:, :-1] + weight * noise[:, 1:]) ** 2 / share
    window = NisWindow(window_s=1.0, dt_s=1e-3)
    window.add(nis[0], np.full(1000, share))
    low, high = window.band()
    assert np.std(nis.mean(axis=1)) == pytest.approx((high - low) / (2 * 1.96), rel=0.06)


def test_a_contact_switch_inside_a_batch_takes_effect_at_its_sample(lab):
    """A gripper that opens 15 ms into a 40 ms tick: the samples before it are filtered held, the rest
    open, and the estimate follows the (nominal) truth's contact force across it.

    Filtered with the state at the batch's end throughout, the gripper's contact force read zero
    (an open contact carries none) up to a tick before it opened."""
    rig, truth = _rig(lab)
    now = T0
    truth.tick(now)
    rig.tick(now)
    opens_ns = T0 + 515 * MS
    batches, true_force = [], {}
    for k in range(60):
        now += 10 * MS
        for stepper in (truth, rig.stepper):
            if now - 10 * MS < opens_ns <= now:
                stepper.on_contact(opens_ns, "f", False)
        samples = truth.tick(now)
        true_force.update(zip(samples.stamps_ns.tolist(), samples.samples.output("contact_f")))
        for s in LAB_SENSORS:
            force = samples.samples.specific_force(s.point)
            rig.add_measured(s.name, samples.stamps_ns, np.column_stack([0 * force, 0 * force, force]))
        if k % 4 == 3:
            batches.append(rig.tick(now))
    switched = next(b for b in batches if b is not None and len(b) and b.stamps_ns[0] < opens_ns <= b.stamps_ns[-1])
    force_f = switched.estimates.output("contact_f")
    truth_f = np.array([true_force[t] for t in switched.stamps_ns.tolist()])
    held = switched.stamps_ns <= opens_ns  # the sample at the switch's time is stepped before it
    assert held.any() and not held.all()
    assert np.all(truth_f[held] != 0.0) and np.all(truth_f[~held] == 0.0)
    np.testing.assert_allclose(force_f, truth_f, atol=1e-2)
    assert rig.observer.engaged == frozenset({"contact_e"})


def test_a_restart_after_falling_behind_keeps_the_biases_learned(lab):
    """Falling behind by more than the catch-up restarts the state from the model, not the chips' biases."""
    rig, truth = _rig(lab)
    now = T0
    truth.tick(now)
    rig.tick(now)
    for _ in range(100):  # 1 s of a sensor reading 0.2 m/s² high: its bias is learned
        now += 10 * MS
        samples = truth.tick(now)
        for s in LAB_SENSORS:
            force = samples.samples.specific_force(s.point) + (0.2 if s.name == "gripper" else 0.0)
            rig.add_measured(s.name, samples.stamps_ns, np.column_stack([0 * force, 0 * force, force]))
        last = rig.tick(now)
    learned = last.estimates.bias_mps2[-1]  # as reported: the first stage's, less what the unbalance explains
    assert learned[0] == pytest.approx(0.2, abs=0.02)
    assert rig.observer._unbalance.mean @ rig.observer._unbalance.mean > 0.0  # some error learned, as ever
    batch = rig.tick(now + 2 * rig.stepper.max_catch_up_ns)  # the node stalled for longer than the catch-up
    assert batch.restart is Restart.CLOCK_LEAP
    # kept as reported: the unbalance stage starts again, and the first stage's alone moved them
    np.testing.assert_allclose(rig.observer._x[rig.observer.layout.biases], learned, atol=1e-9)
    biases = rig.observer.layout.biases
    assert np.all(np.diag(rig.observer._p)[biases] < 0.01 * ObserverNoise().initial_bias_mps2 ** 2)  # known
    # the rest starts wide, as at a start (the robot went on while the node stalled): its textbook steps
    assert 0 < rig.observer._textbook_left <= rig.observer._filters[rig.observer.engaged].start_steps


def test_after_the_clock_goes_back_the_samples_are_fused_at_once(lab):
    """A bag played in a loop: the start's warm-up does not hold the earlier times back."""
    rig, truth = _rig(lab)
    _run(rig, truth, 30)
    now = T0 - 10_000 * MS
    truth.tick(now)
    batches = []
    for _ in range(10):
        now += 10 * MS
        samples = truth.tick(now)
        for s in LAB_SENSORS:
            force = samples.samples.specific_force(s.point)
            rig.add_measured(s.name, samples.stamps_ns, np.column_stack([0 * force, 0 * force, force]))
        batches.append(rig.tick(now))
    assert batches[0].restart is Restart.CLOCK_BACK
    fused = np.isfinite(np.concatenate([b.estimates.innovation_mps2 for b in batches[1:]]))
    assert fused.all()


def test_after_the_clock_goes_back_late_bursts_are_waited_for_again(lab):
    """The samples from before the jump, stamped ahead of the new time, are forgotten: kept, they
    held the horizon at now, and every burst of the new time, 30 ms late, came in behind the grid
    and was dropped until the clock passed them (a looped bag, every loop)."""
    rig, truth = _rig(lab)
    late = dict.fromkeys((s.name for s in LAB_SENSORS), 3)
    _run(rig, truth, 30, delay_polls=late)
    batches, _ = _run(rig, truth, 60, delay_polls=late, start_ns=T0 - 10_000 * MS)
    assert any(b.restart is Restart.CLOCK_BACK for b in batches) or rig.stepper.restarts[Restart.CLOCK_BACK] == 1
    fused = np.isfinite(np.concatenate([b.estimates.innovation_mps2 for b in batches]))
    assert fused.mean() > 0.9
    assert all(n <= 3 * 10 for n in rig.late.values())  # at most the bursts on their way at the jump


def test_a_sensor_whose_every_sample_comes_too_late_is_never_fused_and_said_so(lab):
    """A bag played without use_sim_time: every sample arrived, so every sensor counted as fresh,
    and the estimate, the open-loop model's, said OK "estimating" (a review on real ROS 2)."""
    rig, truth = _rig(lab)
    _run(rig, truth, 100, delay_polls={"line_f": 30})  # 300 ms late, past the 200 ms the observer waits
    assert rig.late["line_f"] > 500 and rig.last_fused_ns["line_f"] is None
    assert T0 + 1000 * MS - rig.last_fused_ns["gripper"] <= 210 * MS
    # a bag looped: the old time's stamps, kept, read as fused just now for the whole next pass
    _run(rig, truth, 50, delay_polls={"gripper": 30}, start_ns=T0 - 5000 * MS)  # fused before, late now
    assert rig.stepper.restarts[Restart.CLOCK_BACK] == 1 and rig.last_fused_ns["gripper"] is None
    assert rig.fusing_since_ns is not None and rig.fusing_since_ns < T0 - 4000 * MS


def test_the_contact_force_is_not_ok_once_no_sensor_reaches_the_observer():
    """Every sensor silent for 10 minutes, the estimate was the open-loop model's and said OK."""
    sensors = ["gripper", "line_e", "line_f"]
    level, message = contact_force_level(True, 0, sensors, sensors, None)
    assert level is Level.WARN and "open-loop" in message
    level, message = contact_force_level(True, 0, ["line_f"], sensors, None)
    assert level is Level.OK and "without line_f" in message
    assert contact_force_level(True, 0, [], sensors, "unbalance off")[0] is Level.WARN
    assert contact_force_level(True, 2, sensors, sensors, None)[0] is Level.ERROR
    assert contact_force_level(False, 0, sensors, sensors, None)[0] is Level.STALE
