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
from scipy.stats import chi2

from hvtir_vibration.model import HeldSpeeds, VibrationModel, load_config
from hvtir_vibration.model.inputs import input_rows, unbalance_regressor
from hvtir_vibration.model.offsets import apply_offsets
from hvtir_vibration.model.statespace import ROTOR_INPUTS
from hvtir_vibration.observe import kalman
from hvtir_vibration.observe.kalman import ContactForceObserver
from hvtir_vibration.observe.system import ObserverNoise
from hvtir_vibration.observe.unbalance import UnbalanceRegression
from hvtir_vibration.observe.validation import (
    LAB_SENSORS, MISMATCH, ForcePulse, force_errors, gusts, landing_profile, observe_landing, own_model_landing,
    synthetic_landing,
)

from hvtir_vibration.paths import shipped_config

UNBALANCE_13 = ("rotors.unbalance_amplitude*=1.3",)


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


def _settled(observer):
    """``observer`` as if it had followed the robot for ever: P at its steady state, no start to settle."""
    observer._p = observer._filters[observer.engaged].steady.posterior.copy()
    observer._steady = True
    observer._start_left = 0
    return observer


def _textbook_throughout(monkeypatch):
    """Never steady nor recovering on the steady gain: the textbook filter at every sample."""
    monkeypatch.setattr(kalman, "CONVERGED", -1.0)
    monkeypatch.setattr(kalman, "TEXTBOOK_STEPS", 10 ** 9)


def test_measurements_the_model_explains_leave_the_model_prediction(lab):
    model = VibrationModel(lab, dlpf_cfg=3)
    observer = ContactForceObserver(model, LAB_SENSORS, ObserverNoise(), dlpf_cfg=3)
    _, samples, measured = _noise_free_run(lab)
    estimate = observer.update(samples, measured)
    # (in steady state the innovation is the posterior residual times S R^-1, ~1e4: its round-off
    # too, ~1e-6 m/s²; the unbalance error is a regression on those innovations, ~1e-5 of the
    # unbalance, and moves the contact force by ~2e-5 N and the biases by ~2e-6 m/s²)
    for g in ("e", "f"):
        np.testing.assert_allclose(estimate.output(f"contact_{g}"), samples.output(f"contact_{g}"), atol=1e-4)
    np.testing.assert_allclose(estimate.innovation_mps2, 0.0, atol=1e-5)
    np.testing.assert_allclose(estimate.unbalance_error, 0.0, atol=1e-4)
    np.testing.assert_allclose(estimate.bias_mps2, 0.0, atol=1e-5)


def test_steady_state_blocks_and_the_time_varying_filter_agree(lab, monkeypatch):
    model, samples, measured = _noise_free_run(lab)
    measured = measured + np.random.default_rng(3).normal(0.0, 0.01, measured.shape)
    steady = ContactForceObserver(VibrationModel(lab, dlpf_cfg=3), LAB_SENSORS, dlpf_cfg=3)
    steady._steady = True  # start in steady state, as after the biases were learned
    fast = steady.update(samples, measured)
    _textbook_throughout(monkeypatch)
    slow_observer = ContactForceObserver(VibrationModel(lab, dlpf_cfg=3), LAB_SENSORS, dlpf_cfg=3)
    slow_observer._p = steady._filters[model.engaged].steady.posterior.copy()
    slow = slow_observer.update(samples, measured)
    # (the steady state's innovations carry ~1e-6 m/s² of round-off, and the unbalance error learned from them ~1e-5)
    np.testing.assert_allclose(fast.outputs, slow.outputs, atol=1e-4)
    np.testing.assert_allclose(fast.innovation_mps2, slow.innovation_mps2, atol=1e-5)
    np.testing.assert_allclose(fast.unbalance_error, slow.unbalance_error, atol=1e-4)


def test_an_outage_is_counted_and_its_uncertainty_grows_then_shrinks(lab):
    model = VibrationModel(lab, dlpf_cfg=3)
    observer = ContactForceObserver(model, LAB_SENSORS, dlpf_cfg=3)
    _, samples, measured = _noise_free_run(lab, steps=1500)
    measured[500:700] = np.nan
    estimate = observer.update(samples, measured)
    sigma = estimate.sigma("contact_e")
    assert list(observer.missing) == [200, 200, 200]
    assert sigma[699] > 1.5 * sigma[499]
    assert sigma[-1] < 1.1 * sigma[499]
    assert np.all(np.isnan(estimate.innovation_mps2[500:700]))


