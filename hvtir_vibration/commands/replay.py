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

"""``replay BAG``: the model on a landing bag's rotor commands, compared with its IMUs.

Writes report.txt, metrics.json, metrics.csv, a result bag (mcap) and, with the ``plot``
extra, PNG figures into ``--out``.  A folder of bags or a glob is a fleet run instead
(``replay_fleet``: a report across the bags, in this process or on Dask).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from hvtir_vibration.commands import replay_fleet
from hvtir_vibration.commands.replay_options import add_settings_arguments, replay_settings

if TYPE_CHECKING:
    from hvtir_vibration.replay.run import ReplayResult
    from hvtir_vibration.replay.settings import ReplaySettings

RESULT_BAG = "result_bag"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", type=Path,
                        help="rosbag2 bag: a directory, or a .mcap or .db3 file; or a folder of bags or a quoted glob "
                             "(a fleet run)")
    parser.add_argument("--out", type=Path, default=None, metavar="DIR",
                        help="output directory (default: ./replay_<bag name>)")
    parser.add_argument("--overwrite", action="store_true",
                        help="remove an earlier run's result bag and figures from --out, for this run's")
    parser.add_argument("--no-observer", action="store_true",
                        help="leave out the contact force observer's estimate (report, result bag, figure)")
    parser.add_argument("--no-plots", action="store_true", help="do not draw figures")
    parser.add_argument("--no-bag", action="store_true", help="do not write the result bag")
    add_settings_arguments(parser)
    replay_fleet.add_engine_arguments(parser)


#: what a replay writes that a later run may not write again (``--no-bag``, ``--no-plots``,
#: ``--no-observer``, other sensors): the result bag and the figures (``replay.plots``)
EARLIER_OUTPUTS = (RESULT_BAG, "timeseries_*.png", "qq_*.png", "boxplots.png", "contact_force.png")


def _settings(args: argparse.Namespace) -> ReplaySettings:
    import dataclasses

    settings = replay_settings(args)
    return dataclasses.replace(settings, observer=False) if args.no_observer else settings


def _write_result_bag_aside(out_dir: Path, result: ReplayResult) -> Path:
    """The result bag, written in a folder of its own in ``out_dir`` to be moved in place once
    whole: a disk that filled up left a cut bag where the earlier run's had been, and a traceback."""
    import shutil

    from hvtir_vibration.errors import HvtirError
    from hvtir_vibration.paths import remove_outputs
    from hvtir_vibration.replay.errors import ReplayError
    from hvtir_vibration.replay.resultbag import write_result_bag

    aside = out_dir / f".{RESULT_BAG}.partial"
    remove_outputs([aside] if aside.exists() else [])  # what a run cut short left
    try:
        aside.mkdir()
        write_result_bag(aside / RESULT_BAG, result)
    except (OSError, HvtirError) as exc:  # a full disk at the bag's opening is a BagError
        shutil.rmtree(aside, ignore_errors=True)
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
        raise ReplayError(f"cannot write the result bag in {out_dir}: {why} (an earlier run's outputs there are "
                          "kept)") from None
    return aside / RESULT_BAG


def run(args: argparse.Namespace) -> int:
    from hvtir_vibration.errors import HvtirError
    from hvtir_vibration.fleet.discovery import find_bags
    from hvtir_vibration.model import load_config
    from hvtir_vibration.replay.progress import progress_for
    from hvtir_vibration.replay.report import text_report, write_reports
    from hvtir_vibration.replay.run import replay

    config = load_config(args.config)
    settings = _settings(args)
    found = find_bags(args.bag)
    if found.fleet or args.workers or args.scheduler:
        return replay_fleet.run(args, found.bags, config, settings)
    from hvtir_vibration.paths import earlier_outputs, output_folder, remove_outputs

    out_dir = output_folder(args.out or Path(f"replay_{args.bag.resolve().name}"))  # before the replay
    result_bag = out_dir / RESULT_BAG
    earlier = earlier_outputs(out_dir, EARLIER_OUTPUTS, overwrite=args.overwrite)
    result = replay(args.bag, config, settings, progress_for())
    text = text_report(result, args.config)
    print(text)
    whole_bag = None if args.no_bag else _write_result_bag_aside(out_dir, result)
    try:  # all three or none, before anything of the earlier run goes: a run that fails keeps it whole
        written = write_reports(result, out_dir, text)
    except HvtirError:
        if whole_bag is not None:
            remove_outputs([whole_bag.parent])
        raise
    remove_outputs(earlier)
    if whole_bag is not None:
        whole_bag.rename(result_bag)
        whole_bag.parent.rmdir()
        written.append(result_bag)
    if not args.no_plots:
        from hvtir_vibration.replay.plots import plots_available, write_plots

        if plots_available():
            written += write_plots(result, out_dir)
        else:
            print('plots skipped: matplotlib is not installed (pip install "hvtir_vibration[plot]")')
    print("wrote " + ", ".join(str(p) for p in written))
    for failure in result.failures:
        print(f"error: {failure.reason}", file=sys.stderr)
    return 2 if result.failures else 0
