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

"""Fleet replay: many bags through ``replay.run.replay``, each once per content key.

Each bag becomes a :class:`ReplayTask` (its path, key, config and settings: no open file, nothing
that will not pickle) run by :func:`replay_bag` where the runner puts it, in this process or on a
Dask worker.  Bags whose record the cache holds for the same key are not run again.
"""
from __future__ import annotations

import dataclasses
import sys
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from hvtir_vibration.fleet.cache import ResultCache
from hvtir_vibration.fleet.keys import content_key
from hvtir_vibration.fleet.record import BagRecord
from hvtir_vibration.fleet.runner import Outcome, one_line, run_tasks
from hvtir_vibration.model import ModelConfig
from hvtir_vibration.replay.settings import ReplaySettings

if TYPE_CHECKING:
    from distributed import Client

#: Called with (record, what happened: "ok", "failed" or "cached", seconds of replay).
OnRecord = Callable[[BagRecord, str, float], None]


@dataclass(frozen=True)
class ReplayTask:
    """One bag's replay, as it travels to a worker."""

    bag: Path
    key: str
    config: ModelConfig
    settings: ReplaySettings


def replay_bag(task: ReplayTask) -> BagRecord:
    """Replay one bag (on a worker): its record; a bad bag raises its HvtirError, which the runner words."""
    from hvtir_vibration.replay.run import replay

    return BagRecord.from_replay(replay(task.bag, task.config, task.settings), task.key)


def fleet_settings(settings: ReplaySettings) -> ReplaySettings:
    """``settings`` as a fleet replays them: without the contact force observer, whose estimate no
    record keeps (it is half of a bag's replay time)."""
    return dataclasses.replace(settings, observer=False)


def replay_fleet(bags: Sequence[Path], config: ModelConfig, settings: ReplaySettings, cache: ResultCache,
                 client: Client | None = None, on_record: OnRecord | None = None) -> list[BagRecord]:
    """Every bag's record, in the order of ``bags``: from ``cache`` when it holds the bag's key, else
    replayed on ``client`` (None: here) and stored there.  ``on_record`` hears of each bag as it is done."""
    settings = fleet_settings(settings)
    report = on_record or (lambda record, what, seconds: None)
    records: list[BagRecord | None] = [None] * len(bags)
    tasks: list[ReplayTask] = []
    slots: list[int] = []  # where each task's record goes in ``records``

    def to_replay() -> Iterator[ReplayTask]:
        """The bags the cache does not hold, each keyed just before it is handed over: hashing a bag's
        bytes (~10 ms for a minute of 1 kHz data) overlaps the replay of those before it."""
        for slot, bag in enumerate(bags):
            try:
                key = content_key(bag, config, settings)
            except OSError as exc:  # unreadable (permissions, a file vanishing): this bag fails, the others go on
                failed = BagRecord(str(bag), "", f"cannot read {bag}: {one_line(exc)}")
                records[slot] = failed
                report(failed, "failed", 0.0)
                continue
            cached = records[slot] = cache.load(key, str(bag))
            if cached is not None:
                report(cached, "cached", 0.0)
                continue
            slots.append(slot)
            tasks.append(ReplayTask(bag, key, config, settings))
            yield tasks[-1]

    def done(outcome: Outcome[BagRecord]) -> None:
        task = tasks[outcome.index]
        record = outcome.value or BagRecord(str(task.bag), task.key, outcome.reason)
        if outcome.ok:
            try:
                cache.store(record)
            except OSError as exc:  # the run goes on; only a later run's reuse of this bag is lost
                print(f"warning: {task.bag}: its result is not cached: {exc.strerror or exc}", file=sys.stderr)
        records[slots[outcome.index]] = record
        report(record, record.status, outcome.seconds)

    run_tasks(replay_bag, to_replay(), client, done)
    return records  # type: ignore[return-value]  # every slot is filled now