def test_estimates_do_not_depend_on_how_the_samples_are_batched(lab):
    """The textbook filter runs over a run of samples with the same sensors present, stopping where
    P converges or its steps run out: batches cut anywhere give the same estimates."""
    _, samples, measured = _noise_free_run(lab, steps=1200)
    measured = measured + np.random.default_rng(3).normal(0.0, 0.03, measured.shape)
    measured[100:103] = np.nan  # every sensor, briefly
    measured[300:520, 0] = np.nan  # one sensor out for 0.22 s
    measured[700:760, :2] = np.nan  # two
    measured[900, 2] = np.nan
    whole = ContactForceObserver(VibrationModel(lab, dlpf_cfg=3), LAB_SENSORS, dlpf_cfg=3).update(samples, measured)
    model = VibrationModel(lab, dlpf_cfg=3)
    observer = ContactForceObserver(model, LAB_SENSORS, dlpf_cfg=3)
    profile = landing_profile(lab)
    parts, done = [], 0
    for size in np.resize([1, 7, 40, 3, 113], 100):
        size = min(int(size), len(measured) - done)
        if size == 0:
            break
        parts.append(observer.update(model.advance(size, profile), measured[done:done + size]))
        done += size
    # P exactly; the rest within the round-off the steady filter's S R^-1 (~1e4) amplifies (see
    # the first test): a model stepped in other batches has other rounding
    tolerances = {"output_sigma": (1e-7, 0.0), "nis": (1e-2, 0.0), "outputs": (0.0, 1e-4),
                  "innovation_mps2": (0.0, 1e-5), "bias_mps2": (0.0, 1e-5), "unbalance_error": (0.0, 1e-4)}
    for field, (rtol, atol) in tolerances.items():
        batched = np.vstack([getattr(part, field) for part in parts])
        np.testing.assert_allclose(batched, getattr(whole, field), rtol=rtol, atol=atol, err_msg=field)
    assert list(observer.missing) == [283, 63, 4]


def test_the_estimates_stay_on_the_models_grid_at_epoch_times(lab):
    """Adding each batch's length to a float time drifted 3.4 samples off the grid in an hour at 1.7e9 s."""
    model = VibrationModel(lab, dlpf_cfg=3, start_time_s=1.7e9)
    observer = ContactForceObserver(model, LAB_SENSORS, dlpf_cfg=3)
    profile = landing_profile(lab)
    for _ in range(300):
        samples = model.advance(3, profile)
        estimate = observer.update(samples, np.full((3, len(LAB_SENSORS)), np.nan))
        np.testing.assert_array_equal(estimate.time_s, samples.time_s)
    assert observer.time_s == model.time_s


def test_the_block_size_changes_the_cost_not_the_estimates(lab):
    """The live node steps in blocks of half its tick (``block_for_batches``), replay in 32s."""
    _, samples, measured = _noise_free_run(lab, steps=1200)
    measured = measured + np.random.default_rng(4).normal(0.0, 0.03, measured.shape)
    measured[300:500, 2] = np.nan
    assert kalman.block_for_batches(40) == 20 and kalman.block_for_batches(5) == 8
    assert kalman.block_for_batches(1000) == kalman.LONG_BATCH_BLOCK  # a 1 Hz tick: not 500
    estimates = [ContactForceObserver(VibrationModel(lab, dlpf_cfg=3), LAB_SENSORS, dlpf_cfg=3, block=block)
                 .update(samples, measured) for block in (32, 20)]
    np.testing.assert_allclose(estimates[1].outputs, estimates[0].outputs, atol=1e-4)
    np.testing.assert_allclose(estimates[1].output_sigma, estimates[0].output_sigma, rtol=1e-7)


def test_a_start_is_the_stationary_covariance_of_the_unmodelled_forces_and_noise(lab):
    """What the line forces and the noise hold after running for ever (X = F X Fᵀ + Q), not the
    steady posterior; the biases unknown within the datasheet's tolerance."""
    observer = ContactForceObserver(VibrationModel(lab, dlpf_cfg=3), LAB_SENSORS, dlpf_cfg=3)
    a = observer._filters[observer.engaged].system
    _, p = observer.belief
    biases = a.layout.biases
    rest = np.setdiff1d(np.arange(a.layout.size), np.arange(a.layout.size)[biases])
    stepped = a.f @ p @ a.f.T + a.q
    np.testing.assert_allclose(stepped[np.ix_(rest, rest)], p[np.ix_(rest, rest)], atol=1e-9 * np.abs(p).max())
    np.testing.assert_allclose(p[biases, biases], ObserverNoise().initial_bias_mps2 ** 2 * np.eye(len(LAB_SENSORS)))
    forces, steady = a.outputs[:2], observer._filters[observer.engaged].steady
    assert np.all(np.sqrt(np.diag(forces @ p @ forces.T)) > 10 * steady.output_sigma[:2])  # 4.7 N against 0.14


