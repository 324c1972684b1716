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

"""ament_pep257 under ``colcon test``; skipped where ament_pep257 is absent.

The ament convention, with the project's docstring style on top: the summary on the first
line and not necessarily imperative or closed by a period (D205, D209, D213, D400, D401,
D403, D415), and D402, whose "signature" heuristic flags summaries that name a call.
"""
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
IGNORED = ("D205", "D209", "D213", "D400", "D401", "D402", "D403", "D415")


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257() -> None:
    main = pytest.importorskip("ament_pep257.main")
    pytest.importorskip("pydocstyle")
    rc = main.main(argv=["--add-ignore", *IGNORED, "--",
                         *(str(ROOT / d) for d in ("hvtir_vibration", "test", "benchmarks", "launch"))])
    assert rc == 0, "Found code style errors / warnings"
