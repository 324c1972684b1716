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

"""Streaming invariance: one call or many irregular ``advance_to`` calls give the same samples.

The live node advances to "now" on every timer tick and offline replay advances over a
whole track; both must produce the same grid samples, none lost or duplicated.
"""
from pathlib import Path

import numpy as np
import pytest

from hvtir_vibration.errors import HvtirError
from hvtir_vibration.model import CommandTrack, HeldSpeeds, LandingProfile, ModelSamples, VibrationModel, load_config

CONFIG_DIR = Path(__file__).resolve().parents[1] / "config"
DT = 1e-3
START_S = 100.0
STEPS = 1200


@pytest.fixture(scope="module")
def lab():
    return load_config(CONFIG_DIR / "hvtir_lab.yaml")


def jittery_ends(first_step, last_step, rng):
    """Off-grid t_end values, each at least one step past the previous, ending on the grid."""
    ends = []
    step = first_step
    while True:
        step += int(rng.integers(1, 40))
        if step >= last_step:
            ends.append(START_S + last_step * DT)
            return ends
        ends.append(START_S + (step + rng.uniform(0.0, 0.95)) * DT)


def advance_chunked(model, schedule, first_step, last_step, rng):
    return [model.advance_to(t_end, schedule) for t_end in jittery_ends(first_step, last_step, rng)]


def assert_same_samples(one, many):
    many = ModelSamples.concatenate(many)
    np.testing.assert_array_equal(many.time_s, one.time_s)
    for got, want in ((many.outputs, one.outputs), (many.specific_force_mps2, one.specific_force_mps2)):
        relative = np.abs(got - want).max(axis=0) / np.abs(want).max(axis=0)
        assert relative.max() < 1e-9, relative
    np.testing.assert_allclose(many.rotor_speed_rads, one.rotor_speed_rads, rtol=1e-12)


def assert_on_grid(samples, first_step, count):
    """Time stamps are exactly start + k dt, k = first_step+1 .. first_step+count."""
    k = first_step + np.arange(1, count + 1)
    np.testing.assert_array_equal(samples.time_s, START_S + k * DT)


def command_track(interpolation):
    rng = np.random.default_rng(11)
    stamps = START_S + np.sort(rng.uniform(-0.05, STEPS * DT, size=25))
    speeds = rng.uniform(120.0, 190.0, size=(25, 4))
    return CommandTrack(stamps, speeds, interpolation)


def landing(config):
    return LandingProfile(config.rotors.hover_speed, hold_s=START_S + 0.2, ramp_s=0.8, stopped_s=0.2)


SCHEDULES = {
    "held": lambda config: HeldSpeeds(np.array([170.0, 175.0, 172.0, 178.0])),
    "landing": landing,
    "track_hold": lambda config: command_track("hold"),
    "track_linear": lambda config: command_track("linear"),
}


@pytest.mark.parametrize("dlpf_cfg", [None, 3])
@pytest.mark.parametrize("schedule_name", sorted(SCHEDULES))
def test_one_call_equals_many_irregular_calls(lab, schedule_name, dlpf_cfg):
    schedule = SCHEDULES[schedule_name](lab)
    one = VibrationModel(lab, dt=DT, start_time_s=START_S, dlpf_cfg=dlpf_cfg).advance(STEPS, schedule)
    chunked = VibrationModel(lab, dt=DT, start_time_s=START_S, dlpf_cfg=dlpf_cfg)
    many = advance_chunked(chunked, schedule, 0, STEPS, np.random.default_rng(5))
    assert len(many) > 40
    assert_on_grid(one, 0, STEPS)
    assert_same_samples(one, many)
    assert chunked.time_s == pytest.approx(START_S + STEPS * DT, abs=1e-12)


