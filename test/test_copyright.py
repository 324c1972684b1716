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

"""ament_copyright under ``colcon test``: every Python file carries the Apache 2.0 header of
package.xml's license, and LICENSE is that license's text; skipped where ament_copyright is absent
(CI has no ament)."""
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright() -> None:
    main = pytest.importorskip("ament_copyright.main")
    # the directories and files by name, not ".": ament_copyright would also want a CONTRIBUTING.md
    # at a repository root; LICENSE is checked as the license file where ROOT is a git checkout
    rc = main.main(argv=[*(str(ROOT / d) for d in ("hvtir_vibration", "test", "benchmarks", "launch")),
                         str(ROOT / "setup.py"), str(ROOT / "LICENSE")])
    assert rc == 0, "Found files without the Apache 2.0 copyright header"
