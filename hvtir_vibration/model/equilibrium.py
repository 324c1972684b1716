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

"""Static equilibria and the harmonic steady state of the rotor unbalance (MODEL.md section 5)."""
from __future__ import annotations

from typing import cast

import numpy as np

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.errors import HvtirError
from hvtir_vibration.model.config import RotorConfig
from hvtir_vibration.model.inputs import ROTOR_COUNT, unbalance
from hvtir_vibration.model.statespace import ContinuousSystem

#: Beyond this condition number K has a free (unrestrained) motion in float64.
_SINGULAR_CONDITION = 1e13


def is_restrained(system: ContinuousSystem) -> bool:
    """Whether every motion strains some spring (K is regular), so a static equilibrium exists."""
    return bool(np.linalg.cond(system.assembly.stiffness) <= _SINGULAR_CONDITION)


def static_displacement(system: ContinuousSystem, u: FloatArray) -> FloatArray:
    """m (rad for tilts), solution of K x = B u."""
    stiffness = system.assembly.stiffness
    if not is_restrained(system):
        raise HvtirError(
            f"no static equilibrium with contacts {sorted(system.engaged) or 'none'} engaged: the robot is not "
            f"held by the line (K's condition number {np.linalg.cond(stiffness):.1e}: some motion strains no "
            "spring, or only one far weaker than the rest, such as the tilts' m g robot.hang_depth)"
        )
    # float64 in, float64 out: numpy's stubs widen solve's result to any floating type
    return cast(FloatArray, np.linalg.solve(stiffness, system.input_matrix @ u))


def unbalance_steady_state(
    system: ContinuousSystem, rotors: RotorConfig, speeds_rads: FloatArray, phases_rad: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Displacement and velocity of the unbalance forces' harmonic steady state at the phases given.

    x_h = Re{(K - w^2 M + i w C)^-1 b A e^(i phi)}, velocity Re{i w (...)}, summed over rotors.
    """
    asm = system.assembly
    n = len(asm.dofs)
    x = np.zeros(n)
    v = np.zeros(n)
    for i in range(ROTOR_COUNT):
        w = float(speeds_rads[i])
        amplitude = float(unbalance(rotors, np.array(w), np.array(0.0)))
        if amplitude == 0.0:
            continue
        dynamic = asm.stiffness - w**2 * asm.mass + 1j * w * asm.damping
        response = np.linalg.solve(dynamic, system.input_matrix[:, i] * amplitude * np.exp(1j * phases_rad[i]))
        x += response.real
        v += (1j * w * response).real
    return x, v
