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

"""The model's parameters (MODEL.md sections 1-4) as frozen dataclasses, loaded from YAML.

SI units throughout: kg, m, s, N, rad; the unit of each key is in its comment and in the
YAML files under ``config/``.  Values are validated on load; see ``schema.build``.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from hvtir_vibration.errors import ConfigError
from hvtir_vibration.model.schema import build, non_negative, positive
from hvtir_vibration.yamlfile import load_yaml

#: Rotor names, in the order of the paper's F1..F4 (rotors at body points A, B, C, D).
ROTORS: tuple[str, ...] = ("a", "b", "c", "d")
#: Gripper names (body points E and F).
GRIPPERS: tuple[str, ...] = ("e", "f")


@dataclass(frozen=True)
class LumpedPart:
    """A lumped mass hanging off the next part inwards through a spring-damper."""

    mass: float = field(metadata=positive())  # kg
    stiffness: float = field(metadata=positive())  # N/m
    damping: float = field(metadata=non_negative())  # N*s/m


@dataclass(frozen=True)
class BodyConfig:
    mass: float = field(metadata=positive())  # kg, m_B
    width: float = field(metadata=positive())  # m, w in J = m_B (w^2 + h^2) / 12
    height: float = field(metadata=positive())  # m, h in J
    arm_length: float = field(metadata=positive())  # m, l: attachment radius r = l * sqrt(2) / 2

    @property
    def tilt_inertia(self) -> float:
        """kg*m^2, about X and about Y alike (a cuboid)."""
        return self.mass * (self.width**2 + self.height**2) / 12.0

    @property
    def attachment_radius(self) -> float:
        """m, r = (sqrt 2 / 2) l, the lever of points A..D about the body centre."""
        return math.sqrt(2.0) / 2.0 * self.arm_length


@dataclass(frozen=True)
class RobotConfig:
    rotor_component: LumpedPart  # blades + motor on its arm (m_r1, K_r1, C_r1)
    rotor_arm: LumpedPart  # arm on the body (m_r2, K_r2, C_r2)
    body: BodyConfig
    gripper: LumpedPart  # gripper on its arm (m_g1, K_g1, C_g1)
    gripper_arm: LumpedPart  # gripper arm on the body (m_g2, K_g2, C_g2)
    hang_depth: float = field(metadata=positive())  # m, CoG below the line (roll restoring)

    @property
    def total_mass(self) -> float:
        """kg, the whole robot."""
        per_rotor = self.rotor_component.mass + self.rotor_arm.mass
        per_gripper = self.gripper.mass + self.gripper_arm.mass
        return len(ROTORS) * per_rotor + self.body.mass + len(GRIPPERS) * per_gripper


@dataclass(frozen=True)
class ContactConfig:
    stiffness: float = field(metadata=positive())  # N/m, K_c (the paper's K_B, assumed)
    damping: float = field(metadata=non_negative())  # N*s/m, C_c (the paper's C_B, assumed)


MAX_SEGMENTS = 1000


@dataclass(frozen=True)
class LineConfig:
    span: float = field(metadata=positive())  # m, tower to tower
    # equal unit segments; at most MAX_SEGMENTS: 100 000 asked for 75 GB, and more digits than a float
    # holds raised OverflowError (the field config's 100 already take 244 observer states)
    segments: int = field(metadata={"minimum": 2, "maximum": MAX_SEGMENTS})
    mass_per_length: float = field(metadata=positive())  # kg/m, mu
    segment_stiffness: float = field(metadata=positive())  # N/m per segment at reference_length
    segment_damping: float = field(metadata=non_negative())  # N*s/m per segment at reference_length
    reference_length: float = field(metadata=positive())  # m, L_ref of the two values above
    contact_positions: tuple[float, ...] = field(metadata={"length": 2})  # m, arc s_e, s_f

    @property
    def segment_length(self) -> float:
        return self.span / self.segments

    @property
    def stiffness_scale(self) -> float:
        """L_ref / L_s: a taut string segment is stiffer the shorter it is."""
        return self.reference_length / self.segment_length


#: A commanded speed past this many times the hover speed (9 times its lift) is refused: a model
#: stepped with one command of 1e200 rad/s stayed NaN until a restart, publishing NaN meanwhile.
MAX_SPEED_PER_HOVER = 3.0


@dataclass(frozen=True)
class RotorConfig:
    diameter: float = field(metadata=positive())  # m, D_p
    lift_coefficient: float = field(metadata=positive())  # 1, C_F (assumed 0.1)
    air_temperature: float  # degC, T_t, above -273
    air_pressure: float = field(metadata=positive())  # Pa, P_a
    standard_density: float = field(metadata=positive())  # kg/m^3, rho_0
    hover_lift: float = field(metadata=positive())  # N per rotor at hover (sets hover speed)
    unbalance_amplitude: float = field(metadata=non_negative())  # N at hover speed, A
    unbalance_phases: tuple[float, ...] = field(metadata={"length": 4})  # rad, gamma_a..gamma_d

    def __post_init__(self) -> None:
        if not self.air_temperature > -273.0:  # eq. 4 divides by 273 + T_t
            raise ConfigError(f"rotors.air_temperature: must be above -273 degC, got {self.air_temperature!r}")

    @property
    def air_density(self) -> float:
        """kg/m^3, paper eq. 4."""
        return (
            self.standard_density
            * (273.0 / (273.0 + self.air_temperature))
            * (self.air_pressure / 101325.0)
        )

    @property
    def lift_per_rev2(self) -> float:
        """N per (rev/s)^2: lift F = C_F rho n^2 D_p^4 (eq. 3 with its square restored)."""
        return self.lift_coefficient * self.air_density * self.diameter**4

    @property
    def hover_speed(self) -> float:
        """rad/s at which one rotor lifts ``hover_lift``."""
        return 2.0 * math.pi * math.sqrt(self.hover_lift / self.lift_per_rev2)

    @property
    def max_speed(self) -> float:
        """rad/s past which a command is no rotor's: MAX_SPEED_PER_HOVER times the hover speed."""
        return MAX_SPEED_PER_HOVER * self.hover_speed


@dataclass(frozen=True)
class ModelConfig:
    gravity: float = field(metadata=positive())  # m/s^2
    robot: RobotConfig
    contact: ContactConfig
    line: LineConfig
    rotors: RotorConfig

    def __post_init__(self) -> None:
        for name, s in zip(GRIPPERS, self.line.contact_positions):
            if not 0.0 < s < self.line.span:
                raise ConfigError(
                    f"line.contact_positions: gripper {name} at {s} m lies outside the span "
                    f"(0, {self.line.span}) m"
                )
        s_e, s_f = self.line.contact_positions
        if not s_e < s_f:
            raise ConfigError("line.contact_positions: gripper e must come before gripper f")


def config_from_dict(data: object) -> ModelConfig:
    return build(ModelConfig, data)


def load_config(path: str | Path) -> ModelConfig:
    """Read and validate a model config YAML; every problem is a ConfigError naming the key."""
    return load_yaml(path, "model config", config_from_dict)


def _plain(value: object) -> object:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    return value


def config_to_yaml(config: ModelConfig, comment: str = "") -> str:
    """``config`` as a model YAML that :func:`load_config` reads back to an equal config; ``comment`` heads it."""
    header = "".join(f"# {line}\n" if line else "#\n" for line in comment.splitlines())
    return header + yaml.safe_dump(_plain(dataclasses.asdict(config)), sort_keys=False)
