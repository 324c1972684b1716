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

"""A continuous-time reference solution of the model, for validating its discretisation.

``scipy.integrate.solve_ivp(method="Radau")`` integrates M x'' + C x' + K x = B u(t) with
the inputs evaluated in continuous time (the rotor phases integrated as extra ODE states,
phi_i' = omega_i(t)), so it sees neither the grid nor the first-order hold of
``VibrationModel``.  Slow (seconds for the lab landing): tests and benchmarks only.
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.model.inputs import ROTOR_COUNT, input_rows
from hvtir_vibration.model.statespace import REST_INPUTS
from hvtir_vibration.model.schedules import SpeedSchedule
from hvtir_vibration.model.simulator import VibrationModel


def absolute_tolerances(dofs: int) -> FloatArray:
    """Per-state atol: m, m/s, then rad; states are ~1e-5 m and ~1e-3 m/s, phases ~1e2 rad."""
    return np.concatenate([np.full(dofs, 1e-13), np.full(dofs, 1e-11), np.full(ROTOR_COUNT, 1e-9)])


def radau_outputs(model: VibrationModel, schedule: SpeedSchedule, t_eval: FloatArray,
                  rtol: float = 1e-8) -> FloatArray:
    """Outputs (K, p) of the continuous system on ``t_eval`` from the model's present state.

    Runs the model's present contact state and starts from its state and rotor phases
    at ``model.time_s``; the model itself is not advanced.
    """
    config = model.config
    rotors = config.rotors
    system = model.system
    a, b, c, d = system.a, system.b, system.c, system.d
    s = a.shape[0]

    def inputs(t: float | FloatArray, phases: FloatArray) -> tuple[FloatArray, FloatArray]:
        speeds = schedule.speeds_at(np.atleast_1d(t))
        return input_rows(rotors, config.gravity, speeds, np.atleast_2d(phases), model.input_row[REST_INPUTS]), speeds

    def rhs(t: float, y: FloatArray) -> FloatArray:
        u, speeds = inputs(t, y[s:])
        return np.concatenate([a @ y[:s] + b @ u[0], speeds[0]])

    def jacobian(t: float, y: FloatArray) -> FloatArray:
        speed = schedule.speeds_at(np.array([t]))[0]
        jac = np.zeros((s + ROTOR_COUNT, s + ROTOR_COUNT))
        jac[:s, :s] = a
        # d(unbalance_i)/d(phi_i) = -A (omega_i / omega_hover)^2 sin(phi_i)
        slope = -rotors.unbalance_amplitude * (speed / rotors.hover_speed) ** 2 * np.sin(y[s:])
        jac[:s, s:] = b[:, :ROTOR_COUNT] * slope[None, :]
        return jac

    y0 = np.concatenate([model.state, model.rotor_phases_rad])
    sol = solve_ivp(rhs, (model.time_s, t_eval[-1]), y0, method="Radau", t_eval=t_eval,
                    jac=jacobian, rtol=rtol, atol=absolute_tolerances(s // 2))
    if not sol.success:
        raise RuntimeError(f"Radau reference failed: {sol.message}")
    u, _ = inputs(t_eval, sol.y[s:].T)
    outputs: FloatArray = sol.y[:s].T @ c.T + u @ d.T
    return outputs
