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

"""ament_flake8 under ``colcon test``, configured by setup.cfg's [flake8] (the project's ruff style:
120 columns, double quotes) rather than ament's defaults; skipped where ament_flake8 is absent (CI
runs ruff instead)."""
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8() -> None:
    main = pytest.importorskip("ament_flake8.main")
    pytest.importorskip("flake8")
    checked = (str(ROOT / d) for d in ("hvtir_vibration", "test", "benchmarks", "launch"))
    rc, errors = main.main_with_errors(argv=["--config", str(ROOT / "setup.cfg"), *checked])
    assert rc == 0, f"{len(errors)} flake8 errors:\n" + "\n".join(errors)