def test_a_start_hands_over_to_the_steady_gain_once_the_gains_are_close(lab, monkeypatch):
    """From the start's wide covariance P takes seconds to settle: its textbook steps run until the
    gain is within START_GAIN_CONVERGED of the steady one (267 on the lab config), and the constant
    gain's estimates then stay within 0.1 of the textbook filter's 1σ (1.2 of it handed over after
    TEXTBOOK_STEPS), its 1σ never below the textbook one."""
    _, samples, measured = _noise_free_run(lab, steps=2500)
    measured = measured + np.random.default_rng(8).normal(0.0, 0.01, measured.shape)
    observer = ContactForceObserver(VibrationModel(lab, dlpf_cfg=3), LAB_SENSORS, dlpf_cfg=3)
    steps = observer._filters[observer.engaged].start_steps
    assert kalman.TEXTBOOK_STEPS < steps < 1000
    fast = observer.update(samples, measured)
    monkeypatch.setattr(kalman, "TEXTBOOK_STEPS", 10 ** 9)  # the textbook filter until P has converged
    slow = ContactForceObserver(VibrationModel(lab, dlpf_cfg=3), LAB_SENSORS, dlpf_cfg=3).update(samples, measured)
    after = slice(steps, None)
    assert not np.array_equal(fast.outputs[after], slow.outputs[after])  # another gain ...
    np.testing.assert_allclose(fast.outputs[:steps], slow.outputs[:steps], atol=1e-9)  # the same textbook steps
    assert np.max(np.abs(fast.outputs - slow.outputs) / slow.output_sigma) < 0.1  # ... to nearly the same estimates
    assert np.all(fast.output_sigma >= slow.output_sigma * (1.0 - kalman.CONVERGED))


def test_after_an_outage_the_steady_gain_recovers_as_the_textbook_filter_does(lab, monkeypatch):
    """Past TEXTBOOK_STEPS the steady gain takes over while P recovers (seconds after a gap of
    20 ms): its estimates stay within 0.005 N (m/s²) of the textbook filter's (1σ 0.13 N), and its
    1σ is never below the textbook one (the optimal gain's covariance is the smallest; both are set
    to the steady state's once within CONVERGED of it) and meets it again."""
    _, samples, measured = _noise_free_run(lab, steps=2500)
    measured = measured + np.random.default_rng(8).normal(0.0, 0.01, measured.shape)
    measured[300:320] = np.nan
    recovering = _settled(ContactForceObserver(VibrationModel(lab, dlpf_cfg=3), LAB_SENSORS, dlpf_cfg=3))
    fast = recovering.update(samples, measured)
    after = slice(320 + kalman.TEXTBOOK_STEPS, None)
    monkeypatch.setattr(kalman, "TEXTBOOK_STEPS", 10 ** 9)  # the textbook filter until P has converged
    slow = _settled(ContactForceObserver(VibrationModel(lab, dlpf_cfg=3), LAB_SENSORS, dlpf_cfg=3)).update(
        samples, measured)
    assert not np.array_equal(fast.outputs[after], slow.outputs[after])  # another gain ...
    np.testing.assert_allclose(fast.outputs, slow.outputs, atol=5e-3)  # ... to the same estimates
    assert np.all(fast.output_sigma >= slow.output_sigma * (1.0 - kalman.CONVERGED))
    np.testing.assert_allclose(fast.output_sigma[-1], slow.output_sigma[-1], rtol=1e-3)
    assert recovering._steady  # and P back at its steady state


def test_after_one_sample_missing_the_innovations_variance_is_the_textbook_filters(lab, monkeypatch):
    """The textbook steps after a change in the sensors present are all taken: over the whole of P
    (Frobenius) one gripper sample missing left it 0.6 % off, under CONVERGED, while the gripper's
    innovation variance was 2.4 times its steady one a sample later, and P was set to the steady state."""
    _, samples, measured = _noise_free_run(lab, steps=400)
    measured = measured + np.random.default_rng(3).normal(0.0, 0.01, measured.shape)
    measured[300, 0] = np.nan
    fast = _settled(ContactForceObserver(VibrationModel(lab, dlpf_cfg=3), LAB_SENSORS, dlpf_cfg=3)).update(
        samples, measured)
    _textbook_throughout(monkeypatch)
    slow = _settled(ContactForceObserver(VibrationModel(lab, dlpf_cfg=3), LAB_SENSORS, dlpf_cfg=3)).update(
        samples, measured)
    assert slow.innovation_sigma_mps2[301, 0] > 1.2 * slow.innovation_sigma_mps2[299, 0]  # what is at stake
    np.testing.assert_allclose(fast.innovation_sigma_mps2[301:], slow.innovation_sigma_mps2[301:], rtol=0.01)


