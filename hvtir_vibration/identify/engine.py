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

"""identify's model runs as Dask tasks: each landing goes to the cluster once, then every run is a task.

The fit maps batches of (landing, config) runs: the scored start points, each Jacobian's
columns, the held-out fits.  A landing is megabytes of samples and a config a few hundred
bytes, so :class:`ClusterMapper` scatters each landing to the workers the first time it
is seen and sends only its future after that.  A run that fails stops the fit with its
one-line reason, as it would in one process.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from hvtir_vibration.fleet.errors import FleetError
from hvtir_vibration.fleet.runner import one_line
from hvtir_vibration.identify.fit import Item, Result
from hvtir_vibration.identify.problem import BagProblem

if TYPE_CHECKING:
    from distributed import Client


def _call(fn: Callable[[tuple[object, ...]], Result], *item: object) -> Result:
    return fn(tuple(item))


class ClusterMapper:
    """A ``fit.Mapper`` on a Dask client."""

    def __init__(self, client: Client):
        self._client = client
        self._scattered: dict[int, tuple[BagProblem, object]] = {}  # id -> (the problem, kept alive; its future)

    def _sent(self, part: object) -> object:
        if not isinstance(part, BagProblem):
            return part
        key = id(part)
        if key not in self._scattered:
            self._scattered[key] = (part, self._client.scatter(part, broadcast=True))
        return self._scattered[key][1]

    def __call__(self, fn: Callable[[Item], Result], items: Sequence[Item]) -> list[Result]:
        futures = [self._client.submit(_call, fn, *(self._sent(p) for p in item), pure=False) for item in items]
        try:
            results: list[Result] = self._client.gather(futures)
            return results
        except Exception as exc:  # noqa: BLE001 - a worker's error, re-raised here as one line
            raise FleetError(f"a model run on the cluster failed: {one_line(exc)}") from None
