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

"""The contact force observer: exact where the model is, consistent paths, outages, mismatch (synthetic landings)."""
import numpy as np
import pytest

from hvtir_vibration.model import HeldSpeeds, VibrationModel, load_config
from hvtir_vibration.observe import kalman
from hvtir_vibration.observe.kalman import ContactForceObserver
from hvtir_vibration.observe.system import ObserverNoise
from hvtir_vibration.observe.validation import (
    LAB_SENSORS, MISMATCH, ForcePulse, force_errors, landing_profile, observe_landing, synthetic_landing,
)
from hvtir_vibration.paths import shipped_config


@pytest.fixture(scope="module")
def lab():
    return load_config(shipped_config("hvtir_lab.yaml"))


def _noise_free_run(lab, steps=600):
    """The nominal model's own virtual IMUs as measurements, and its inputs."""
    truth = VibrationModel(lab, dlpf_cfg=3)
    model = VibrationModel(lab, dlpf_cfg=3)
    profile = landing_profile(lab)
    truth_samples = truth.advance(steps, profile)
    samples = model.advance(steps, profile)
    measured = np.column_stack([truth_samples.specific_force(s.point) for s in LAB_SENSORS])
    return model, samples, measured


def test_measurements_the_model_explains_leave_the_model_prediction(lab):
    model = VibrationModel(lab, dlpf_cfg=3)
    observer = ContactForceObserver(model, LAB_SENSORS, ObserverNoise(), dlpf_cfg=3)
    _, samples, measured = _noise_free_run(lab)
    estimate = observer.update(samples.inputs, measured)
    for g in ("e", "f"):
        np.testing.assert_allclose(estimate.output(f"contact_{g}"), samples.output(f"contact_{g}"), atol=1e-6)
    # (in steady state the innovation is the posterior residual times S R^-1, ~1e4: its round-off too)
    np.testing.assert_allclose(estimate.innovation_mps2, 0.0, atol=1e-5)
    np.testing.assert_allclose(estimate.bias_mps2, 0.0, atol=1e-7)


def test_steady_state_blocks_and_the_time_varying_filter_agree(lab, monkeypatch):
    model, samples, measured = _noise_free_run(lab)
    measured = measured + np.random.default_rng(3).normal(0.0, 0.01, measured.shape)
    steady = ContactForceObserver(VibrationModel(lab, dlpf_cfg=3), LAB_SENSORS, dlpf_cfg=3)
    steady._steady = True  # start in steady state, as after the biases were learned
    fast = steady.update(samples.inputs, measured)
    monkeypatch.setattr(kalman, "CONVERGED", -1.0)  # never steady: the textbook filter throughout
    slow_observer = ContactForceObserver(VibrationModel(lab, dlpf_cfg=3), LAB_SENSORS, dlpf_cfg=3)
    slow_observer._p = steady._filters[model.engaged].steady.posterior.copy()
    slow = slow_observer.update(samples.inputs, measured)
    np.testing.assert_allclose(fast.outputs, slow.outputs, atol=1e-6)
    np.testing.assert_allclose(fast.innovation_mps2, slow.innovation_mps2, atol=1e-5)


def test_an_outage_is_counted_and_its_uncertainty_grows_then_shrinks(lab):
    model = VibrationModel(lab, dlpf_cfg=3)
    observer = ContactForceObserver(model, LAB_SENSORS, dlpf_cfg=3)
    _, samples, measured = _noise_free_run(lab, steps=1500)
    measured[500:700] = np.nan
    estimate = observer.update(samples.inputs, measured)
    sigma = estimate.sigma("contact_e")
    assert list(observer.missing) == [200, 200, 200]
    assert sigma[699] > 1.5 * sigma[499]
    assert sigma[-1] < 1.1 * sigma[499]
    assert np.all(np.isnan(estimate.innovation_mps2[500:700]))


def test_a_contact_switch_carries_the_estimate_over(lab):
    model = VibrationModel(lab, dlpf_cfg=3)
    observer = ContactForceObserver(model, LAB_SENSORS, dlpf_cfg=3)
    held = HeldSpeeds(model.hover_speeds)
    first = model.advance(100, held)
    before = observer.update(first.inputs, np.column_stack([first.specific_force(s.point) for s in LAB_SENSORS]))
    model.set_contact("f", False)
    observer.set_contacts(model.engaged)
    second = model.advance(100, held)
    after = observer.update(second.inputs, np.column_stack([second.specific_force(s.point) for s in LAB_SENSORS]))
    assert np.all(after.output("contact_f") == 0.0)  # an open contact carries no force
    assert abs(after.output("contact_e")[0] - before.output("contact_e")[-1]) < 1.0  # no jump in the state


def test_on_a_mismatched_landing_the_estimate_beats_the_open_loop_prediction(lab):
    """Synthetic: the lab model with issue #10's parameter mismatch, datasheet sensors."""
    landing = synthetic_landing(lab, MISMATCH, seed=1)
    estimate, open_loop = observe_landing(lab, landing)
    errors = force_errors(landing, estimate, open_loop)
    assert np.all(errors.estimate_dynamic < errors.open_loop_dynamic)
    assert np.all(errors.estimate_whole < 1.1 * errors.open_loop_whole)


def test_an_unmodelled_force_on_the_line_is_followed_to_within_a_third_of_the_open_loop_error(lab):
    """Synthetic: the nominal robot, datasheet sensors, and 10 N on the line for 50 ms that the model does not know."""
    landing = synthetic_landing(lab, (), seed=1, pulse=ForcePulse("line_e", 2.0, 2.05, 10.0))
    estimate, open_loop = observe_landing(lab, landing)
    errors = force_errors(landing, estimate, open_loop)
    assert np.all(errors.estimate_dynamic < errors.open_loop_dynamic / 3.0)


def test_a_zero_pulse_changes_nothing(lab):
    plain = synthetic_landing(lab, (), seed=2)
    zero = synthetic_landing(lab, (), seed=2, pulse=ForcePulse("line_e", 2.0, 2.05, 0.0))
    np.testing.assert_allclose(zero.true_contact_n, plain.true_contact_n, atol=1e-9)
    np.testing.assert_array_equal(zero.measured_mps2, plain.measured_mps2)
