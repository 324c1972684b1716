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

"""``make-sample-bag OUT``: the synthetic landing bag (see bags/README.md), bit for bit from a seed."""
from __future__ import annotations

import argparse
from pathlib import Path

from hvtir_vibration.paths import shipped_config


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("out", type=Path, help="bag directory to create (must not exist)")
    parser.add_argument("--config", type=Path, default=shipped_config("hvtir_lab.yaml"),
                        help="model config the 'true' robot is perturbed from (default: %(default)s)")
    # Defaults (None) are the recipe's own, so the shipped bag is what no options give.
    parser.add_argument("--seed", type=int, help="random seed (default: the recipe's)")
    parser.add_argument("--hover", type=float, metavar="S", help="extra hover before the landing, s")
    parser.add_argument("--hold", type=float, metavar="S", help="hover at the start of the landing profile, s")
    parser.add_argument("--ramp", type=float, metavar="S", help="lift ramp to zero, s")
    parser.add_argument("--stopped", type=float, metavar="S", help="rotors stopped at the end, s")


def run(args: argparse.Namespace) -> int:
    import hashlib

    from hvtir_vibration.replay.samplebag import SampleBagRecipe, write_sample_bag

    options = {"seed": args.seed, "extra_hover_s": args.hover, "landing_hold_s": args.hold,
               "landing_ramp_s": args.ramp, "landing_stopped_s": args.stopped}
    recipe = SampleBagRecipe(**{k: v for k, v in options.items() if v is not None})
    write_sample_bag(args.out, recipe, args.config)
    for path in sorted(args.out.iterdir()):
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
        print(f"{digest}  {path} ({path.stat().st_size} bytes)")
    return 0
