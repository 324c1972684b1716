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

"""Content keys: what a per-bag result depends on, as one SHA-256.

A key covers the bag's bytes (every file of its folder, named relative to it: the same bag
moved or renamed keeps its key), the job's inputs (model config, replay settings: their
values, not the files they came from, so a re-formatted YAML keeps its key) and the package
version (another version may compute something else).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from hvtir_vibration import __version__

_CHUNK_BYTES = 1 << 20


def canonical(value: object) -> object:
    """``value`` as plain JSON values that say exactly what it holds: dataclasses by type name and fields,
    arrays by shape and every element, floats exactly (JSON writes a float's shortest round-trip repr)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        fields = {f.name: canonical(getattr(value, f.name)) for f in dataclasses.fields(value)}
        return {"type": type(value).__qualname__, "fields": fields}
    if isinstance(value, np.ndarray):
        return {"shape": list(value.shape), "values": canonical(value.ravel().tolist())}
    if isinstance(value, np.generic):
        return canonical(value.item())
    if isinstance(value, Mapping):
        return {str(k): canonical(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [canonical(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)  # JSON has no nan or inf
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"no canonical form for {type(value).__name__}")


def bag_digest(bag: Path) -> str:
    """SHA-256 of a bag's files (a folder's, or the bare file): each one's name within the bag, size and bytes."""
    files = sorted(p for p in bag.rglob("*") if p.is_file()) if bag.is_dir() else [bag]
    digest = hashlib.sha256()
    for file in files:
        digest.update(f"{file.relative_to(bag).as_posix()}\0{file.stat().st_size}\0".encode())
        with file.open("rb") as stream:
            while chunk := stream.read(_CHUNK_BYTES):
                digest.update(chunk)
    return digest.hexdigest()


def content_key(bag: Path, *inputs: object) -> str:
    """The key of a job on ``bag`` with ``inputs`` (configs, settings) under this package version."""
    text = json.dumps([__version__, bag_digest(bag), canonical(list(inputs))], sort_keys=True, allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()