def test_with_a_sensor_out_the_gain_of_those_left_follows_the_textbook_filter(lab, monkeypatch):
    """Past TEXTBOOK_STEPS of a sensor out, the steady gain of the sensors left takes over, in blocks:
    its estimates stay within 0.005 N (m/s²) of the textbook filter's, 0.03 N (a tenth of the 1σ)
    in its first 50 ms while P still moves to the fewer sensors' level, and its 1σ is never below
    the textbook one (the optimal gain's covariance is the smallest); the missing sensor has no
    innovation; and when it is back, the two meet again within as much."""
    _, samples, measured = _noise_free_run(lab, steps=1500)
    measured = measured + np.random.default_rng(5).normal(0.0, 0.01, measured.shape)
    measured[300:1100, 1] = np.nan
    blocks = _settled(ContactForceObserver(VibrationModel(lab, dlpf_cfg=3), LAB_SENSORS, dlpf_cfg=3))
    fast = blocks.update(samples, measured)
    during = slice(300 + kalman.TEXTBOOK_STEPS, 1100)
    monkeypatch.setattr(kalman, "TEXTBOOK_STEPS", 10 ** 9)
    slow = _settled(ContactForceObserver(VibrationModel(lab, dlpf_cfg=3), LAB_SENSORS, dlpf_cfg=3)).update(
        samples, measured)
    assert not np.array_equal(fast.outputs[during], slow.outputs[during])  # another gain ...
    settling = slice(during.start, during.start + 50)
    np.testing.assert_allclose(fast.outputs[settling], slow.outputs[settling], atol=3e-2)  # ... to the same
    for part in (slice(0, settling.start), slice(settling.stop, None)):  # estimates
        np.testing.assert_allclose(fast.outputs[part], slow.outputs[part], atol=5e-3)
    # (within 1e-4: the unbalance stage weighs the innovations by the gain's steady S^-1, not each sample's)
    assert np.all(fast.output_sigma[:1100] >= slow.output_sigma[:1100] * (1.0 - 1e-4))
    np.testing.assert_allclose(fast.output_sigma[during], slow.output_sigma[during], rtol=0.05)
    assert np.all(np.isnan(fast.innovation_mps2[300:1100, 1])) and np.all(np.isnan(fast.nis[300:1100, 1]))
    assert np.all(np.isfinite(fast.nis[:, [0, 2]]))
    assert list(blocks.missing) == [0, 800, 0]


def test_with_every_sensor_out_the_gain_of_none_is_the_textbook_time_update(lab, textbook_runs):
    """An outage of every sensor (a start's warm-up too) is the time update in blocks from its first
    sample, not textbook steps: the same estimates and 1σ as the textbook filter's over it, and after."""
    _, samples, measured = _noise_free_run(lab, steps=700)
    measured = measured + np.random.default_rng(6).normal(0.0, 0.01, measured.shape)
    measured[400:440] = np.nan  # shorter than TEXTBOOK_STEPS: the textbook filter steps all of it
    blocks = ContactForceObserver(VibrationModel(lab, dlpf_cfg=3), LAB_SENSORS, dlpf_cfg=3)
    fast = blocks.update(samples, measured)
    assert not any(not run.present.any() for run in textbook_runs)
    slow_observer = ContactForceObserver(VibrationModel(lab, dlpf_cfg=3), LAB_SENSORS, dlpf_cfg=3)
    slow_observer._time_update_only = lambda nothing: None  # the textbook filter over the outage
    slow = slow_observer.update(samples, measured)
    assert any(not run.present.any() for run in textbook_runs)
    np.testing.assert_allclose(fast.output_sigma, slow.output_sigma, rtol=1e-7)
    np.testing.assert_allclose(fast.outputs, slow.outputs, atol=1e-4)
    np.testing.assert_allclose(fast.innovation_mps2, slow.innovation_mps2, atol=1e-5, equal_nan=True)
    assert list(blocks.missing) == [40, 40, 40]


