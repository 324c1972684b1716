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

"""Points, spring-damper elements and the assembly of M, C, K from a list of them.

A *point* is a linear combination of degrees of freedom (a body attachment point is
``q + a*theta_x + b*theta_y``; a line point interpolates its two nodes; ground is the
empty combination).  An *element* is a linear spring and a viscous damper in parallel
between two points; with d the row of (p - p') over the DOFs it adds k d^T d to K and
c d^T d to C (MODEL.md section 3).  Nothing here knows about robots or lines.
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from hvtir_vibration.arrays import FloatArray


@dataclass(frozen=True)
class Dof:
    """One generalised coordinate: a vertical displacement (m) or a small angle (rad)."""

    name: str
    inertia: float  # kg for a displacement, kg*m^2 for an angle
    translational: bool = True  # gravity acts on translational DOFs only


@dataclass(frozen=True)
class Point:
    """Sum of coefficient * DOF; displacement in m (or rad for an angular combination)."""

    terms: tuple[tuple[str, float], ...] = ()

    @classmethod
    def of(cls, dof: str) -> Point:
        return cls(((dof, 1.0),))

    @classmethod
    def combine(cls, weighted: Mapping[str, float]) -> Point:
        return cls(tuple((name, float(w)) for name, w in weighted.items() if w != 0.0))

    def row(self, index: Mapping[str, int]) -> FloatArray:
        """The point as a row vector over the DOFs of ``index``."""
        row = np.zeros(len(index))
        for name, weight in self.terms:
            row[index[name]] += weight
        return row


GROUND = Point()


@dataclass(frozen=True)
class Element:
    """Spring k (N/m) and damper c (N*s/m) in parallel between ``p`` and ``p_prime``.

    ``switch`` names a run-time condition (a gripper contact) under which the element is
    present; ``None`` means always present.
    """

    name: str
    p: Point
    p_prime: Point
    stiffness: float
    damping: float
    switch: str | None = None

    def difference_row(self, index: Mapping[str, int]) -> FloatArray:
        return self.p.row(index) - self.p_prime.row(index)


@dataclass(frozen=True)
class Assembly:
    """Mass, damping and stiffness matrices over ``dofs`` (in that order)."""

    dofs: tuple[Dof, ...]
    mass: FloatArray = field(repr=False)
    damping: FloatArray = field(repr=False)
    stiffness: FloatArray = field(repr=False)


def dof_index(dofs: Sequence[Dof]) -> dict[str, int]:
    index = {dof.name: i for i, dof in enumerate(dofs)}
    if len(index) != len(dofs):
        raise ValueError("DOF names must be unique")
    return index


def assemble(dofs: Sequence[Dof], elements: Iterable[Element], active: frozenset[str]) -> Assembly:
    """M, C, K from ``elements`` whose switch is ``None`` or in ``active``."""
    index = dof_index(dofs)
    n = len(dofs)
    stiffness = np.zeros((n, n))
    damping = np.zeros((n, n))
    for element in elements:
        if element.switch is not None and element.switch not in active:
            continue
        d = element.difference_row(index)
        outer = np.outer(d, d)
        stiffness += element.stiffness * outer
        damping += element.damping * outer
    mass = np.diag([dof.inertia for dof in dofs])
    return Assembly(tuple(dofs), mass, damping, stiffness)
