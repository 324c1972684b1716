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

"""Natural modes and static equilibria of the assembled system (the ``modes`` command)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import linalg

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.model.config import GRIPPERS, ModelConfig
from hvtir_vibration.model.elements import dof_index
from hvtir_vibration.model.equilibrium import static_displacement
from hvtir_vibration.model.inputs import static_input_rows
from hvtir_vibration.model.statespace import ContinuousSystem
from hvtir_vibration.model.structure import contact_switch


@dataclass(frozen=True)
class Mode:
    frequency_hz: float  # undamped natural frequency
    damping_ratio: float  # modal: phi^T C phi / (2 w) of the mass-normalised undamped mode; > 1 overdamped


@dataclass(frozen=True)
class StaticState:
    """Equilibrium at constant rotor speeds: line deflection (m, up +) and contact forces (N)."""

    speeds_rads: tuple[float, ...]
    line_deflection_m: dict[str, float]  # at each gripper's contact point
    contact_force_n: dict[str, float]  # line on gripper, up +
    lowest_line_node_m: float


def natural_modes(system: ContinuousSystem) -> list[Mode]:
    """Undamped frequencies from K v = w^2 M v, and each mode's modal damping ratio.

    The modal ratio is exact where the damping is proportional and the usual measure where it
    is not.  Pairing each frequency with the pole of A nearest in size, as before, gave
    overdamped line modes (real poles far from w) other modes' poles on a fine line: 239 of
    314 modes on the lab line cut into 300 segments, every ratio capped at 1.
    """
    asm = system.assembly
    omega2, shapes = linalg.eigh(asm.stiffness, asm.mass)  # shapes mass-normalised: phi^T M phi = 1
    undamped = np.sqrt(np.clip(omega2, 0.0, None))
    modal_damping = np.einsum("ji,jk,ki->i", shapes, asm.damping, shapes)  # phi^T C phi = 2 zeta w
    return [Mode(w / (2 * math.pi), float(c / (2 * w)) if w > 0 else 0.0) for w, c in zip(undamped, modal_damping)]


def static_state(config: ModelConfig, system: ContinuousSystem, speeds_rads: FloatArray) -> StaticState:
    u = static_input_rows(config.rotors, config.gravity, np.asarray(speeds_rads, float)[None, :])[0]
    x = static_displacement(system, u)
    structure = system.structure
    index = dof_index(structure.dofs)
    deflection, force = {}, {}
    for gripper in GRIPPERS:
        contact = structure.element(contact_switch(gripper))
        deflection[gripper] = float(contact.p_prime.row(index) @ x)
        engaged = contact.switch in system.engaged
        force[gripper] = float(-contact.stiffness * (contact.difference_row(index) @ x)) if engaged else 0.0
    line_nodes = [index[d.name] for d in structure.dofs if d.name.startswith("line_node_")]
    return StaticState(tuple(float(s) for s in speeds_rads), deflection, force, float(x[line_nodes].min()))
