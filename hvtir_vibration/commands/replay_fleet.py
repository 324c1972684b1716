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

"""The fleet half of ``replay``: a folder of bags or a glob, in this process or on Dask.

Not a command of its own: ``replay`` hands over to :func:`run` when its argument names several
bags or ``--workers`` / ``--scheduler`` is given.  ``add_engine_arguments`` defines those two
options for any command that maps per-bag work over a cluster.

Writes into ``--out``: ``fleet_bags.csv`` (a row per bag), ``fleet.csv`` (a row per bag and
sensor), ``fleet_summary.csv`` (median and quartiles per sensor and metric),
``fleet_report.txt``, ``fleet_metrics.png`` (with the ``plot`` extra) and
``results/<key>.json``, each replayed bag's record, which a re-run with the same bags,
config, settings and package version reads instead of replaying.
"""
from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from hvtir_vibration.model import ModelConfig
    from hvtir_vibration.replay.settings import ReplaySettings

RESULTS = "results"


def positive_int(text: str) -> int:
    """An argparse type: a whole number >= 1 (workers, iterations)."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return value


def add_engine_arguments(parser: argparse.ArgumentParser) -> None:
    engine = parser.add_mutually_exclusive_group()
    engine.add_argument("--workers", type=positive_int, metavar="N",
                        help="run the bags on a local Dask cluster of N worker processes (the 'fleet' extra)")
    engine.add_argument("--scheduler", metavar="ADDR",
                        help="run the bags on the Dask cluster whose scheduler is at ADDR, e.g. tcp://host:8786")


def default_out(target: Path) -> Path:
    """``./replay_<folder>`` for a folder of bags, ``./replay_fleet`` for a glob."""
    return Path(f"replay_{target.resolve().name}") if target.is_dir() else Path("replay_fleet")


def run(args: argparse.Namespace, bags: tuple[Path, ...], config: ModelConfig, settings: ReplaySettings) -> int:
    from hvtir_vibration.fleet.cache import ResultCache
    from hvtir_vibration.fleet.errors import FleetError
    from hvtir_vibration.fleet.record import BagRecord
    from hvtir_vibration.fleet.replay import replay_fleet
    from hvtir_vibration.fleet.report import (
        aggregates, aggregates_csv, bag_csv, fleet_csv, text_report,
    )
    from hvtir_vibration.fleet.runner import dask_client
    from hvtir_vibration.paths import output_folder, remove_outputs, write_all_whole

    out_dir = output_folder(args.out or default_out(args.bag))  # before the run, not after it
    seen: Counter[str] = Counter()  # ok, failed, cached

    def progress(record: BagRecord, what: str, seconds: float) -> None:  # one line per bag, as it is done
        seen[what] += 1
        done = sum(seen.values())
        detail = f"{seconds:.2f} s" if what != "cached" else "already in the results cache"
        if record.reason:
            detail = record.reason
        print(f"[{done:>{len(str(len(bags)))}}/{len(bags)}] {what:<6} {record.bag}: {detail}", file=sys.stderr,
              flush=True)

    with dask_client(args.workers, args.scheduler) as client:
        records = replay_fleet(bags, config, settings, ResultCache(out_dir / RESULTS), client, progress)
    text = text_report(records, seen["cached"])
    print(text)
    files = {out_dir / "fleet_bags.csv": bag_csv(records), out_dir / "fleet.csv": fleet_csv(records),
             out_dir / "fleet_summary.csv": aggregates_csv(aggregates(records)),
             out_dir / "fleet_report.txt": text + "\n"}
    try:
        write_all_whole(files)  # all or none: an earlier run's stay whole on a full disk
    except OSError as exc:  # a full disk: the report above is printed, each bag's results are in the cache
        raise FleetError(f"cannot write the fleet report in {out_dir}: {exc.strerror or exc}") from None
    written = list(files)
    figure = out_dir / "fleet_metrics.png"
    if not args.no_plots:
        from hvtir_vibration.fleet.plots import write_fleet_plot
        from hvtir_vibration.replay.plots import plots_available

        if plots_available():
            written.append(write_fleet_plot(records, figure))
        else:
            print('plots skipped: matplotlib is not installed (pip install "hvtir_vibration[plot]")')
    if figure not in written and figure.exists():  # the folder is rerun for its cache: the reports are this run's
        remove_outputs([figure])
        print(f"removed {figure}: an earlier run's figure, not of these reports")
    print("wrote " + ", ".join(str(p) for p in written))
    failed = any(r.reason or any(s.reason for s in r.sensors) for r in records)
    return 2 if failed else 0
