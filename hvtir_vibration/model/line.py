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

"""The transmission line: a chain of lumped nodes joined by unit-segment spring-dampers.

The span is cut into ``segments`` equal pieces; the interior nodes each carry one vertical
DOF and the mass mu * L_s, the tower ends are fixed.  Another line model (a tensioned
string with sag, a beam) only has to offer the same three things: ``dofs``, ``elements``
and ``point_at(s)``.
"""
from __future__ import annotations

from dataclasses import dataclass

from hvtir_vibration.model.config import LineConfig
from hvtir_vibration.model.elements import GROUND, Dof, Element, Point


def node_name(index: int) -> str:
    return f"line_node_{index}"


@dataclass(frozen=True)
class LumpedLine:
    config: LineConfig

    @property
    def node_count(self) -> int:
        """Interior (moving) nodes; towers are nodes 0 and ``segments``."""
        return self.config.segments - 1

    @property
    def dofs(self) -> tuple[Dof, ...]:
        node_mass = self.config.mass_per_length * self.config.segment_length
        return tuple(Dof(node_name(i), node_mass) for i in range(1, self.config.segments))

    def node(self, index: int) -> Point:
        """Node ``index`` along the span, towers (0 and ``segments``) being ground."""
        if index in (0, self.config.segments):
            return GROUND
        return Point.of(node_name(index))

    @property
    def elements(self) -> tuple[Element, ...]:
        scale = self.config.stiffness_scale
        k = self.config.segment_stiffness * scale
        c = self.config.segment_damping * scale
        return tuple(
            Element(f"line_segment_{i}", self.node(i), self.node(i + 1), k, c)
            for i in range(self.config.segments)
        )

    def point_at(self, s: float) -> Point:
        """The line at arc position ``s`` (m), linear between the two nodes around it."""
        if not 0.0 <= s <= self.config.span:
            raise ValueError(f"arc position {s} m lies outside the span")
        position = s / self.config.segment_length
        left = min(int(position), self.config.segments - 1)
        alpha = position - left
        weights: dict[str, float] = {}
        for index, weight in ((left, 1.0 - alpha), (left + 1, alpha)):
            for name, coefficient in self.node(index).terms:
                weights[name] = weights.get(name, 0.0) + weight * coefficient
        return Point.combine(weights)
