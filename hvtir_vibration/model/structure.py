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

"""The whole HVTIR-line system as a declarative list: DOFs, elements, inputs, outputs.

This is the one place where robot, line and contacts meet; everything downstream
(state space, discretisation, streaming) works on any ``Structure``.
"""
from __future__ import annotations

from dataclasses import dataclass

from hvtir_vibration.model.config import GRIPPERS, ROTORS, ModelConfig
from hvtir_vibration.model.elements import Dof, Element, Point
from hvtir_vibration.model.line import LumpedLine
from hvtir_vibration.model.robot import BODY, Robot, gripper_dof, rotor_dof


@dataclass(frozen=True)
class AccelerationProbe:
    """Vertical acceleration (m/s^2) of a point; also a virtual IMU site."""

    name: str
    point: Point


@dataclass(frozen=True)
class ForceProbe:
    """Force (N) that element ``element`` exerts on its first point (0 while it is absent)."""

    name: str
    element: str


@dataclass(frozen=True)
class Structure:
    dofs: tuple[Dof, ...]
    elements: tuple[Element, ...]
    rotor_points: tuple[Point, ...]  # where rotor i's lift + unbalance acts, in ROTORS order
    accelerations: tuple[AccelerationProbe, ...]
    forces: tuple[ForceProbe, ...]

    @property
    def switches(self) -> tuple[str, ...]:
        return tuple(sorted({e.switch for e in self.elements if e.switch is not None}))

    @property
    def output_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.accelerations) + tuple(p.name for p in self.forces)

    def element(self, name: str) -> Element:
        for element in self.elements:
            if element.name == name:
                return element
        raise KeyError(name)


#: The model's virtual IMU sites, in the order of ``Structure.accelerations``: each gripper,
#: the line at each contact, the body.
IMU_POINTS: tuple[str, ...] = (*(f"gripper_{j}" for j in GRIPPERS), *(f"line_{j}" for j in GRIPPERS), "body")


def contact_switch(gripper: str) -> str:
    return f"contact_{gripper}"


def build_structure(config: ModelConfig) -> Structure:
    robot = Robot(config.robot)
    line = LumpedLine(config.line)
    line_points = dict(zip(GRIPPERS, (line.point_at(s) for s in config.line.contact_positions)))
    contacts = tuple(
        Element(
            contact_switch(j), Point.of(gripper_dof(j)), line_points[j],
            config.contact.stiffness, config.contact.damping, switch=contact_switch(j),
        )
        for j in GRIPPERS
    )
    sites = {
        **{f"gripper_{j}": Point.of(gripper_dof(j)) for j in GRIPPERS},
        **{f"line_{j}": line_points[j] for j in GRIPPERS},
        "body": Point.of(BODY),
    }
    return Structure(
        dofs=robot.dofs + line.dofs,
        elements=robot.elements + robot.gravity_restoring(config.gravity) + line.elements + contacts,
        rotor_points=tuple(Point.of(rotor_dof(i)) for i in ROTORS),
        accelerations=tuple(AccelerationProbe(name, sites[name]) for name in IMU_POINTS),
        # The contact element's first point is the gripper, so its force is the line
        # pushing the gripper up: positive while the line carries the robot.
        forces=tuple(ForceProbe(contact_switch(j), contact_switch(j)) for j in GRIPPERS),
    )
