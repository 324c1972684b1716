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

"""``identify BAG [BAG ...] --fit KEY[,KEY...]``: fit model parameters to landing bags.

With ``--workers N`` or ``--scheduler ADDR`` (the ``fleet`` extra) every model run of the
fit (start points, Jacobian columns, held-out fits, one per bag) is a Dask task.

Writes identify_report.txt, identify.json, fitted_model.yaml (unless validation says the
fit is worse than the nominal model) and, with the ``plot`` extra, figures into ``--out``.
The fitted YAML is a model config like the shipped ones: ``replay --config``,
``model_node``'s and ``observer_node``'s ``model_config`` take it.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hvtir_vibration.commands.replay_fleet import add_engine_arguments, positive_int
from hvtir_vibration.commands.replay_options import add_settings_arguments, replay_settings

#: exit status when validation refused the fit (the report says why)
REFUSED = 3

#: what identify writes (``identify.report``, ``identify.plots``)
EARLIER_OUTPUTS = ("identify_report.txt", "identify.json", "fitted_model.yaml", "fit_*.png", "residual_spectra.png")

NUISANCE_CHOICES = {"none": (), "bias": ("bias",), "gain": ("gain",), "gain,bias": ("gain", "bias")}


def _keys(text: str) -> list[str]:
    keys = [k.strip() for k in text.split(",") if k.strip()]
    if not keys:
        raise argparse.ArgumentTypeError("name at least one model key, e.g. contact.stiffness")
    return keys


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bags", type=Path, nargs="+",
                        help="landing bags (rosbag2 directories or files), folders of bags or quoted globs")
    parser.add_argument("--fit", type=_keys, required=True, metavar="KEY[,KEY...]",
                        help="model config keys to fit as scale factors, e.g. rotors.unbalance_amplitude,"
                             "contact.stiffness,contact.damping,robot.gripper_arm.damping,line.segment_stiffness,"
                             "line.segment_damping,robot.hang_depth")
    parser.add_argument("--nuisance", choices=list(NUISANCE_CHOICES), default="bias",
                        help="per sensor and bag, solved alongside: its bias, its gain, both or none "
                             "(default %(default)s; a free gain hides an overall amplitude such as the unbalance)")
    parser.add_argument("--out", type=Path, default=Path("identify_out"), metavar="DIR",
                        help="output directory (default: %(default)s)")
    parser.add_argument("--overwrite", action="store_true",
                        help="remove an earlier run's reports, fitted config and figures from --out, for this run's")
    parser.add_argument("--max-iterations", type=positive_int, default=30, metavar="N",
                        help="most residual evaluations of the optimiser (default %(default)s)")
    parser.add_argument("--no-plots", action="store_true", help="do not draw figures")
    add_settings_arguments(parser)
    add_engine_arguments(parser)


def run(args: argparse.Namespace) -> int:
    import dataclasses

    from hvtir_vibration.fleet.discovery import find_bags
    from hvtir_vibration.fleet.runner import dask_client
    from hvtir_vibration.identify.engine import ClusterMapper
    from hvtir_vibration.identify.fit import sequential
    from hvtir_vibration.identify.report import text_report, write_reports
    from hvtir_vibration.identify.run import identify
    from hvtir_vibration.model import load_config

    from hvtir_vibration.paths import earlier_outputs, output_folder, remove_outputs

    earlier = earlier_outputs(output_folder(args.out), EARLIER_OUTPUTS, overwrite=args.overwrite)  # before the fit
    base = load_config(args.config)
    settings = dataclasses.replace(replay_settings(args), observer=False)
    bags = [bag for target in args.bags for bag in find_bags(target).bags]
    with dask_client(args.workers, args.scheduler) as client:
        mapper = sequential if client is None else ClusterMapper(client)
        result = identify(bags, base, settings, args.fit, NUISANCE_CHOICES[args.nuisance], mapper,
                          max_iterations=args.max_iterations)
    text = text_report(result, args.config)
    print(text)
    written = write_reports(result, args.out, text, args.config)  # all or none: a failure keeps the earlier run
    remove_outputs([path for path in earlier if path not in written and (path.exists() or path.is_symlink())])
    if not args.no_plots:
        from hvtir_vibration.identify.plots import write_plots
        from hvtir_vibration.replay.plots import plots_available

        if plots_available():
            written += write_plots(result, args.out)
        else:
            print('plots skipped: matplotlib is not installed (pip install "hvtir_vibration[plot]")')
    print("wrote " + ", ".join(str(p) for p in written))
    if not result.accepted:
        print(f"error: {result.verdict}", file=sys.stderr)
        return REFUSED
    return 0
