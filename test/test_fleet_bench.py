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

"""benchmarks/bench_fleet.py runs end to end, tiny, on an in-process cluster."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_fleet.py"


def test_the_fleet_benchmark_prints_its_figures(capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("distributed")
    spec = importlib.util.spec_from_file_location("bench_fleet", BENCH)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    figures = bench.main(["--bags", "2", "--duration-s", "3", "--in-process"])
    out = capsys.readouterr().out
    assert figures["identical"] and figures["speedup"] > 0.0
    for heading in ("throughput, bags/s", "speed-up", "scheduler cost per bag", "records identical"):
        assert heading in out
