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

import os
import shutil
import sys
from collections.abc import Mapping, Sequence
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


def earlier_outputs(out_dir: Path, patterns: Sequence[str], *, overwrite: bool) -> list[Path]:
    """What an earlier run left in ``out_dir`` (names or globs), refused unless ``overwrite``.

    A run that does not write them all again left the rest beside its new ones, taken for this
    run's; and an accepted fit was replaced, or removed by a refused one, without a word (two
    reviews' findings).  Remove them (:func:`remove_outputs`) only once the run has its
    results: a run that fails keeps what the earlier one wrote.
    """
    found: set[Path] = set()
    for pattern in patterns:
        if any(c in pattern for c in "*?["):
            found.update(out_dir.glob(pattern))
        elif (out_dir / pattern).exists() or (out_dir / pattern).is_symlink():
            found.add(out_dir / pattern)
    earlier = sorted(found)
    if earlier and not overwrite:
        raise HvtirError(f"{out_dir} holds {', '.join(p.name for p in earlier)} from an earlier run, which this "
                         "run would replace or leave beside its own; pass --overwrite or another --out")
    return earlier


def remove_outputs(paths: Sequence[Path]) -> None:
    """Remove an earlier run's outputs (files, or folders such as a result bag)."""
    for path in paths:
        try:
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path)
            else:
                path.unlink()
        except OSError as exc:
            raise HvtirError(f"cannot remove {path} of an earlier run: {exc.strerror or exc}") from None


def write_whole(path: Path, text: str) -> None:
    """Write ``text`` at ``path`` whole or not at all: a full disk or a power cut while writing leaves
    the file that was there (a robot's calibration, a fleet's cache) rather than half of the new one."""
    write_all_whole({path: text})


def write_all_whole(files: Mapping[Path, str]) -> None:
    """Write every file whole, or leave them all as they were: each goes to a temporary file beside it
    first (synced), and only once all are written are they moved in place.  A report written file by
    file in place left, on a full disk, the new report.txt beside a cut metrics.json and the old CSV."""
    # through a symlink to the file it names: replaced, the link became a file, its target left stale
    try:
        targets = {path.resolve(): text for path, text in files.items()}
    except RuntimeError as exc:  # a symlink loop (Python 3.11); an OSError from 3.13 on
        raise OSError(f"cannot resolve the path: {exc}") from None
    temporaries = {path: path.with_name(f".{path.name}.{os.getpid()}.tmp") for path in targets}
    try:
        for path, temporary in temporaries.items():
            with open(temporary, "w", encoding="utf-8", newline="") as stream:
                stream.write(targets[path])
                stream.flush()
                os.fsync(stream.fileno())
        for path, temporary in temporaries.items():
            os.replace(temporary, path)
    finally:
        for temporary in temporaries.values():
            temporary.unlink(missing_ok=True)


def shipped_config(name: str) -> Path:
    """The shipped ``config/<name>``; falls back to the name itself (an error then names it)."""
    for folder in config_dirs():
        candidate = folder / name
        if candidate.is_file():
            return candidate
    return Path("config") / name