@pytest.mark.parametrize("out", [None, 0, 2])
def test_the_carried_covariance_is_the_constant_gains_joseph_recursion(lab, out):
    """P carried in blocks is the per-sample Joseph form of the filter's constant gain, here after an
    outage: with every sensor present the steady-state gain; with one out the steady-state gain of
    those left, and none on the missing sensor's bias."""
    observer = ContactForceObserver(VibrationModel(lab, dlpf_cfg=3), LAB_SENSORS, dlpf_cfg=3)
    contact = observer._filters[observer.engaged]
    a = contact.system
    present = np.ones(len(LAB_SENSORS), dtype=bool)
    if out is not None:
        present[out] = False
    filt = contact.for_presence(present)
    gain, h, r = filt.gain, a.h[present], a.r[np.ix_(present, present)]
    if out is not None:
        bias = a.layout.biases.start + out
        assert not filt.gain[:, out].any() and not filt.gain[bias].any()
        # the gain is the steady state of every state but that bias: P- = F (P- - K H P-) F^T + Q there
        seen = np.setdiff1d(np.arange(a.layout.size), [bias])
        f, q, k, hs = a.f[np.ix_(seen, seen)], a.q[np.ix_(seen, seen)], gain[np.ix_(seen, present)], h[:, seen]
        prior = _steady_prior(f, hs, q, r)
        np.testing.assert_allclose(k, prior @ hs.T @ np.linalg.inv(hs @ prior @ hs.T + r), rtol=1e-6,
                                   atol=1e-9 * np.abs(k).max())
    closed = np.eye(len(a.f)) - gain[:, present] @ h
    p = contact.steady.posterior
    for _ in range(20):  # a 20 ms outage: time updates only
        p = a.f @ p @ a.f.T + a.q
    start = p
    output_var, innovation_var = [], []
    for _ in range(71):  # more than a block of 32, and a rest of three powers of two
        p_prior = a.f @ p @ a.f.T + a.q
        innovation_var.append(np.diag(a.h @ p_prior @ a.h.T + a.r))
        p = closed @ p_prior @ closed.T + gain[:, present] @ r @ gain[:, present].T
        output_var.append(np.diag(a.outputs @ p @ a.outputs.T))
    carried_output, carried_innovation, after = filt.carry(start, 71)
    np.testing.assert_allclose(carried_output, output_var, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(carried_innovation, innovation_var, rtol=1e-6)
    np.testing.assert_allclose(after, p, rtol=1e-5, atol=1e-6 * np.abs(p).max())


def _steady_prior(f, h, q, r, steps=20_000):
    """The steady-state prior covariance by iterating the Riccati recursion (no Riccati solver)."""
    p = q.copy()
    for _ in range(steps):
        gain = p @ h.T @ np.linalg.inv(h @ p @ h.T + r)
        p = f @ (p - gain @ h @ p) @ f.T + q
        p = 0.5 * (p + p.T)
    return p


def test_a_contact_switch_carries_the_estimate_over(lab):
    model = VibrationModel(lab, dlpf_cfg=3)
    observer = ContactForceObserver(model, LAB_SENSORS, dlpf_cfg=3)
    held = HeldSpeeds(model.hover_speeds)
    first = model.advance(100, held)
    before = observer.update(first, np.column_stack([first.specific_force(s.point) for s in LAB_SENSORS]))
    model.set_contact("f", False)
    observer.set_contacts(model.engaged)
    second = model.advance(100, held)
    after = observer.update(second, np.column_stack([second.specific_force(s.point) for s in LAB_SENSORS]))
    assert np.all(after.output("contact_f") == 0.0)  # an open contact carries no force
    assert abs(after.output("contact_e")[0] - before.output("contact_e")[-1]) < 1.0  # no jump in the state


def test_a_gripper_that_closes_again_rests_where_the_estimate_has_it(lab):
    """The observer's model steps its inputs only (as observer_node's): the contact's rest force is the
    observer's, from its estimate at the switch, and the estimate follows the truth through it."""
    truth, fed = VibrationModel(lab), VibrationModel(lab, inputs_only=True)
    observer = ContactForceObserver(fed, LAB_SENSORS)
    held = HeldSpeeds(fed.hover_speeds)
    errors = []
    for switch in (None, False, True):
        if switch is not None:
            for model in (truth, fed):
                model.set_contact("f", switch)
            observer.set_contacts(fed.engaged)
        real, inputs = truth.advance(400, held), fed.advance(400, held)
        estimate = observer.update(inputs, np.column_stack([real.specific_force(s.point) for s in LAB_SENSORS]))
        errors.append(np.abs(estimate.output("contact_f") - real.output("contact_f")).max())
    assert max(errors) < 0.05, errors  # N; its 1 sigma 0.14


@pytest.mark.parametrize("outage", [False, True], ids=["sensors present", "in an outage"])
@pytest.mark.parametrize("rotors_on", [True, False])
def test_through_a_contact_switch_a_model_measuring_itself_through_its_dlpf_leaves_no_innovation(
        lab, rotors_on, outage):
    """The chips' filters take in the old contact state's reading over the switch's step: with the new
    state's, the innovations were 0.055 m/s² at hover and 3.0 hanging, the force estimate 0.49 and 21 N off.
    So too where the switch falls in an outage of every sensor (10 ms either side): its time update
    in blocks took the new state's rows, and the force was up to 11 N off on the rotors stopped."""
    speeds = HeldSpeeds(VibrationModel(lab).hover_speeds * (1.0 if rotors_on else 0.0))
    truth, fed = VibrationModel(lab, dlpf_cfg=3), VibrationModel(lab, dlpf_cfg=3)
    for model in (truth, fed):
        model.reset(0.0, speeds.speeds_rads)
    observer = _settled(ContactForceObserver(fed, LAB_SENSORS, dlpf_cfg=3))
    first = truth.advance(300, speeds)
    before = np.column_stack([first.specific_force(s.point) for s in LAB_SENSORS])
    before[290:] = np.nan if outage else before[290:]
    observer.update(fed.advance(300, speeds), before)
    for model in (truth, fed):
        model.set_contact("e", False)
    observer.set_contacts(fed.engaged)
    real, inputs = truth.advance(300, speeds), fed.advance(300, speeds)
    after = np.column_stack([real.specific_force(s.point) for s in LAB_SENSORS])
    after[:10] = np.nan if outage else after[:10]
    estimate = observer.update(inputs, after)
    np.testing.assert_allclose(np.nan_to_num(estimate.innovation_mps2), 0.0, atol=1e-4)
    np.testing.assert_allclose(estimate.output("contact_f"), real.output("contact_f"), atol=1e-3)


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


def test_on_a_landing_drawn_from_its_own_model_the_observer_is_consistent(lab):
    """The Monte-Carlo check of the filter itself (synthetic: its own augmented system and noise): each
    sensor's mean NIS over the deceleration within the 99.9 % band of the mean of that many chi-square(1),
    the contact force's error its own 1σ, and no unbalance error learned (the truth has the model's).
    Seeds 1-4 gave NIS 0.96-1.07 and error / 1σ 0.94-1.01; the 0.3-0.4 of the line sensors on the
    matched landing is its 1 N of line force that the matched landing does not hold."""
    landing = own_model_landing(lab, seed=1)
    estimate, open_loop = observe_landing(lab, landing)
    inside = (landing.time_s >= landing.window_s[0]) & (landing.time_s <= landing.window_s[1])
    count = int(inside.sum())
    low, high = chi2.ppf([0.0005, 0.9995], count) / count
    nis = np.mean(estimate.nis[inside], axis=0)
    assert np.all((nis > low) & (nis < high)), nis
    errors = force_errors(landing, estimate, open_loop)
    np.testing.assert_allclose(errors.estimate_whole / errors.estimate_sigma, 1.0, atol=0.15)
    assert np.all(np.abs(estimate.unbalance_error[inside]) < 3.0 * estimate.unbalance_sigma[inside] + 0.02)


def test_gusts_are_the_observers_line_forces_in_size_and_memory():
    time_s = np.arange(200_000) * 1e-3
    noise = ObserverNoise(line_force_n=0.5, force_correlation_s=0.02)
    [force] = gusts(time_s, ["line_e"], noise, np.random.default_rng(3)).values()
    assert np.std(force) == pytest.approx(0.5, rel=0.05)
    lag = 20  # samples: one correlation time
    assert np.corrcoef(force[:-lag], force[lag:])[0, 1] == pytest.approx(np.exp(-1.0), abs=0.03)


def test_a_zero_pulse_changes_nothing(lab):
    plain = synthetic_landing(lab, (), seed=2)
    zero = synthetic_landing(lab, (), seed=2, pulse=ForcePulse("line_e", 2.0, 2.05, 0.0))
    np.testing.assert_allclose(zero.true_contact_n, plain.true_contact_n, atol=1e-9)
    np.testing.assert_array_equal(zero.measured_mps2, plain.measured_mps2)


def test_an_unbalance_error_is_a_rotor_force_error_along_the_regressor(lab):
    """The observer's unbalance error (a, b): a true unbalance 1.3 times the model's, or turned by 0.4 rad."""
    speeds = np.array([[174.0, 170.0, 150.0, 0.0]])
    phases = np.array([[0.3, 1.0, 2.0, 4.0]])
    regressor = unbalance_regressor(lab.rotors, speeds, phases)[0]
    nominal = input_rows(lab.rotors, lab.gravity, speeds, phases)[0, ROTOR_INPUTS]
    stronger = apply_offsets(lab, list(UNBALANCE_13)).rotors
    np.testing.assert_allclose(input_rows(stronger, lab.gravity, speeds, phases)[0, ROTOR_INPUTS] - nominal,
                               regressor @ [0.3, 0.0], atol=1e-12)
    turned = input_rows(lab.rotors, lab.gravity, speeds, phases - 0.4)[0, ROTOR_INPUTS]
    np.testing.assert_allclose(turned - nominal, regressor @ [np.cos(0.4) - 1.0, np.sin(0.4)], atol=1e-12)


def _augmented_filter(observer, samples, measured, prior_sigma):
    """The textbook Kalman filter on X augmented with a constant (a, b): what the two stages must equal.

    Returns the contact forces (K, 2) and (a, b) (K, 2)."""
    a = observer._filters[observer.engaged].system
    n = a.layout.size
    r_all = unbalance_regressor(observer._rotors, samples.rotor_speed_rads, samples.rotor_phase_rad)
    x = np.concatenate([observer._x, np.zeros(2)])
    m0 = prior_sigma ** 2 * np.eye(2)
    v0 = observer._v
    p = np.block([[observer._p + v0 @ m0 @ v0.T, v0 @ m0], [m0 @ v0.T, m0]])
    u_prev, r_prev = observer._u, observer._regressor
    forces, betas = [], []
    for u, r, m in zip(samples.inputs, r_all, measured):
        f = np.block([[a.f, a.g0[:, ROTOR_INPUTS] @ r_prev + a.g1[:, ROTOR_INPUTS] @ r], [np.zeros((2, n)), np.eye(2)]])
        h = np.hstack([a.h, a.j[:, ROTOR_INPUTS] @ r])
        q = np.zeros((n + 2, n + 2))
        q[:n, :n] = a.q
        x = f @ x + np.concatenate([a.g0 @ u_prev + a.g1 @ u, np.zeros(2)])
        p = f @ p @ f.T + q
        s = h @ p @ h.T + a.r
        gain = np.linalg.solve(s, h @ p).T
        x = x + gain @ (m - h @ x - a.j @ u)
        p = p - gain @ s @ gain.T
        p = 0.5 * (p + p.T)
        out = a.outputs[:2]
        forces.append(out @ x[:n] + a.output_inputs[:2] @ u + (a.output_inputs[:2, ROTOR_INPUTS] @ r) @ x[n:])
        betas.append(x[n:].copy())
        u_prev, r_prev = u, r
    return np.array(forces), np.array(betas)


def test_the_two_stages_are_the_filter_augmented_with_the_unbalance_error(lab, monkeypatch):
    """Friedland's separation: with (a, b) constant (no forgetting), the estimates are the augmented filter's."""
    truth = VibrationModel(apply_offsets(lab, list(UNBALANCE_13)), dlpf_cfg=3)
    model = VibrationModel(lab, dlpf_cfg=3)
    noise = ObserverNoise(unbalance_memory_s=1e9)
    _textbook_throughout(monkeypatch)  # the textbook first stage: no round-off of blocks
    observer = ContactForceObserver(model, LAB_SENSORS, noise, dlpf_cfg=3)
    profile = landing_profile(lab)
    truth_samples, samples = truth.advance(150, profile), model.advance(150, profile)
    measured = np.column_stack([truth_samples.specific_force(s.point) for s in LAB_SENSORS])
    measured += np.random.default_rng(5).normal(0.0, 0.003, measured.shape)
    forces, betas = _augmented_filter(observer, samples, measured, noise.unbalance_error)
    estimate = observer.update(samples, measured)
    # (round-off: 1e-7 of the unbalance from a start's steady covariance, 1.2e-7 from its stationary one)
    np.testing.assert_allclose(estimate.unbalance_error, betas, atol=3e-7)
    np.testing.assert_allclose(np.column_stack([estimate.output("contact_e"), estimate.output("contact_f")]), forces,
                               atol=1e-6)


def test_a_robot_that_hovered_with_another_unbalance_is_followed_from_the_start(lab):
    """Noise-free sensors on a robot with twice the model's unbalance: its vibration at the start already holds
    the error (``unbalance.hover_sensitivity``), so (a, b) is (1, 0) at once and the force is the truth's."""
    truth = VibrationModel(apply_offsets(lab, ["rotors.unbalance_amplitude*=2"]), dlpf_cfg=3)
    model = VibrationModel(lab, dlpf_cfg=3)
    observer = ContactForceObserver(model, LAB_SENSORS, dlpf_cfg=3)
    held = HeldSpeeds(model.hover_speeds)
    truth_samples, samples = truth.advance(500, held), model.advance(500, held)
    estimate = observer.update(samples, np.column_stack([truth_samples.specific_force(s.point) for s in LAB_SENSORS]))
    later = slice(100, None)
    np.testing.assert_allclose(estimate.unbalance_error[later], [[1.0, 0.0]] * 400, atol=0.01)
    error = estimate.output("contact_e")[later] - truth_samples.output("contact_e")[later]
    open_loop = samples.output("contact_e")[later] - truth_samples.output("contact_e")[later]
    assert np.sqrt(np.mean(error ** 2)) < 0.01 * np.sqrt(np.mean(open_loop ** 2))


def test_on_an_unbalance_mismatch_the_unbalance_error_is_learned(lab):
    """Synthetic: the lab model with 1.3 times its unbalance, datasheet sensors: (a, b) is about (0.3, 0) by
    the end of the hover, within 3 of its own 1 sigma."""
    landing = synthetic_landing(lab, UNBALANCE_13, seed=1)
    estimate, _ = observe_landing(lab, landing)
    at = np.searchsorted(landing.time_s, landing.window_s[0])
    sigma = estimate.unbalance_sigma[at]
    assert np.all(sigma < 0.05)
    assert np.all(np.abs(estimate.unbalance_error[at] - [0.3, 0.0]) < 3.0 * sigma)


def test_an_unbalance_mismatch_leaves_the_estimate_as_good_as_on_a_matched_landing(lab):
    """Synthetic, issue #10's mismatch: what is left of the estimate's error is what it has on the matched landing
    (sensor noise through the gain), not the unbalance's."""
    matched = synthetic_landing(lab, (), seed=1)
    matched_errors = force_errors(matched, *observe_landing(lab, matched))
    mismatched = synthetic_landing(lab, MISMATCH, seed=1)
    errors = force_errors(mismatched, *observe_landing(lab, mismatched))
    assert np.all(errors.estimate_dynamic < 1.05 * matched_errors.estimate_dynamic)
    assert np.all(errors.estimate_dynamic < errors.open_loop_dynamic / 3)  # issue #10's target (seeds 1-6: 0.24-0.33)


def test_a_mismatch_the_observer_absorbs_is_flagged_within_half_a_second_and_a_match_never(lab):
    """Issue #10 asks the NIS to leave its band within 0.5 s of a mismatch; the observer learns a
    wrong unbalance as its estimate, so the NIS stays in band, and the estimate is the detector
    (synthetic landings, seed 1)."""
    from hvtir_vibration.observe.unbalance import unbalance_mismatch

    for offsets, flagged_by_s in ((MISMATCH, 0.5), ((), None)):
        estimate, _ = observe_landing(lab, synthetic_landing(lab, offsets, seed=1))
        flags = [unbalance_mismatch(e, s) is not None
                 for e, s in zip(estimate.unbalance_error.tolist(), estimate.unbalance_sigma.tolist())]
        if flagged_by_s is None:
            assert not any(flags)
        else:
            assert any(flags) and estimate.time_s[flags.index(True)] < flagged_by_s
            assert "1.3" in (unbalance_mismatch(estimate.unbalance_error[len(flags) // 2].tolist(),
                                                estimate.unbalance_sigma[len(flags) // 2].tolist()) or "")


def test_the_unbalance_regression_sample_by_sample_is_the_regression_of_the_block():
    rng = np.random.default_rng(4)
    sensitivity, innovation = rng.normal(size=(50, 3, 2)), rng.normal(size=(50, 3))
    weight = np.diag([2.0, 1.0, 0.5])
    block = UnbalanceRegression(1.0, 1.0, 1e-3).update(sensitivity, weight, innovation)
    each = UnbalanceRegression(1.0, 1.0, 1e-3)
    beliefs = [each.update(sensitivity[k:k + 1], weight, innovation[k:k + 1]) for k in range(50)]
    for field in ("prior_mean", "prior_covariance", "mean", "covariance"):
        np.testing.assert_allclose(np.vstack([getattr(b, field) for b in beliefs]), getattr(block, field), rtol=1e-12)
