"""The HVTIR-line coupled vibration model (MODEL.md), assembled from declarative parts.

config (YAML) -> structure (DOFs, elements between points) -> state space per contact
state -> exact discretisation -> streaming ``VibrationModel``.
"""
from hvtir_vibration.model.config import GRIPPERS, ROTORS, ModelConfig, config_from_dict, load_config
from hvtir_vibration.model.scenario import LandingProfile
from hvtir_vibration.model.schedules import CommandTrack, HeldSpeeds, SpeedSchedule
from hvtir_vibration.model.simulator import ModelSamples, VibrationModel

__all__ = [
    "GRIPPERS",
    "ROTORS",
    "CommandTrack",
    "HeldSpeeds",
    "LandingProfile",
    "ModelConfig",
    "ModelSamples",
    "SpeedSchedule",
    "VibrationModel",
    "config_from_dict",
    "load_config",
]
