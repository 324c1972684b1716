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

"""Where the shipped config files are, in a source checkout and once installed.

``colcon build`` and ``pip install`` both put ``config/*.yaml`` under
``<prefix>/share/hvtir_vibration/config``; a source checkout (or an editable install) has
them beside the package.  Commands and nodes default to these files so that they work
from any directory.
"""
from __future__ import annotations

import sys
from pathlib import Path

from hvtir_vibration.errors import HvtirError

PACKAGE = "hvtir_vibration"


def config_dirs() -> list[Path]:
    """Candidate config folders, most specific first."""
    dirs = [Path(__file__).resolve().parent.parent / "config"]
    dirs.append(Path(sys.prefix) / "share" / PACKAGE / "config")
    try:  # a ROS install, when ament_index_python is there
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

        try:
            dirs.append(Path(get_package_share_directory(PACKAGE)) / "config")
        except PackageNotFoundError:
            pass
    except ImportError:
        pass
    return dirs


def output_folder(path: Path) -> Path:
    """``path`` made a folder to write into, before any work is done: a file in its place (or no
    permission) is one clear error then, not a traceback after a fit or a fleet run."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise HvtirError(f"cannot write into {path}: {exc.strerror or exc}") from None
    return path


def shipped_config(name: str) -> Path:
    """The shipped ``config/<name>``; falls back to the name itself (an error then names it)."""
    for folder in config_dirs():
        candidate = folder / name
        if candidate.is_file():
            return candidate
    return Path("config") / name
