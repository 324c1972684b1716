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

"""Build frozen config dataclasses from plain YAML data, with one clear message per error.

The dataclass fields are the schema: their type hints say what each key holds and field
metadata says what range it must lie in (``positive``, ``non_negative``, ``minimum``).
Every message names the offending key by its dotted path, e.g. ``line.segments``.
"""
from __future__ import annotations

import dataclasses
import typing
from collections.abc import Mapping
from typing import TYPE_CHECKING, TypeVar

from hvtir_vibration.errors import ConfigError
from hvtir_vibration.yamlfile import NUMBER_AS_TEXT, finite_number, is_number_text, unknown_keys

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

T = TypeVar("T", bound="DataclassInstance")


def positive(**extra: float) -> dict[str, float]:
    return {"positive": True, **extra}


def non_negative(**extra: float) -> dict[str, float]:
    return {"non_negative": True, **extra}


def _number(value: object, path: str) -> float:
    if is_number_text(value):
        raise ConfigError(f"{path}: {value!r} is text, not a number ({NUMBER_AS_TEXT})")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{path}: expected a number, got {value!r}")
    number = finite_number(value)
    if number is None:
        raise ConfigError(f"{path}: must be finite, got {str(value)[:40]}")
    return number


def _check_range(value: float, meta: Mapping[str, float], path: str) -> None:
    if meta.get("positive") and not value > 0:
        raise ConfigError(f"{path}: must be positive, got {value!r}")
    if meta.get("non_negative") and not value >= 0:
        raise ConfigError(f"{path}: must not be negative, got {value!r}")
    if "minimum" in meta and value < meta["minimum"]:
        raise ConfigError(f"{path}: must be at least {meta['minimum']}, got {value!r}")
    if "maximum" in meta and value > meta["maximum"]:
        raise ConfigError(f"{path}: must be at most {meta['maximum']}, got {value!r}")


def _convert(hint: object, value: object, meta: Mapping[str, float], path: str) -> object:
    origin = typing.get_origin(hint)
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return build(hint, value, path)
    if hint is float:
        number = _number(value, path)
        _check_range(number, meta, path)
        return number
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path}: expected an integer, got {value!r}")
        _check_range(value, meta, path)
        return value
    if origin is tuple:  # tuple[float, ...]
        (item,) = {a for a in typing.get_args(hint) if a is not Ellipsis}
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{path}: expected a list, got {value!r}")
        length = meta.get("length")
        if length is not None and len(value) != length:
            raise ConfigError(f"{path}: expected {length} values, got {len(value)}")
        return tuple(_convert(item, v, meta, f"{path}[{i}]") for i, v in enumerate(value))
    raise TypeError(f"unsupported schema type {hint!r} at {path}")  # a bug in the schema


def build(cls: type[T], data: object, path: str = "") -> T:
    """Instantiate dataclass ``cls`` from mapping ``data``; unknown and missing keys are errors."""
    where = path or "config"
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}: expected a mapping of keys, got {data!r}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = unknown_keys(data, fields)
    if unknown:
        raise ConfigError(f"{where}: unknown key {_join(path, unknown[0])!r}")
    hints = typing.get_type_hints(cls)
    values = {}
    for name, field in fields.items():
        key = _join(path, name)
        if name not in data:
            if field.default is not dataclasses.MISSING:
                continue
            raise ConfigError(f"missing key {key!r}")
        values[name] = _convert(hints[name], data[name], field.metadata, key)
    return cls(**values)


def _join(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name
