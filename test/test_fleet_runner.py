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

"""The generic runner: results in input order, each failure as one line, here or on Dask."""
from __future__ import annotations

import sys

import pytest

from hvtir_vibration.errors import HvtirError
from hvtir_vibration.fleet.errors import FleetError
from hvtir_vibration.fleet.runner import dask_client, one_line, run_tasks


def invert(x: float) -> float:
    if x < 0:
        raise HvtirError(f"negative input\n{x}")
    return 1.0 / x


def test_in_process_outcomes_keep_input_order_and_one_line_reasons() -> None:
    seen = []
    outcomes = run_tasks(invert, iter([2.0, 0.0, -1.0, 4.0]), on_done=lambda o: seen.append(o.index))
    assert [o.value for o in outcomes] == [0.5, None, None, 0.25]
    assert [o.reason for o in outcomes] == [None, "ZeroDivisionError: float division by zero", "negative input -1.0",
                                            None]
    assert seen == [0, 1, 2, 3] and all(o.seconds >= 0.0 for o in outcomes)


def test_a_bug_without_a_message_is_named_by_its_type() -> None:
    assert one_line(KeyError()) == "KeyError"


def test_on_an_in_process_dask_cluster_outcomes_are_as_in_process() -> None:
    distributed = pytest.importorskip("distributed")
    items = [2.0, 0.0, -1.0, 4.0, 8.0]
    with distributed.Client(processes=False, n_workers=2, threads_per_worker=1, dashboard_address=None) as client:
        on_dask = run_tasks(invert, items, client)
    here = run_tasks(invert, items)
    assert [(o.index, o.value, o.reason) for o in on_dask] == [(o.index, o.value, o.reason) for o in here]


def test_no_engine_asked_is_no_client() -> None:
    with dask_client() as client:
        assert client is None


def test_without_dask_a_cluster_says_what_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    for engine in ({"workers": 2}, {"scheduler": "tcp://localhost:8786"}):
        with pytest.raises(FleetError, match=r"pip install 'hvtir_vibration\[fleet\]'"):
            with dask_client(**engine):
                pass
