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