def test_contact_switches_at_the_same_grid_times(lab):
    # Gripper f opens for 80 ms, then closes again (with one gripper open the robot is free
    # to pitch, so a long opening would drift; see test_model_regressions).
    schedule = landing(lab)
    switches = ((437, False), (517, True))
    reference = VibrationModel(lab, dt=DT, start_time_s=START_S, dlpf_cfg=3)
    chunked = VibrationModel(lab, dt=DT, start_time_s=START_S, dlpf_cfg=3)
    rng = np.random.default_rng(9)
    one, many = [], []
    done = 0
    for step, engaged in (*switches, (STEPS, True)):
        one.append(reference.advance(step - done, schedule))
        many += advance_chunked(chunked, schedule, done, step, rng)
        assert chunked.time_s == pytest.approx(reference.time_s, abs=1e-12)
        reference.set_contact("f", engaged)
        chunked.set_contact("f", engaged)
        done = step
    one = ModelSamples.concatenate(one)
    assert_on_grid(one, 0, STEPS)
    assert_same_samples(one, many)
    contact_f = one.output("contact_f")
    assert np.all(contact_f[437:517] == 0.0)
    assert np.all(contact_f[:437] != 0.0) and np.all(contact_f[517:] != 0.0)


def test_no_sample_lost_or_duplicated_across_calls(lab):
    model = VibrationModel(lab, dt=DT, start_time_s=START_S)
    held = HeldSpeeds(model.hover_speeds)
    parts = advance_chunked(model, held, 0, STEPS, np.random.default_rng(1))
    times = ModelSamples.concatenate(parts).time_s
    assert len(times) == STEPS
    assert np.all(np.diff(times) > 0.5 * DT)
    assert_on_grid(ModelSamples.concatenate(parts), 0, STEPS)


def test_t_end_in_the_past_gives_no_steps(lab):
    model = VibrationModel(lab, dt=DT, start_time_s=START_S)
    assert model.steps_until(START_S - 1.0) == 0
    assert model.steps_until(START_S + 0.99 * DT) == 0
    assert model.steps_until(START_S + 3 * DT) == 3


def test_models_started_apart_on_one_phase_clock_agree_in_hover():
    """The live prediction and the simulated robot start at different moments on ROS time."""
    config = load_config(CONFIG_DIR / "hvtir_lab.yaml")
    early = VibrationModel(config, dt=1e-3, phase_clock_s=1_700_000_000.0)
    late = VibrationModel(config, dt=1e-3, phase_clock_s=1_700_000_000.25)
    held = HeldSpeeds(early.hover_speeds)
    early.advance(250, held)
    a = early.advance(100, held).specific_force("gripper_e")
    b = late.advance(100, held).specific_force("gripper_e")
    assert np.ptp(a) > 0.1  # the unbalance shakes the gripper...
    # ...in the same phase in both (up to the start-up transient of the first-order hold, ~0.5 %
    # of the swing; started on their own clocks the two would be 5.9 rad apart)
    np.testing.assert_allclose(a, b, atol=0.005 * np.ptp(a))


def test_a_model_stepping_its_inputs_only_gives_the_same_inputs_and_no_outputs(lab):
    schedule = landing(lab)
    full = VibrationModel(lab, dt=DT, start_time_s=START_S).advance(STEPS, schedule)
    inputs_only = VibrationModel(lab, dt=DT, start_time_s=START_S, inputs_only=True)
    np.testing.assert_array_equal(inputs_only.state, VibrationModel(lab, dt=DT, start_time_s=START_S).state)
    many = ModelSamples.concatenate(advance_chunked(inputs_only, schedule, 0, STEPS, np.random.default_rng(5)))
    np.testing.assert_array_equal(many.time_s, full.time_s)
    for got, want in ((many.inputs, full.inputs), (many.rotor_speed_rads, full.rotor_speed_rads),
                      (many.rotor_phase_rad, full.rotor_phase_rad)):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    assert np.all(np.isnan(many.outputs)) and np.all(np.isnan(many.specific_force_mps2))
    with pytest.raises(HvtirError, match="inputs only"):
        inputs_only.state
    with pytest.raises(HvtirError, match="dlpf_cfg"):
        VibrationModel(lab, inputs_only=True, dlpf_cfg=3)
