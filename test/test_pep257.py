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
