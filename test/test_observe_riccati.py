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

"""The steady-state Riccati solution by doubling: scipy's solution, without holding the interpreter."""
import threading
import time

import numpy as np
import pytest
from scipy.linalg import solve_discrete_are

from hvtir_vibration.model import VibrationModel, load_config
from hvtir_vibration.observe.riccati import steady_prior
from hvtir_vibration.observe.system import ObserverNoise, augmented_system
from hvtir_vibration.observe.validation import LAB_SENSORS
from hvtir_vibration.paths import shipped_config


@pytest.fixture(scope="module")
def lab_system():
    model = VibrationModel(load_config(shipped_config("hvtir_lab.yaml")), dlpf_cfg=3)
    return augmented_system(model, model.engaged, LAB_SENSORS, ObserverNoise(), 3)


def _residual(p, f, h, q, r):
    s = h @ p @ h.T + r
    return np.linalg.norm(f @ p @ f.T - f @ p @ h.T @ np.linalg.solve(s, h @ p @ f.T) + q - p) / np.linalg.norm(p)


def test_the_observers_riccati_solution_is_scipys(lab_system):
    a = lab_system
    p = steady_prior(a.f, a.h, a.q, a.r)
    expected = solve_discrete_are(a.f.T, a.h.T, a.q, a.r)
    assert np.linalg.norm(p - expected) <= 1e-8 * np.linalg.norm(expected)
    assert _residual(p, a.f, a.h, a.q, a.r) < 1e-9
    np.testing.assert_array_equal(p, p.T)


def test_a_small_random_system_against_scipy():
    rng = np.random.default_rng(2)
    f = rng.normal(size=(6, 6))
    f *= 1.2 / np.max(np.abs(np.linalg.eigvals(f)))  # unstable, and observed
    h, q, r = rng.normal(size=(2, 6)), np.eye(6) * 0.1, np.eye(2) * 0.01
    expected = solve_discrete_are(f.T, h.T, q, r)
    np.testing.assert_allclose(steady_prior(f, h, q, r), expected, rtol=1e-9, atol=1e-12 * np.abs(expected).max())


def test_a_random_walk_no_measurement_sees_has_no_steady_state(lab_system):
    a = lab_system  # without the first sensor, its bias walks unseen
    with pytest.raises(np.linalg.LinAlgError, match="no steady state"):
        steady_prior(a.f, a.h[1:], a.q, a.r[1:, 1:])


def test_other_threads_run_while_it_solves(lab_system):
    """scipy's QZ holds the interpreter for the whole solve; here a thread beside it keeps running."""
    a = lab_system
    big = np.kron(np.eye(4), a.f), np.kron(np.eye(4), a.h), np.kron(np.eye(4), a.q), np.kron(np.eye(4), a.r)
    done, gaps = threading.Event(), []

    def solve():
        steady_prior(*big)
        done.set()

    solver = threading.Thread(target=solve)
    start = last = time.perf_counter()
    solver.start()
    while not done.is_set():
        sum(range(100))
        now = time.perf_counter()
        gaps.append(now - last)
        last = now
    solver.join()
    # scipy's solver here: one gap of half the solve (0.8-1.1 of 1.7-1.9 s), this one 0.01 s
    assert max(gaps) < 0.1 * (time.perf_counter() - start)


@pytest.mark.parametrize("dlpf_cfg, noise", [(None, ObserverNoise(line_force_n=20.0)),
                                             (None, ObserverNoise(force_correlation_s=60.0))])
def test_where_doubling_does_not_settle_the_solution_is_still_found(dlpf_cfg, noise):
    """Large line forces or an unfiltered chip leave doubling wandering at 1e-9 to 1e-2 of P: the
    node refused to start, saying the sensors were not on the robot."""
    model = VibrationModel(load_config(shipped_config("hvtir_lab.yaml")), dlpf_cfg=dlpf_cfg)
    a = augmented_system(model, model.engaged, LAB_SENSORS, noise, dlpf_cfg)
    p = steady_prior(a.f, a.h, a.q, a.r)
    assert _residual(p, a.f, a.h, a.q, a.r) < 1e-9
    gain = a.f @ np.linalg.solve(a.h @ p @ a.h.T + a.r, a.h @ p).T
    assert np.max(np.abs(np.linalg.eigvals(a.f - gain @ a.h))) < 1.0


def test_a_solution_whose_gain_does_not_stabilise_is_never_returned():
    """With 1e4 N of line force and DLPF 0, doubling settled on a P of 5e273 whose closed loop grew:
    the estimates were NaN from the second sample, on a node reporting OK.  Now scipy's solver
    tries (whether it succeeds on so ill-conditioned a pair depends on its version): a P is
    returned only if it stabilises."""
    model = VibrationModel(load_config(shipped_config("hvtir_lab.yaml")), dlpf_cfg=0)
    a = augmented_system(model, model.engaged, LAB_SENSORS, ObserverNoise(line_force_n=1e4), 0)
    try:
        p = steady_prior(a.f, a.h, a.q, a.r)
    except np.linalg.LinAlgError as error:
        assert "no steady state" in str(error)
        return
    gain = a.f @ np.linalg.solve(a.h @ p @ a.h.T + a.r, a.h @ p).T
    assert np.all(np.isfinite(p)) and np.max(np.abs(np.linalg.eigvals(a.f - gain @ a.h))) < 1.0


def test_a_robot_flying_free_has_no_steady_state_and_scipys_solver_is_not_tried(monkeypatch):
    """Both grippers open, the robot's height is seen by no accelerometer: no stabilising solution
    exists, and scipy's solver, tried where doubling failed, held the interpreter 1.3 s on the field
    config for none, at a live observer's first switch into that state."""
    model = VibrationModel(load_config(shipped_config("hvtir_lab.yaml")), dlpf_cfg=3)
    free = augmented_system(model, frozenset(), LAB_SENSORS, ObserverNoise(), 3)

    def refused(*args, **kwargs):
        raise AssertionError("scipy's solver was tried")

    monkeypatch.setattr("scipy.linalg.solve_discrete_are", refused)
    with pytest.raises(np.linalg.LinAlgError, match="neither stable nor observed"):
        steady_prior(free.f, free.h, free.q, free.r)
