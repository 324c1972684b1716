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

"""Reading the project's YAML files with one clear message when a file cannot be used."""
from __future__ import annotations

import math
from collections.abc import Callable, Collection, Mapping
from pathlib import Path
from typing import TypeVar

import yaml

from hvtir_vibration.errors import ConfigError, HvtirError

T = TypeVar("T")


class _UniqueKeyLoader(yaml.SafeLoader):
    """``yaml.safe_load``'s loader, refusing a key given twice in one mapping: YAML keeps the last one
    without a word, and a stiffness written twice moved a mode by 1.2 Hz unsaid (a review's finding)."""


def _mapping_of_unique_keys(loader: _UniqueKeyLoader, node: yaml.MappingNode) -> dict[object, object]:
    seen: set[object] = set()
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":  # `<<: *base` and keys that override it
            continue
        key = loader.construct_object(key_node, deep=True)
        try:
            repeated = key in seen
        except TypeError:  # a key that is a list or a mapping: the constructor says so below
            continue
        if repeated:
            raise yaml.constructor.ConstructorError(
                None, None, f"the key {key!r} is given twice", key_node.start_mark)
        seen.add(key)
    return loader.construct_mapping(node, deep=True)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping_of_unique_keys)

#: What a number YAML read as text is told: it reads 8.6e6 as a string, wanting 8.6e+6.
NUMBER_AS_TEXT = "YAML reads 8.6e6 as text: write 8.6e+6"


def is_number_text(value: object) -> bool:
    """Whether ``value`` is text that a float would read: a number YAML took for a string."""
    if not isinstance(value, str):
        return False
    try:
        float(value)
    except ValueError:
        return False
    return True


def read_yaml(path: str | Path, what: str, error: type[HvtirError] = ConfigError) -> object:
    """The parsed contents of ``path``, still to be checked; ``error`` names ``what`` the file is and what is wrong."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise error(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise error(f"cannot read {what} {path}: not UTF-8 text") from None
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader
    except yaml.YAMLError as exc:
        raise error(f"{what} {path} is not valid YAML: {exc}") from None


def load_yaml(path: str | Path, what: str, build: Callable[[object], T]) -> T:
    """``build`` applied to the contents of ``path``; a ConfigError it raises is prefixed with the path."""
    data = read_yaml(path, what)
    try:
        return build(data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None


def unknown_keys(mapping: Mapping[object, object], allowed: Collection[str]) -> list[str]:
    """The keys of ``mapping`` that are not ``allowed``, as text and sorted (a YAML key may be a number:
    sorting a number against text raised TypeError)."""
    return sorted(str(key) for key in mapping if key not in allowed)


def finite_number(value: object) -> float | None:
    """``value`` as a finite float, None if it is no number (a bool, text) or not finite (an integer of
    400 digits overflows a float: math.isfinite raised OverflowError on it)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    try:
        number = float(value)
    except OverflowError:
        return None
    return number if math.isfinite(number) else None
