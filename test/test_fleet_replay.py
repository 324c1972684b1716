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

"""Fleet replay: records as single replays give them, a junk bag isolated, a re-run skips, Dask agrees."""
from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from fleet_bags import LAB, SAMPLE, make_fleet
from hvtir_vibration.cli import main
from hvtir_vibration.fleet import replay as fleet_replay
from hvtir_vibration.fleet.cache import ResultCache
from hvtir_vibration.fleet.keys import content_key
from hvtir_vibration.fleet.record import BagRecord
from hvtir_vibration.fleet.report import aggregates, text_report
from hvtir_vibration.model import load_config
from hvtir_vibration.paths import shipped_config
from hvtir_vibration.replay.run import replay
from hvtir_vibration.replay.settings import load_settings

CONFIG = load_config(LAB)
SETTINGS = load_settings(shipped_config("replay.yaml"))


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    return make_fleet(tmp_path_factory.mktemp("fleet") / "bags")


@pytest.fixture(scope="module")
def sequential(bags: list[Path], tmp_path_factory: pytest.TempPathFactory) -> list[BagRecord]:
    return fleet_replay.replay_fleet(bags, CONFIG, SETTINGS, ResultCache(tmp_path_factory.mktemp("sequential")))


def test_records_are_those_of_single_replays_and_a_junk_bag_fails_alone(
        bags: list[Path], sequential: list[BagRecord]) -> None:
    settings = fleet_replay.fleet_settings(SETTINGS)
    for bag, record in zip(bags[:2], sequential):
        alone = BagRecord.from_replay(replay(bag, CONFIG, settings), content_key(bag, CONFIG, settings))
        assert record.to_dict() == alone.to_dict()
        assert [s.sensor for s in record.sensors] == ["gripper", "line_e", "line_f"]
    junk = sequential[2]
    assert (junk.bag, junk.status, junk.sensors) == (str(bags[2]), "failed", ())
    assert junk.reason.startswith(f"cannot read bag {bags[2]}: it is corrupt") and "\n" not in junk.reason


def test_a_rerun_skips_the_bags_already_replayed_and_tries_the_failure_again(
        bags: list[Path], tmp_path: Path, sequential: list[BagRecord], monkeypatch: pytest.MonkeyPatch) -> None:
    cache = ResultCache(tmp_path)
    first = fleet_replay.replay_fleet(bags, CONFIG, SETTINGS, cache)
    assert len(list(tmp_path.glob("*.json"))) == 2  # failures are not kept
    replayed: list[Path] = []
    monkeypatch.setattr(fleet_replay, "replay_bag", lambda task: replayed.append(task.bag) or 1 / 0)
    heard: list[tuple[str, str]] = []
    second = fleet_replay.replay_fleet(bags, CONFIG, SETTINGS, cache, on_record=lambda r, what, s: heard.append(
        (Path(r.bag).name, what)))
    assert replayed == [bags[2]]
    assert heard == [("a_sample", "cached"), ("b_short", "cached"), ("c_junk", "failed")]
    assert [r.to_dict() for r in second[:2]] == [r.to_dict() for r in first[:2]] == [
        r.to_dict() for r in sequential[:2]]


def test_an_unreadable_cache_file_is_replayed_again(bags: list[Path], tmp_path: Path) -> None:
    cache = ResultCache(tmp_path)
    key = content_key(bags[1], CONFIG, fleet_replay.fleet_settings(SETTINGS))
    cache.path(key).write_text("{ half written")
    assert cache.load(key, str(bags[1])) is None
    (record,) = fleet_replay.replay_fleet(bags[1:2], CONFIG, SETTINGS, cache)
    assert cache.load(key, str(bags[1])).to_dict() == record.to_dict()


def test_a_cached_record_of_the_format_before_notes_is_replayed_again(bags: list[Path], tmp_path: Path) -> None:
    """Without its notes, a cut bag cached before they were kept went on being reported without its cut."""
    cache = ResultCache(tmp_path)
    (record,) = fleet_replay.replay_fleet(bags[1:2], CONFIG, SETTINGS, cache)
    older = {k: v for k, v in record.to_dict().items() if k != "notes"}
    cache.path(record.key).write_text(json.dumps(older))
    assert cache.load(record.key, str(bags[1])) is None


def test_on_an_in_process_dask_cluster_the_records_are_identical(
        bags: list[Path], tmp_path: Path, sequential: list[BagRecord]) -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.Client(processes=False, n_workers=2, threads_per_worker=1, dashboard_address=None) as client:
        on_dask = fleet_replay.replay_fleet(bags, CONFIG, SETTINGS, ResultCache(tmp_path), client)
    assert [r.to_dict() for r in on_dask] == [r.to_dict() for r in sequential]


