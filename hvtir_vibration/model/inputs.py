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

"""Rotor speeds -> the force inputs of the state space (MODEL.md section 4).

Per rotor i: lift F_i = C_F rho n_i^2 D_p^4 with n_i = omega_i / 2 pi, plus the unbalance
T_i = A (omega_i / omega_hover)^2 cos(phi_i), whose phase phi_i is integrated from the speed
(omega * t is wrong once the speed changes).
"""
from __future__ import annotations

import math

import numpy as np

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.model.config import GRIPPERS, ROTORS, RotorConfig

ROTOR_COUNT = len(ROTORS)


def lift(config: RotorConfig, speed_rads: FloatArray) -> FloatArray:
    """N, lift of rotors turning at ``speed_rads`` (rad/s)."""
    revs = np.asarray(speed_rads) / (2.0 * math.pi)
    return config.lift_per_rev2 * revs**2


def unbalance_amplitude(config: RotorConfig, speed_rads: FloatArray) -> FloatArray:
    """N, amplitude of the unbalance of rotors turning at ``speed_rads``: it fades with the square of the speed."""
    ratio = np.asarray(speed_rads) / config.hover_speed
    return config.unbalance_amplitude * ratio**2


def unbalance(config: RotorConfig, speed_rads: FloatArray, phase_rad: FloatArray) -> FloatArray:
    """N, vertical unbalance force."""
    return unbalance_amplitude(config, speed_rads) * np.cos(phase_rad)


def unbalance_regressor(config: RotorConfig, speed_rads: FloatArray, phase_rad: FloatArray) -> FloatArray:
    """N, (..., 4, 2): per rotor, the unbalance in phase and in quadrature, A (omega / omega_hover)^2 [cos, sin].

    An error (a, b) in the unbalance's amplitude and phase is a rotor force error of
    ``regressor @ [a, b]``: a true unbalance of (1 + a) times the model's, or one turned
    by atan(b / (1 + a)), is the model's plus that.
    """
    amplitude: FloatArray = unbalance_amplitude(config, speed_rads)[..., None]
    phase = np.asarray(phase_rad)[..., None]
    regressor: FloatArray = amplitude * np.concatenate([np.cos(phase), np.sin(phase)], axis=-1)
    return regressor


def integrate_phase(phase0: FloatArray, speed0: FloatArray, speeds: FloatArray, dt: float) -> FloatArray:
    """rad, rotor phases at each row of ``speeds`` (K, 4), trapezoidal from (phase0, speed0).

    Exact when the speed is linear between grid samples, which is how the grid carries it.
    """
    before = np.concatenate([speed0[None, :], speeds[:-1]])
    phases: FloatArray = phase0 + (0.5 * dt) * (before + speeds).cumsum(axis=0)
    return phases


def input_rows(config: RotorConfig, gravity: float, speeds: FloatArray, phases: FloatArray,
               rests_n: FloatArray | None = None) -> FloatArray:
    """State-space inputs u (K, 7): rotor forces a..d in N, g in m/s^2, then each gripper's contact
    rest force in N (``rests_n``, GRIPPERS order; default 0: engaged from the start)."""
    forces = lift(config, speeds) + unbalance(config, speeds, phases)
    return _with_constants(forces, gravity, rests_n)


def static_input_rows(config: RotorConfig, gravity: float, speeds: FloatArray,
                      rests_n: FloatArray | None = None) -> FloatArray:
    """Inputs u (K, 7) of lift, gravity and the contacts' rest forces alone, for static equilibria."""
    return _with_constants(lift(config, speeds), gravity, rests_n)


def _with_constants(forces: FloatArray, gravity: float, rests_n: FloatArray | None) -> FloatArray:
    rests = np.zeros(len(GRIPPERS)) if rests_n is None else np.asarray(rests_n, dtype=float)
    return np.column_stack([forces, np.full(forces.shape[0], gravity), np.tile(rests, (forces.shape[0], 1))])
