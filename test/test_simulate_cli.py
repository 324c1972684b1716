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


"""The simulate and make-sample-bag commands: a bad number is one line naming it, not a traceback."""
from __future__ import annotations

from pathlib import Path

import pytest

from hvtir_vibration.cli import main


@pytest.mark.parametrize("option, value, says", [
    ("--dt", "3", "dt 3.0 s"), ("--hold", "nan", "hold nan"), ("--ramp", "inf", "ramp inf"),
    ("--stopped", "-1", "stopped -1"),
])
def test_simulate_names_a_bad_number_in_one_line(
        option: str, value: str, says: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", option, value]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and says in err and err.count("\n") == 1


@pytest.mark.parametrize("option, value, says", [("--seed", "-1", "seed"), ("--stopped", "nan", "stopped nan"),
                                                 ("--hover", "nan", "extra hover")])
def test_make_sample_bag_names_a_bad_number_before_writing(
        option: str, value: str, says: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["make-sample-bag", str(tmp_path / "bag"), option, value]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and says in err and err.count("\n") == 1
    assert not (tmp_path / "bag").exists()
