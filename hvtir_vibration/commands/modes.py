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

"""``modes``: natural frequencies, and the static line deflection and contact forces."""
from __future__ import annotations

import argparse
import json
from dataclasses import asdict
from pathlib import Path

from hvtir_vibration.paths import shipped_config

DEFAULT_CONFIG = "hvtir_lab.yaml"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", type=Path, default=shipped_config(DEFAULT_CONFIG),
                        help="model config YAML (default: the shipped %(default)s)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from hvtir_vibration.model import load_config
    from hvtir_vibration.model.analysis import natural_modes, static_state
    from hvtir_vibration.model.statespace import continuous_system
    from hvtir_vibration.model.structure import build_structure

    config = load_config(args.config)
    structure = build_structure(config)
    system = continuous_system(structure, frozenset(structure.switches))
    modes = natural_modes(system)
    hover = static_state(config, system, np.full(4, config.rotors.hover_speed))
    stopped = static_state(config, system, np.zeros(4))
    if args.json:
        print(json.dumps({
            "config": str(args.config),
            "modes": [asdict(m) for m in modes],
            "static": {"hover": asdict(hover), "rotors_off": asdict(stopped)},
        }, indent=2))
        return 0
    print(f"{args.config}: {len(structure.dofs)} DOFs, both contacts engaged")
    print(f"{'mode':>4} {'f (Hz)':>12} {'zeta':>9}")
    for i, mode in enumerate(modes, 1):
        print(f"{i:>4} {mode.frequency_hz:>12.3f} {mode.damping_ratio:>9.5f}")
    for label, state in (("hover", hover), ("rotors off", stopped)):
        speeds = ", ".join(f"{s:.1f}" for s in state.speeds_rads)
        print(f"\nstatic, {label} (rotor speeds {speeds} rad/s):")
        for gripper in state.contact_force_n:
            print(f"  gripper {gripper}: line deflection {state.line_deflection_m[gripper] * 1e3:+.4f} mm, "
                  f"contact force {state.contact_force_n[gripper]:+.2f} N")
        total = sum(state.contact_force_n.values())
        print(f"  total contact force {total:+.2f} N, lowest line node {state.lowest_line_node_m * 1e3:+.4f} mm")
    return 0
