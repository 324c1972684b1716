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

"""Continuous state space of a structure for one set of engaged contacts.

M x'' + C x' + K x = B u, state [x, x'], input u = [rotor forces (N) in ROTORS order, g,
each contact's rest force (N)].  Outputs are exact from state and input: an acceleration
is d M^-1 (B u - C x' - K x), never a finite difference; an element force is
-(k d x + c d x') + f_r, f_r = k r its rest force (a contact's; 0 for other elements).

A switched element (a gripper's contact) engages at the extension r it finds: a gripper
closes on the line where the line is, with no force.  Its spring then pulls towards r, not
towards the unloaded x = 0: the rest force k r is an input held from the switch on (0 for a
contact engaged from the start).  Taken as at rest at x = 0, a gripper re-closing 0.3 mm off
gave 4.4 kN.  A force, not the extension, is the input: a column k d (k = 3.5e7 N/m) in B
raised the matrix exponential's round-off in the other columns past what the model's e/f
symmetry test allows (2.6e-8 against 3.7e-10 m/s²).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.model.config import GRIPPERS, ROTORS
from hvtir_vibration.model.elements import Assembly, Element, Point, assemble, dof_index
from hvtir_vibration.model.structure import Structure, contact_switch

#: The contact switches whose rest forces are inputs, in their columns' order.
RESTING_SWITCHES: tuple[str, ...] = tuple(contact_switch(g) for g in GRIPPERS)
INPUT_NAMES: tuple[str, ...] = (tuple(f"force_rotor_{i}" for i in ROTORS) + ("gravity",)
                                + tuple(f"rest_force_{switch}" for switch in RESTING_SWITCHES))
GRAVITY_INPUT = len(ROTORS)
#: The rotor force columns of u, in ROTORS order.
ROTOR_INPUTS = slice(0, len(ROTORS))
#: The contacts' rest force columns of u (N), in RESTING_SWITCHES order.
REST_INPUTS = slice(GRAVITY_INPUT + 1, GRAVITY_INPUT + 1 + len(RESTING_SWITCHES))


@dataclass(frozen=True)
class ContinuousSystem:
    structure: Structure
    engaged: frozenset[str]
    assembly: Assembly = field(repr=False)
    input_matrix: FloatArray = field(repr=False)  # B over DOFs, (n, m)
    a: FloatArray = field(repr=False)  # (2n, 2n)
    b: FloatArray = field(repr=False)  # (2n, m)
    c: FloatArray = field(repr=False)  # (p, 2n)
    d: FloatArray = field(repr=False)  # (p, m)

    @property
    def dof_count(self) -> int:
        return len(self.assembly.dofs)


def input_matrix(structure: Structure, engaged: frozenset[str]) -> FloatArray:
    """B over the DOFs (n, m): rotor forces, gravity, and each engaged contact's rest force k r,
    along its difference row."""
    index = dof_index(structure.dofs)
    columns = [point.row(index) for point in structure.rotor_points]
    columns.append(np.array([-dof.inertia if dof.translational else 0.0 for dof in structure.dofs]))
    for switch in RESTING_SWITCHES:
        element = _switched_element(structure, switch)
        columns.append(element.difference_row(index) if element and switch in engaged
                       else np.zeros(len(structure.dofs)))
    return np.column_stack(columns)


def _switched_element(structure: Structure, switch: str) -> Element | None:
    """The element behind ``switch``; None in a structure without it (a test's one spring)."""
    return next((e for e in structure.elements if e.switch == switch), None)


def rest_force(structure: Structure, switch: str, state: FloatArray) -> float:
    """N, the rest force k d x of the element behind ``switch`` engaging in ``state`` ([x, x'] or x)."""
    element = _switched_element(structure, switch)
    if element is None:
        raise ValueError(f"no element switched by {switch!r}")
    row = element.difference_row(dof_index(structure.dofs))
    return element.stiffness * float(row @ state[:len(row)])


def continuous_system(structure: Structure, engaged: frozenset[str]) -> ContinuousSystem:
    unknown = engaged - set(structure.switches)
    if unknown:
        raise ValueError(f"unknown contact switch(es) {sorted(unknown)}")
    asm = assemble(structure.dofs, structure.elements, engaged)
    n = len(structure.dofs)
    inv_mass = np.diag(1.0 / np.diag(asm.mass))
    b_dof = input_matrix(structure, engaged)
    a = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-inv_mass @ asm.stiffness, -inv_mass @ asm.damping]])
    b, d = _input_columns(structure, asm, b_dof)
    index = dof_index(structure.dofs)
    c_rows = [probe.point.row(index) @ a[n:, :] for probe in structure.accelerations]
    for k, probe in enumerate(structure.forces, len(structure.accelerations)):
        element = structure.element(probe.element)
        row = element.difference_row(index)
        present = element.switch is None or element.switch in engaged
        gain = 1.0 if present else 0.0
        c_rows.append(-gain * np.concatenate([element.stiffness * row, element.damping * row]))
        if present and element.switch in RESTING_SWITCHES:  # its spring pulls back to its rest, not to 0
            d[k, REST_INPUTS.start + RESTING_SWITCHES.index(element.switch)] = 1.0
    return ContinuousSystem(structure, frozenset(engaged), asm, b_dof, a, b, np.array(c_rows), d)


def _input_columns(structure: Structure, asm: Assembly, b_dof: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(B (2n, r), D (p, r)) of generalised input forces ``b_dof`` (n, r): accelerations feel
    them at once, element forces do not."""
    n = len(structure.dofs)
    index = dof_index(structure.dofs)
    b = np.vstack([np.zeros_like(b_dof), np.diag(1.0 / np.diag(asm.mass)) @ b_dof])
    d_rows = [probe.point.row(index) @ b[n:, :] for probe in structure.accelerations]
    d_rows += [np.zeros(b.shape[1]) for _ in structure.forces]
    return b, np.array(d_rows).reshape(len(d_rows), b.shape[1])


def point_force_inputs(system: ContinuousSystem, points: Sequence[Point]) -> tuple[FloatArray, FloatArray]:
    """(B columns (2n, r), D columns (p, r)) of vertical forces (N, up) applied at ``points``.

    Extra inputs of ``system`` for forces the model does not know (an observer's
    disturbances, a synthetic pulse): a force f at a point does the virtual work f δp, so
    its generalised force is the point's row over the DOFs.
    """
    structure = system.structure
    index = dof_index(structure.dofs)
    b_dof = (np.column_stack([point.row(index) for point in points]) if points
             else np.zeros((len(structure.dofs), 0)))
    return _input_columns(structure, system.assembly, b_dof)