def test_aggregates_are_median_and_quartiles_across_the_bags_replayed(sequential: list[BagRecord]) -> None:
    table = {(a.sensor, a.metric): a for a in aggregates(sequential)}
    rmse = [next(s.rmse_mps2 for s in r.sensors if s.sensor == "line_e") for r in sequential[:2]]
    line_e = table[("line_e", "rmse_mps2")]
    assert (line_e.n, line_e.median) == (2, pytest.approx(np.median(rmse)))
    assert line_e.iqr == pytest.approx(np.subtract(*np.quantile(rmse, [0.75, 0.25])))
    text = text_report(sequential, cached=1)
    assert text.splitlines()[0] == "3 bags: 2 replayed (1 already in the results cache), 1 failed"
    assert text.splitlines()[-1].startswith("failed: ")


def test_the_command_writes_the_fleet_report_and_a_rerun_says_cached(
        bags: list[Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["replay", str(bags[0].parent), "--out", str(out)]) == 2  # the junk bag failed
    stdout, stderr = capsys.readouterr()
    lines = stderr.splitlines()
    assert [line.split()[:2] for line in lines] == [["[1/3]", "ok"], ["[2/3]", "ok"], ["[3/3]", "failed"]]
    assert stdout.splitlines()[0] == "3 bags: 2 replayed (0 already in the results cache), 1 failed"
    for name in ("fleet.csv", "fleet_summary.csv", "fleet_report.txt", "fleet_metrics.png"):
        assert (out / name).is_file(), name
    with (out / "fleet.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    assert [(Path(r["bag"]).name, r["sensor"], r["status"]) for r in rows] == [
        ("a_sample", "gripper", "ok"), ("a_sample", "line_e", "ok"), ("a_sample", "line_f", "ok"),
        ("b_short", "gripper", "ok"), ("b_short", "line_e", "ok"), ("b_short", "line_f", "ok"),
        ("c_junk", "", "failed")]
    assert rows[6]["reason"].startswith("cannot read bag") and rows[6]["max_ratio"] == ""
    with (out / "fleet_bags.csv").open() as stream:
        per_bag = list(csv.DictReader(stream))
    assert [(Path(r["bag"]).name, r["status"]) for r in per_bag] == [
        ("a_sample", "ok"), ("b_short", "ok"), ("c_junk", "failed")]
    assert per_bag[0]["gripper.max_ratio"] == rows[0]["max_ratio"] and per_bag[2]["line_f.max_ratio"] == ""
    cached = [json.loads(p.read_text()) for p in (out / "results").glob("*.json")]
    assert float(rows[0]["max_ratio"]) in [c["sensors"][0]["max_ratio"] for c in cached]  # exact, both ways
    (out / "fleet_metrics.png").write_bytes(b"an earlier run's figure")  # of other bags, beside these reports
    assert main(["replay", str(bags[0].parent / "[ab]_*"), "--out", str(out), "--no-plots"]) == 0
    assert [line.split()[1] for line in capsys.readouterr()[1].splitlines()] == ["cached", "cached"]
    assert not (out / "fleet_metrics.png").exists()


def test_without_dask_workers_and_scheduler_say_what_to_install_in_one_line(
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    for engine in (["--workers", "2"], ["--scheduler", "tcp://localhost:8786"]):
        assert main(["replay", str(SAMPLE), *engine, "--no-plots"]) == 2
        out, err = capsys.readouterr()
        assert out == "" and err.count("\n") == 1 and "pip install 'hvtir_vibration[fleet]'" in err


def test_an_output_that_is_a_file_is_refused_before_any_bag_is_replayed(
        bags: list[Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """NotADirectoryError stopped the fleet after its first bag, with no report."""
    (tmp_path / "file").write_text("")
    assert main(["replay", str(bags[0].parent), "--out", str(tmp_path / "file"), "--no-plots"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("error: cannot write into") and err.count("\n") == 1


def test_a_figure_that_cannot_be_written_is_one_line_and_the_reports_are_kept(
        bags: list[Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A folder where the fleet's figure goes gave a traceback (exit 1) after the whole run."""
    pytest.importorskip("matplotlib")
    (tmp_path / "out" / "fleet_metrics.png").mkdir(parents=True)
    assert main(["replay", str(bags[0].parent / "[ab]_*"), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[-1].startswith("error: cannot write") and "fleet_metrics.png" in err[-1]
    assert (tmp_path / "out" / "fleet_report.txt").is_file()


@pytest.mark.parametrize("address", ["notanaddress", "foo://x:1"])
def test_a_scheduler_that_is_no_address_is_one_line(address: str, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("distributed")
    assert main(["replay", str(SAMPLE), "--scheduler", address, "--no-plots"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: cannot reach the Dask scheduler at {address}") and err.count("\n") == 1
