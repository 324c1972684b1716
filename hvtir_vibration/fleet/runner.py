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

"""One picklable function mapped over many items: on Dask (``dask.distributed``), or in this process.

``run_tasks(fn, items, client)`` returns one :class:`Outcome` per item, in input order.  An
item whose call raises does not stop the others: the call runs inside :func:`attempt`, where
it ran (on the worker), which turns the exception into a one-line reason there, so that no
exception object (which may not pickle) has to travel back.  ``client`` None runs the items
one after another in this process: the same code path without Dask, for the robot install.

``dask_client`` gives the client: a ``LocalCluster`` of single-threaded worker processes
(the work is numpy under the GIL: threads would not run it in parallel) or a running
scheduler's address.  Dask is imported only there, so the rest works without the extra.
"""
from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Generic, TypeVar

from hvtir_vibration.errors import HvtirError
from hvtir_vibration.fleet.errors import FleetError

if TYPE_CHECKING:
    from types import ModuleType

    from distributed import Client

T = TypeVar("T")
R = TypeVar("R")

INSTALL = "pip install 'hvtir_vibration[fleet]'"


@dataclass(frozen=True)
class Outcome(Generic[R]):
    """What ``fn(items[index])`` gave: its value, or why it failed."""

    index: int  # position of the item in the input
    value: R | None  # None when it failed
    reason: str | None  # one line: why it failed; None when it did not
    seconds: float  # wall time of the call where it ran, s (0.0 when it never ran: a worker died)

    @property
    def ok(self) -> bool:
        return self.reason is None


def one_line(error: BaseException) -> str:
    """The reason a call failed, on one line: a :class:`HvtirError`'s message (bad input, worded for
    the user), or for anything else (a bug) its type and message."""
    text = " ".join(str(error).split())
    if isinstance(error, HvtirError):
        return text
    return f"{type(error).__name__}: {text}" if text else type(error).__name__


def attempt(fn: Callable[[T], R], item: T) -> tuple[R | None, str | None, float]:
    """``fn(item)`` as (value, None, seconds), or (None, reason, seconds) if it raised."""
    start = time.perf_counter()
    try:
        value, reason = fn(item), None
    except Exception as exc:  # noqa: BLE001 - one item's failure, whatever it is, must not stop the others
        value, reason = None, one_line(exc)
    return value, reason, time.perf_counter() - start


def run_tasks(fn: Callable[[T], R], items: Iterable[T], client: Client | None = None,
              on_done: Callable[[Outcome[R]], None] | None = None) -> list[Outcome[R]]:
    """``fn`` over ``items`` on ``client``'s cluster (None: here, in order); ``on_done`` is called in this
    process with each outcome as it comes (progress, saving results); the outcomes return in input order.

    ``fn`` and the items travel to the workers by pickle: a module-level function, and items made of
    paths, settings and configs (no open files).  ``items`` may be a generator: each item is handed
    over as soon as it is made, so the workers start on the first while the caller makes the rest.
    """
    outcomes: dict[int, Outcome[R]] = {}

    def done(outcome: Outcome[R]) -> None:
        outcomes[outcome.index] = outcome
        if on_done is not None:
            on_done(outcome)

    if client is None:
        for index, item in enumerate(items):
            done(Outcome(index, *attempt(fn, item)))
    else:
        from distributed import as_completed

        # pure=False: every item is run, even two equal ones (the caller decides what is a repeat)
        futures = [client.submit(attempt, fn, item, pure=False) for item in items]
        index_of = {future.key: index for index, future in enumerate(futures)}
        for future in as_completed(futures):
            index = index_of[future.key]
            try:
                outcome = Outcome(index, *future.result())
            except Exception as exc:  # noqa: BLE001 - the task gave no result: its worker died, its result did
                # not unpickle, the scheduler went away; that item fails, the others go on
                outcome = Outcome(index, None, one_line(exc), 0.0)
            future.release()  # the result is here now: the cluster need not keep it
            done(outcome)
    return [outcomes[index] for index in range(len(outcomes))]


def _distributed() -> ModuleType:  # dask.distributed
    try:
        import distributed
    except ImportError:
        raise FleetError(f"running on Dask (--workers, --scheduler) needs dask.distributed: {INSTALL}") from None
    return distributed


@contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[Client | None]:
    """A Dask client for ``run_tasks``: on a ``LocalCluster`` of ``workers`` processes of one thread
    each, or on the scheduler at ``scheduler`` (``tcp://host:8786``); None when neither is given
    (run here).  The cluster it started is closed on leaving."""
    if workers is None and scheduler is None:
        yield None
        return
    if workers is not None and scheduler is not None:
        raise FleetError("give either a number of local workers or a scheduler address, not both")
    distributed = _distributed()
    if scheduler is not None:
        try:
            client = distributed.Client(scheduler)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:  # the latter two: not an address
            raise FleetError(f"cannot reach the Dask scheduler at {scheduler}: {one_line(exc)}") from None
        with client:
            yield client
        return
    assert workers is not None  # and scheduler is None
    if workers < 1:
        raise FleetError(f"the number of workers must be at least 1, got {workers}")
    with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True) as cluster, \
            distributed.Client(cluster) as client:
        yield client
