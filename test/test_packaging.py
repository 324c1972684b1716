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

"""setup.py/setup.cfg install what ``ros2 run`` needs: six executables under lib/hvtir_vibration
and the share/ files (manifest, ament index marker, configs, params files, launch file)."""
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXECUTABLES = ("model_node", "imu_node", "comparator_node", "observer_node", "rotor_profile", "bringup")


@pytest.fixture(scope="module")
def prefix(tmp_path_factory):
    pytest.importorskip("setuptools")
    source = tmp_path_factory.mktemp("src")
    for name in ("setup.py", "setup.cfg", "package.xml"):
        shutil.copy(ROOT / name, source / name)
    for folder in ("resource", "config", "launch", "hvtir_vibration"):
        shutil.copytree(ROOT / folder, source / folder, ignore=shutil.ignore_patterns("__pycache__"))
    target = tmp_path_factory.mktemp("install")
    result = subprocess.run(
        [sys.executable, "setup.py", "install", "--prefix", str(target),
         "--single-version-externally-managed", "--record", str(target / "record.txt")],
        cwd=source, capture_output=True, text=True, timeout=300,
    )
    if result.returncode != 0 and "invalid command 'install'" in result.stderr:
        pytest.skip("this setuptools has no 'install' command")
    assert result.returncode == 0, result.stderr[-2000:]
    return target


@pytest.mark.parametrize("name", EXECUTABLES)
def test_executables_are_where_ros2_run_looks(prefix, name):
    script = prefix / "lib" / "hvtir_vibration" / name
    assert script.is_file()
    assert f"'console_scripts', '{name}'" in script.read_text()
    (entry_points,) = prefix.glob("lib/python*/site-packages/hvtir_vibration*-info/entry_points.txt")
    assert f"{name} = hvtir_vibration.nodes.entry:{name}" in entry_points.read_text()  # one pattern for all


def test_the_command_line_is_installed_as_a_script(prefix):
    script = prefix / "lib" / "hvtir_vibration" / "hvtir_vibration"
    assert script.is_file(), f"no {script}"
    (entry_points,) = prefix.glob("lib/python*/site-packages/hvtir_vibration*-info/entry_points.txt")
    assert "hvtir_vibration = hvtir_vibration.cli:main" in entry_points.read_text()


def test_share_files_are_installed(prefix):
    share = prefix / "share"
    assert (share / "ament_index" / "resource_index" / "packages" / "hvtir_vibration").is_file()
    assert (share / "hvtir_vibration" / "package.xml").is_file()
    assert (share / "hvtir_vibration" / "config" / "hvtir_lab.yaml").is_file()
    for node in ("model_node", "imu_node", "comparator_node", "observer_node", "rotor_profile"):
        assert (share / "hvtir_vibration" / "config" / "params" / f"{node}.yaml").is_file()
    assert (share / "hvtir_vibration" / "launch" / "hvtir.launch.py").is_file()  # ros2 launch finds it there


def test_every_module_of_the_source_is_installed(prefix):
    """A folder without __init__.py is no package to find_packages: hvtir_vibration.replay was left
    out of every install but an editable one, and replay, identify and fleet runs crashed in a
    colcon build without --symlink-install."""
    (site,) = prefix.glob("lib/python*/site-packages")
    source = {p.relative_to(ROOT) for p in (ROOT / "hvtir_vibration").rglob("*.py") if "__pycache__" not in p.parts}
    installed = {p.relative_to(site) for p in (site / "hvtir_vibration").rglob("*.py")}
    assert sorted(map(str, source - installed)) == []
