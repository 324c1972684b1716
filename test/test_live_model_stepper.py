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

"""The model node's catch-up stepper: every grid sample once, on its stamp, under jitter and jumps."""
import numpy as np
import pytest

from hvtir_vibration.conversions import NS_PER_S
from hvtir_vibration.errors import ConfigError
from hvtir_vibration.live.health import Level
from hvtir_vibration.live.model_stepper import ModelStepper, Restart, grid_step_ns
from hvtir_vibration.model import HeldSpeeds, ModelSamples, VibrationModel, load_config
from hvtir_vibration.paths import shipped_config

DT_NS = 1_000_000
T0 = 1_700_000_000_123_456_789  # a wall-clock ROS time, off the grid


@pytest.fixture(scope="module")
def config():
    return load_config(shipped_config("hvtir_lab.yaml"))


def stepper(config, **kwargs):
    options = {"command_timeout_s": 0.5, **kwargs}
    return ModelStepper(VibrationModel(config, dt=DT_NS / 1e9), **options)


def collect(s, ticks):
    stamps, forces = [], []
    for t in ticks:
        batch = s.tick(int(t))
        if batch is not None and len(batch):
            stamps.append(batch.stamps_ns)
            forces.append(batch.samples.specific_force("gripper_e"))
    return np.concatenate(stamps), np.concatenate(forces)


