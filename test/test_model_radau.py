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

"""The discretised model against an independent stiff ODE solver (scipy Radau).

The reference integrates M x'' + C x' + K x = B u(t) with the inputs evaluated in
continuous time (rotor phase integrated as extra ODE states, phi_i' = omega_i(t)), so it
sees neither the grid nor the first-order hold of the model.
"""
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hvtir_vibration.model import LandingProfile, VibrationModel, load_config
from hvtir_vibration.model.inputs import input_rows, integrate_phase
from hvtir_vibration.model.reference import absolute_tolerances, radau_outputs

CONFIG_DIR = Path(__file__).resolve().parents[1] / "config"
DT = 1e-3
WATCHED = ("gripper_e", "line_e", "body", "contact_e")


@pytest.fixture(scope="module")
def lab():
    return load_config(CONFIG_DIR / "hvtir_lab.yaml")


def rms(x):
    return float(np.sqrt(np.mean(x**2)))


def test_landing_matches_radau_within_one_percent(lab):
    model = VibrationModel(lab, dt=DT)
    profile = LandingProfile(lab.rotors.hover_speed)
    steps = round(profile.duration_s / DT)
    t_eval = DT * np.arange(1, steps + 1)
    reference = radau_outputs(model, profile, t_eval)
    samples = model.advance(steps, profile)
    np.testing.assert_allclose(samples.time_s, t_eval, rtol=0, atol=1e-12)
    start, end = profile.ramp_window_s
    window = (t_eval >= start) & (t_eval <= end)
    for name in WATCHED:
        i = samples.output_names.index(name)
        want, got = reference[window, i], samples.outputs[window, i]
        assert np.abs(got).max() == pytest.approx(np.abs(want).max(), rel=0.01), name
        assert rms(got) == pytest.approx(rms(want), rel=0.01), name
        # Samples, not only statistics: the model follows the reference point by point.
        assert np.abs(got - want).max() < 0.01 * np.abs(want).max(), name


def test_same_piecewise_linear_input_is_exact(lab):
    """With Radau fed the model's own grid inputs joined linearly, only solver error remains."""
    model = VibrationModel(lab, dt=DT)
    profile = LandingProfile(lab.rotors.hover_speed)
    model.advance(450, profile)  # into the hold, just before the ramp starts at 0.5 s
    steps = 120
    t_grid = model.time_s + DT * np.arange(steps + 1)
    speeds = profile.speeds_at(t_grid)
    # Constant hover speed so far: the phase is gamma + omega t exactly.
    phase0 = np.array(lab.rotors.unbalance_phases) + speeds[0] * model.time_s
    phases = np.vstack([phase0, integrate_phase(phase0, speeds[0], speeds[1:], DT)])
    u_grid = input_rows(lab.rotors, lab.gravity, speeds, phases)
    system = model.system
    a, b = system.a, system.b

    def rhs(t, x):
        k = min(int((t - t_grid[0]) / DT), steps - 1)
        alpha = (t - t_grid[k]) / DT
        return a @ x + b @ ((1 - alpha) * u_grid[k] + alpha * u_grid[k + 1])

    n = system.dof_count
    sol = solve_ivp(rhs, (t_grid[0], t_grid[-1]), model.state, method="Radau", t_eval=t_grid[1:],
                    jac=lambda t, x: a, rtol=1e-10, atol=1e-2 * absolute_tolerances(n)[: 2 * n])
    assert sol.success, sol.message
    reference = sol.y.T @ system.c.T + u_grid[1:] @ system.d.T
    got = model.advance(steps, profile).outputs
    relative = np.abs(got - reference).max(axis=0) / np.abs(reference).max(axis=0)
    assert relative.max() < 1e-6, relative
