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

"""Fleet replay throughput: synthetic one-minute bags in one process against a 2-worker Dask LocalCluster.

Makes ``--bags`` synthetic landing bags (``replay.samplebag``, each its own seed, written to a
temporary folder and deleted after) and replays them all twice in the same run, as
``replay DIR`` does (keys, an empty results cache, records): once in this process, once on a
``LocalCluster`` of ``--workers`` single-threaded worker processes.  Prints side by side the
throughput of each, the speed-up (target >= 1.7x with 2 workers), the scheduler's cost per bag
as a share of that bag's replay time (target <= 2 %) and whether the records are identical.

The scheduler's cost is measured from the outside: every worker-second of the cluster run that
was not spent inside a replay (worker count x wall time - the replays' own wall times, taken on
the workers), per bag.  It holds everything the cluster adds, and some it does not (workers
idle at the end, while the client hashes the first bag): an upper bound.

    python benchmarks/bench_fleet.py [--bags 64] [--duration-s 60] [--workers 2]
"""
from __future__ import annotations

import argparse
import importlib
import os
import statistics
import tempfile
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

import hvtir_vibration.replay.run  # noqa: F401 - imported before any timing, as the warm workers have it
from hvtir_vibration.fleet.cache import ResultCache
from hvtir_vibration.fleet.record import BagRecord
from hvtir_vibration.fleet.replay import replay_fleet
from hvtir_vibration.fleet.runner import dask_client, run_tasks
from hvtir_vibration.model import load_config
from hvtir_vibration.paths import shipped_config
from hvtir_vibration.replay.samplebag import SampleBagRecipe, write_sample_bag
from hvtir_vibration.replay.settings import load_settings

if TYPE_CHECKING:
    from distributed import Client

LAB = shipped_config("hvtir_lab.yaml")
#: As this process started: Dask's nanny later sets it for its workers in os.environ too.
BLAS_THREADS = os.environ.get("OPENBLAS_NUM_THREADS", "unset (OpenBLAS takes every core)")


def make_bag(job: tuple[Path, int, float]) -> Path:
    """A synthetic landing of ``duration_s`` from ``seed``: the sample bag's profile stretched (60 s: 10 s of
    extra hover, 5 s hold, 30 s ramp, 15 s stopped, as bench_replay's bag)."""
    path, seed, duration_s = job
    recipe = SampleBagRecipe(seed=seed, extra_hover_s=duration_s / 6, landing_hold_s=duration_s / 12,
                             landing_ramp_s=duration_s / 2, landing_stopped_s=duration_s / 4)
    write_sample_bag(path, recipe, LAB)
    return path


@contextmanager
def cluster(workers: int, in_process: bool) -> Iterator[Client | None]:
    """The measured cluster: worker processes as ``replay --workers`` starts them, or (for the benchmark's
    test) worker threads in this process, whose figures say nothing of speed."""
    if not in_process:
        with dask_client(workers=workers) as client:
            yield client
        return
    import distributed

    with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as local, distributed.Client(local) as client:
        yield client


def timed_fleet(bags: Sequence[Path], out: Path, client: Client | None) -> tuple[float, list[float], list[BagRecord]]:
    """Wall time of a fleet replay into an empty cache, each bag's replay time where it ran, the records."""
    config, settings = load_config(LAB), load_settings(shipped_config("replay.yaml"))
    seconds: list[float] = []
    start = time.perf_counter()
    records = replay_fleet(bags, config, settings, ResultCache(out), client,
                           lambda record, what, spent: seconds.append(spent))
    wall = time.perf_counter() - start
    failed = [f"{r.bag}: {r.reason}" for r in records if r.reason]
    if failed:
        raise SystemExit("a bag failed: " + "; ".join(failed))
    return wall, seconds, records


def main(argv: Sequence[str] | None = None) -> dict[str, float | bool]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bags", type=int, default=64, help="synthetic bags (default: %(default)s)")
    parser.add_argument("--duration-s", type=float, default=60.0, help="length of each bag, s (default: %(default)s)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default: %(default)s)")
    parser.add_argument("--in-process", action="store_true",
                        help="worker threads in this process (the benchmark's test: no speed figure means anything)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench_fleet_") as tmp:
        folder = Path(tmp)
        jobs = [(folder / "bags" / f"synthetic_{k:03d}", 1000 + k, args.duration_s) for k in range(args.bags)]
        start = time.perf_counter()
        with cluster(args.workers, args.in_process) as client:  # its own cluster: the measured one starts cold
            made = run_tasks(make_bag, jobs, client)
        if not all(o.ok for o in made):
            raise SystemExit("making the bags failed: " + next(o.reason for o in made if not o.ok))
        bags = [o.value for o in made]
        size = sum(f.stat().st_size for f in (folder / "bags").rglob("*") if f.is_file()) / len(bags) / 2**20
        print(f"{len(bags)} synthetic bags of {args.duration_s:g} s (3 IMUs at 1 kHz, commands at 100 Hz, zstd mcap, "
              f"{size:.1f} MiB each), made in {time.perf_counter() - start:.1f} s")
        if args.in_process:
            print("in-process cluster: worker threads, not processes (a test of the benchmark, not a measurement)")
        else:
            print(f"OPENBLAS_NUM_THREADS: {BLAS_THREADS} in this process, 1 on Dask's worker processes (its default)")

        seq_wall, seq_seconds, seq_records = timed_fleet(bags, folder / "sequential", None)
        start = time.perf_counter()
        with cluster(args.workers, args.in_process) as client:
            client.run(importlib.import_module, "hvtir_vibration.replay.run")  # as the warm sequential process
            startup = time.perf_counter() - start
            par_wall, par_seconds, par_records = timed_fleet(bags, folder / "cluster", client)

    n = len(bags)
    speedup = seq_wall / par_wall
    overhead_s = (args.workers * par_wall - sum(par_seconds)) / n  # worker-seconds per bag not in a replay
    overhead = overhead_s / statistics.mean(par_seconds)
    identical = [r.to_dict() for r in seq_records] == [r.to_dict() for r in par_records]
    same = sum(a.to_dict() == b.to_dict() for a, b in zip(seq_records, par_records))
    cluster_label = f"LocalCluster {args.workers} workers"
    rows = [
        ("wall time, s", f"{seq_wall:.2f}", f"{par_wall:.2f}"),
        ("throughput, bags/s", f"{n / seq_wall:.3f}", f"{n / par_wall:.3f}"),
        ("replay per bag where it ran, median s", f"{statistics.median(seq_seconds):.3f}",
         f"{statistics.median(par_seconds):.3f}"),
        ("speed-up (target >= 1.7x)", "1.00x", f"{speedup:.2f}x"),
        ("cluster start + worker imports, s", "-", f"{startup:.2f}"),
        ("  speed-up counting the start", "-", f"{seq_wall / (par_wall + startup):.2f}x"),
        ("scheduler cost per bag, s", "-", f"{overhead_s:.4f}"),
        ("  % of that bag's replay (target <= 2 %)", "-", f"{100 * overhead:.2f} %"),
    ]
    print(f"{'':<42}{'single process':>16}{cluster_label:>26}")
    for label, seq, par in rows:
        print(f"{label:<42}{seq:>16}{par:>26}")
    print(f"records identical to the single-process run: {'yes' if identical else 'NO'} ({same} of {n} equal, "
          "every metric bit for bit)")
    return {"speedup": speedup, "overhead": overhead, "identical": identical}


if __name__ == "__main__":
    main()
