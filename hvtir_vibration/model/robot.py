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

"""The robot: four rotor chains and two gripper chains hanging off a body with two tilts.

Body attachment points move with the body, z_P = q + a_P theta_x + b_P theta_y
(MODEL.md section 2); each chain is part -> part -> body point through spring-dampers.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from hvtir_vibration.model.config import GRIPPERS, ROTORS, LumpedPart, RobotConfig
from hvtir_vibration.model.elements import GROUND, Dof, Element, Point

BODY = "body"
TILT_X = "body_tilt_x"
TILT_Y = "body_tilt_y"

#: (a_P, b_P) in units of the attachment radius r, for each body point.
BODY_POINT_LEVERS: dict[str, tuple[float, float]] = {
    "a": (-1.0, 0.0),
    "c": (1.0, 0.0),
    "b": (0.0, -1.0),
    "d": (0.0, 1.0),
    "e": (-0.5, -0.5),
    "f": (0.5, 0.5),
}


def rotor_dof(rotor: str) -> str:
    return f"rotor_{rotor}"


def rotor_arm_dof(rotor: str) -> str:
    return f"rotor_arm_{rotor}"


def gripper_dof(gripper: str) -> str:
    return f"gripper_{gripper}"


def gripper_arm_dof(gripper: str) -> str:
    return f"gripper_arm_{gripper}"


@dataclass(frozen=True)
class Robot:
    config: RobotConfig

    def body_point(self, name: str) -> Point:
        a, b = BODY_POINT_LEVERS[name]
        r = self.config.body.attachment_radius
        return Point.combine({BODY: 1.0, TILT_X: a * r, TILT_Y: b * r})

    @property
    def dofs(self) -> tuple[Dof, ...]:
        cfg = self.config
        body = cfg.body
        dofs = [Dof(rotor_dof(i), cfg.rotor_component.mass) for i in ROTORS]
        dofs += [Dof(rotor_arm_dof(i), cfg.rotor_arm.mass) for i in ROTORS]
        dofs += [
            Dof(BODY, body.mass),
            Dof(TILT_X, body.tilt_inertia, translational=False),
            Dof(TILT_Y, body.tilt_inertia, translational=False),
        ]
        dofs += [Dof(gripper_arm_dof(j), cfg.gripper_arm.mass) for j in GRIPPERS]
        dofs += [Dof(gripper_dof(j), cfg.gripper.mass) for j in GRIPPERS]
        return tuple(dofs)

    @property
    def elements(self) -> tuple[Element, ...]:
        cfg = self.config
        elements: list[Element] = []
        for i in ROTORS:
            elements += _chain(
                f"rotor_{i}", rotor_dof(i), rotor_arm_dof(i), self.body_point(i),
                cfg.rotor_component, cfg.rotor_arm,
            )
        for j in GRIPPERS:
            elements += _chain(
                f"gripper_{j}", gripper_dof(j), gripper_arm_dof(j), self.body_point(j),
                cfg.gripper, cfg.gripper_arm,
            )
        return tuple(elements)

    def gravity_restoring(self, gravity: float) -> tuple[Element, ...]:
        """Pendulum stiffness m g d of the hanging robot about the two horizontal tilt axes.

        Roll about the E-F axis, phi = (theta_x - theta_y) / sqrt 2: both grippers lie on
        the line, so no spring of the paper restrains it; gravity does, like a pendulum of
        depth ``hang_depth`` (MODEL.md section 3).  Pitch, (theta_x + theta_y) / sqrt 2,
        gets the same gravity term: beside the contact springs it is negligible (about
        1e-4 of their stiffness), but with one gripper open it is all that keeps the
        hanging robot from pitching freely (a singular K otherwise).
        """
        k = self.config.total_mass * gravity * self.config.hang_depth
        half = 1.0 / math.sqrt(2.0)
        roll = Point.combine({TILT_X: half, TILT_Y: -half})
        pitch = Point.combine({TILT_X: half, TILT_Y: half})
        return (
            Element("roll_restoring", roll, GROUND, k, 0.0),
            Element("pitch_restoring", pitch, GROUND, k, 0.0),
        )


def _chain(
    name: str, outer: str, inner: str, anchor: Point, outer_part: LumpedPart, inner_part: LumpedPart
) -> list[Element]:
    """outer part -> inner part -> body anchor, each link with its part's spring-damper."""
    return [
        Element(f"{name}_component", Point.of(outer), Point.of(inner),
                outer_part.stiffness, outer_part.damping),
        Element(f"{name}_arm", Point.of(inner), anchor, inner_part.stiffness, inner_part.damping),
    ]