def test_jittery_ticks_lose_and_duplicate_nothing(config):
    rng = np.random.default_rng(7)
    # 5 ms period with up to ±4.9 ms jitter, sometimes two ticks inside one grid step
    ticks = T0 + np.cumsum(rng.uniform(0.1e6, 9.9e6, 300)).astype(np.int64)
    s = stepper(config)
    assert s.tick(T0).restart is Restart.START
    stamps, forces = collect(s, ticks)
    origin = T0 - T0 % DT_NS
    expected = origin + DT_NS * np.arange(1, (ticks[-1] - origin) // DT_NS + 1)
    np.testing.assert_array_equal(stamps, expected)
    assert np.all(stamps % DT_NS == 0)
    # the same samples as one uninterrupted run of the model, its rotor phases on ROS time
    reference = VibrationModel(config, dt=DT_NS / 1e9, phase_clock_s=origin / NS_PER_S)
    one_shot = reference.advance(len(expected), HeldSpeeds(reference.hover_speeds)).specific_force("gripper_e")
    np.testing.assert_allclose(forces, one_shot, rtol=0, atol=1e-9)
    assert s.published == len(expected)


def test_a_command_applies_from_the_first_grid_sample_after_its_arrival(config):
    s = stepper(config)
    s.tick(T0)
    origin = s.grid_ns
    arrival = origin + 3 * DT_NS + 400_000  # between grid samples 3 and 4
    s.on_command(arrival, np.full(4, 100.0))
    batch = s.tick(origin + 10 * DT_NS)
    speeds = batch.samples.rotor_speed_rads[:, 0]
    hover = s.model.hover_speeds[0]
    np.testing.assert_array_equal(speeds[:3], hover)
    np.testing.assert_array_equal(speeds[3:], 100.0)
    # a command that arrives after the tick's time waits for a later tick
    s.on_command(origin + 15 * DT_NS, np.zeros(4))
    assert np.all(s.tick(origin + 12 * DT_NS).samples.rotor_speed_rads == 100.0)


def test_stale_commands_are_held_and_reported(config):
    s = stepper(config, command_timeout_s=0.5)
    s.tick(T0)
    status = s.command_status(T0, "cmd")
    assert status.level is Level.WARN and "no rotor command yet" in status.message
    s.on_command(T0 + 1_000_000, np.full(4, 150.0))
    assert s.command_status(T0 + 400_000_000, "cmd").level is Level.OK
    stale = s.command_status(T0 + 600_000_000, "cmd")
    assert stale.level is Level.WARN and "stale" in stale.message
    # stale means flagged, not dropped: the model keeps the last command
    batch = s.tick(T0 + 600_000_000)
    assert np.all(batch.samples.rotor_speed_rads[-1] == 150.0)


def test_clock_jump_back_restarts_in_steady_hover(config):
    s = stepper(config)
    s.tick(T0)
    s.on_command(T0 + 1, np.zeros(4))
    s.tick(T0 + 200 * DT_NS)
    back = T0 - 10_000 * DT_NS + 250_000
    batch = s.tick(back)
    assert batch.restart is Restart.CLOCK_BACK and len(batch) == 0
    np.testing.assert_array_equal(s.held_speeds_rads, s.model.hover_speeds)
    assert not s.commands.ever_received  # an arrival "in the future" no longer counts as fresh
    after = s.tick(back + 5 * DT_NS)
    assert after.stamps_ns[0] == back - back % DT_NS + DT_NS
    fresh = VibrationModel(config, dt=DT_NS / 1e9, phase_clock_s=(back - back % DT_NS) / NS_PER_S)
    expected = fresh.advance(len(after), HeldSpeeds(fresh.hover_speeds)).specific_force("gripper_e")
    np.testing.assert_allclose(after.samples.specific_force("gripper_e"), expected, atol=1e-9)
    assert s.restarts[Restart.CLOCK_BACK] == 1


def test_a_contact_change_taken_across_a_jump_back_is_kept(config):
    """A bag played in a loop sends its first gripper state right after /clock jumps back: the
    restart cleared it with the old clock's commands, and the model kept the wrong contact."""
    s = stepper(config)
    s.tick(T0)
    s.tick(T0 + 500 * DT_NS)
    assert s.model.engaged == {"contact_e", "contact_f"}
    back = T0 - 10_000 * DT_NS
    s.on_command(T0 + 500 * DT_NS, np.zeros(4))  # the old clock's: forgotten
    s.on_contact(back + DT_NS, "e", False)
    assert s.tick(back + 2 * DT_NS).restart is Restart.CLOCK_BACK
    s.tick(back + 100 * DT_NS)
    assert s.model.engaged == {"contact_f"}
    np.testing.assert_array_equal(s.held_speeds_rads, s.model.hover_speeds)


def test_a_clock_leap_restarts_instead_of_stepping_through_it(config):
    s = stepper(config, max_catch_up_s=1.0)
    s.tick(T0)
    s.on_command(T0 + 1, np.full(4, 120.0))
    batch = s.tick(T0 + 3_600 * 10**9)
    assert batch.restart is Restart.CLOCK_LEAP and len(batch) == 0
    np.testing.assert_array_equal(s.held_speeds_rads, 120.0)  # steady state at the held command


def test_no_samples_before_time_starts(config):
    s = stepper(config)
    assert s.tick(0) is None  # a sim-time clock before /clock arrives
    assert s.grid_ns is None


def test_opening_a_gripper_removes_its_contact_force(config):
    s = stepper(config)
    s.tick(T0)
    origin = s.grid_ns
    s.on_contact(origin + DT_NS // 2, "e", False)
    batch = s.tick(origin + 5 * DT_NS)
    assert np.all(batch.samples.output("contact_e") == 0.0)
    assert np.all(batch.samples.output("contact_f") != 0.0)  # the other gripper still holds


def test_the_inputs_of_one_tick_give_the_samples_of_a_tick_per_input(config):
    """Commands between contact switches are stepped in one call of the model: nothing moves."""
    def run(tick_per_input: bool):
        s = stepper(config)
        s.tick(T0)
        origin = s.grid_ns
        inputs = [(origin + k * 7 * DT_NS + 300_000, 174.4 - 10.0 * k) for k in range(6)]
        batches = []
        for k, (stamp, w) in enumerate(inputs):
            s.on_command(stamp, np.full(4, w), stamp)
            if k == 3:
                s.on_contact(stamp + 2 * DT_NS, "e", False)
            if k == 4:
                s.on_command(stamp, np.full(4, w + 1.0), stamp)  # two on one stamp: the later holds
            if tick_per_input:
                batches.append(s.tick(stamp + 3 * DT_NS))
        batches.append(s.tick(origin + 60 * DT_NS))
        return origin, np.concatenate([b.stamps_ns for b in batches]), ModelSamples.concatenate(
            [b.samples for b in batches])

    origin, stamps, apart = run(tick_per_input=True)
    _, stamps_at_once, at_once = run(tick_per_input=False)
    np.testing.assert_array_equal(stamps_at_once, stamps)
    speeds = at_once.rotor_speed_rads[:, 0]
    np.testing.assert_array_equal(speeds, apart.rotor_speed_rads[:, 0])
    # each command from the grid sample after its stamp's (batch index 7 k), the later of two on one stamp
    np.testing.assert_array_equal(speeds[[6, 7, 13, 14, 27, 28, 35]],
                                  [174.4, 164.4, 164.4, 154.4, 144.4, 135.4, 124.4])
    np.testing.assert_allclose(at_once.specific_force("gripper_e"), apart.specific_force("gripper_e"),
                               rtol=0, atol=1e-9)
    assert np.all(at_once.output("contact_e")[23:] == 0.0) and np.all(at_once.output("contact_e")[:23] != 0.0)


def test_dt_must_be_whole_nanoseconds():
    assert grid_step_ns(0.001) == 1_000_000
    with pytest.raises(ConfigError, match="nanoseconds"):
        grid_step_ns(1e-3 / 3)


def test_both_grippers_open_before_start_and_across_a_jump_back(config):
    # In flight neither gripper holds the line: K is singular, yet starting and restarting
    # must not raise (a raise in a timer callback would end the node).
    s = stepper(config)
    s.on_contact(T0 - 2, "e", False)
    s.on_contact(T0 - 1, "f", False)
    assert s.tick(T0).restart is Restart.START
    assert s.model.engaged == frozenset()
    assert len(s.tick(T0 + 20 * DT_NS)) >= 19
    assert s.tick(T0 - 10**9).restart is Restart.CLOCK_BACK
    batch = s.tick(T0 - 10**9 + 5 * DT_NS)
    assert len(batch) == 5 and np.all(batch.samples.output("contact_e") == 0.0)


def test_stamped_commands_give_the_same_samples_however_late_they_are_taken(config):
    rng = np.random.default_rng(5)
    stamps = T0 + 1_000_000 + np.arange(60) * 10 * DT_NS  # 100 Hz, a speed ramp
    speeds = np.linspace(174.4, 60.0, stamps.size)

    def run(jitter_ns, stamped):
        s = stepper(config)
        s.tick(T0)
        for stamp, w in zip(stamps, speeds):
            arrival = int(stamp + rng.uniform(0, jitter_ns))  # a busy executor takes it late
            s.on_command(arrival, np.full(4, w), int(stamp) if stamped else 0)
            s.tick(int(stamp) + 4_500_000)  # the next tick comes after the command was taken
        return s.tick(int(stamps[-1]) + 50 * DT_NS), s.model.state

    _, on_time = run(0, stamped=True)
    _, late = run(4_000_000, stamped=True)
    _, late_by_arrival = run(4_000_000, stamped=False)
    np.testing.assert_allclose(late, on_time, rtol=0, atol=1e-12)
    assert np.abs(late_by_arrival - on_time).max() > 1e-6  # placed at their arrival, they shift the lift steps


def test_a_command_taken_after_the_grid_passed_its_stamp_rewinds_the_model(config):
    rng = np.random.default_rng(8)
    stamps = T0 + 1_000_000 + np.arange(60) * 10 * DT_NS
    speeds = np.linspace(174.4, 60.0, stamps.size)

    def run(delays_ns):
        s = stepper(config)
        s.tick(T0)
        published = []
        for stamp, w, delay in zip(stamps, speeds, delays_ns):
            published.append(s.tick(int(stamp) + 3_000_000).stamps_ns)  # a tick 3 ms after each stamp...
            s.on_command(int(stamp + delay), np.full(4, w), int(stamp))  # ...and the command comes 0-8 ms late
            published.append(s.tick(int(stamp) + 9_000_000).stamps_ns)
        return s, np.concatenate(published)

    on_time, _ = run(np.zeros(stamps.size))
    late, published = run(rng.uniform(0, 8e6, stamps.size))
    assert late.rewound_inputs > 10 and late.late_inputs == 0
    np.testing.assert_allclose(late.model.state, on_time.model.state, rtol=0, atol=1e-12)
    assert np.all(np.diff(published) == DT_NS)  # rewinding publishes nothing twice and skips nothing


@pytest.mark.parametrize("offset_ns", [0, 123_457], ids=["on the grid", "off the grid"])
def test_late_commands_on_a_clock_in_whole_steps_rewind_to_the_same_history(config, offset_ns):
    """Stamps on the grid (use_sim_time on a 1 kHz /clock): an input at a checkpoint's own grid time,
    applied after it, was not replayed by a rewind to it; the prediction then ran 0.85 m/s² off."""
    rng = np.random.default_rng(3)
    start = (T0 // DT_NS) * DT_NS + offset_ns
    commands = [(start + 10 * DT_NS * k, rng.uniform(150.0, 200.0, 4)) for k in range(1, 40)]

    def run(delay_ns):
        s = stepper(config)
        for tick in start + 5 * DT_NS * np.arange(120):
            for stamp, speeds in commands:
                if tick - 5 * DT_NS < stamp + delay_ns <= tick:
                    s.on_command(int(tick), speeds, stamp)
            s.tick(int(tick))
        return s

    on_time, late = run(0), run(12 * DT_NS)
    assert late.rewound_inputs > 10
    np.testing.assert_allclose(late.model.state, on_time.model.state, rtol=0, atol=1e-9)


def test_a_contact_at_a_checkpoints_grid_time_survives_a_rewind(config):
    start = (T0 // DT_NS) * DT_NS
    s = stepper(config)
    s.tick(start)
    s.tick(start + 5 * DT_NS)  # a checkpoint at +5 ms
    s.on_contact(start + 5 * DT_NS, "e", False)  # its arrival is that grid time
    s.tick(start + 10 * DT_NS)
    s.on_command(start + 12 * DT_NS, np.full(4, 150.0), start + 7 * DT_NS)  # late: back to the +5 ms checkpoint
    s.tick(start + 15 * DT_NS)
    assert s.rewound_inputs == 1 and s.model.engaged == frozenset({"contact_f"})


def test_late_commands_beyond_the_checkpoints_neither_hold_back_the_others_nor_override_newer_ones(config):
    """One command of a late burst older than every checkpoint sent the whole burst down the
    too-late path (none placed at its stamp), and a too-late command took over from a newer
    one already applied, the model held at stale speeds (a review's findings)."""
    def speeds(v):
        return np.full(4, float(v))

    s = stepper(config)
    for k in range(0, 121):  # 600 ms of 5 ms ticks
        now = T0 + k * 5 * DT_NS
        if k == 117:  # B, on time
            s.on_command(now, speeds(150.0), now - DT_NS)
        s.tick(now)
    now = T0 + 605 * DT_NS
    s.on_command(now, speeds(100.0), T0 + 300 * DT_NS)  # X: 305 ms late, past max_rewind_s
    s.tick(now)
    np.testing.assert_array_equal(s.held_speeds_rads, speeds(150.0))  # B, the newest, still holds
    assert (s.late_inputs, s.rewound_inputs) == (1, 0)
    now += 5 * DT_NS
    s.on_command(now, speeds(110.0), T0 + 350 * DT_NS)  # a burst: one past reach, two within it
    s.on_command(now, speeds(120.0), T0 + 480 * DT_NS)
    s.on_command(now, speeds(130.0), T0 + 580 * DT_NS)
    s.tick(now)
    assert (s.late_inputs, s.rewound_inputs) == (2, 2)
    np.testing.assert_array_equal(s.held_speeds_rads, speeds(150.0))  # B's stamp is the newest


@pytest.mark.parametrize("back_ns", [100_000, 900 * DT_NS])
def test_a_clock_stepped_back_a_little_is_waited_for_not_restarted_from(config, back_ns):
    """An NTP step of 0.1 ms restarted the model in hover mid-landing: its command dropped, a stamp
    published twice, and the comparator's history of the landing thrown away (a review's finding)."""
    s = stepper(config)
    s.tick(T0)
    s.on_command(T0 + DT_NS, np.full(4, 150.0), T0 + DT_NS)
    first = collect(s, T0 + np.arange(1, 201) * 5 * DT_NS)[0]
    now = s.grid_ns - back_ns
    batch = s.tick(now)
    assert batch.restart is None and len(batch) == 0
    np.testing.assert_array_equal(s.held_speeds_rads, np.full(4, 150.0))
    later = collect(s, now + np.arange(1, 400) * 5 * DT_NS)[0]
    assert later[0] == first[-1] + DT_NS and np.all(np.diff(later) == DT_NS)  # the grid goes on, once
    assert sum(s.restarts.values()) == 1  # the start's


@pytest.mark.parametrize("lag_ms", [150, 300])
def test_commands_on_a_lagging_clock_rewind_no_further_than_max_rewind(config, lag_ms):
    """Every late command rewound from the oldest checkpoint, which a rewind never let go of:
    each stepped again all the time since the first (12.8 ms a tick after 8 s at 150 ms of lag);
    and a too-late command took over from a newer too-late one applied a tick before."""
    s = stepper(config)
    s.tick(T0)
    for k in range(1, 1601):  # 8 s of 5 ms ticks, a command every 10 ms stamped lag_ms back
        now = T0 + k * 5 * DT_NS
        if k % 2 == 0:
            s.on_command(now, np.full(4, 100.0 + k / 100), now - lag_ms * DT_NS)
        s.tick(now)
        assert s.grid_ns - s._checkpoints[0].grid_ns <= s.max_rewind_ns + s.max_rewind_ns // 8 + 5 * DT_NS
    np.testing.assert_array_equal(s.held_speeds_rads, np.full(4, 116.0))  # the newest command
