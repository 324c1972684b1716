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

"""Declarative node parameters: one spec declares the rclpy parameter and validates it.

A node lists its parameters as :class:`ParamSpec` values.  The rclpy layer turns each into
a ``ParameterDescriptor`` (with ``FloatingPointRange``/``IntegerRange`` when the spec has
bounds), and its on-set callback asks :meth:`ParamSpecs.reason_to_reject` the same
question the tests ask here, so a value refused on the command line, in a params file or
by ``ros2 param set`` is refused for the same reason.
"""
from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Union

from hvtir_vibration.errors import ConfigError

Scalar = Union[bool, int, float, str]
Value = Union[Scalar, tuple[Scalar, ...]]


class ParamKind(Enum):
    """The rclpy parameter types the project uses (names as in ``Parameter.Type``)."""

    BOOL = bool
    INTEGER = int
    DOUBLE = float
    STRING = str
    INTEGER_ARRAY = (int,)
    DOUBLE_ARRAY = (float,)
    STRING_ARRAY = (str,)

    @property
    def is_array(self) -> bool:
        return isinstance(self.value, tuple)

    @property
    def element(self) -> type:
        element: type = self.value[0] if self.is_array else self.value
        return element


def kind_of(value: Value) -> ParamKind:
    """The kind of a default value; arrays must be non-empty (rclpy types ``[]`` as bytes)."""
    if isinstance(value, (list, tuple)):
        if not value:
            raise ConfigError("an array parameter default must not be empty: its type could not be inferred")
        element = kind_of(value[0])
        if element.is_array or element is ParamKind.BOOL:
            raise ConfigError(f"unsupported array parameter default {value!r}")
        return ParamKind[f"{element.name}_ARRAY"]
    for kind in (ParamKind.BOOL, ParamKind.INTEGER, ParamKind.DOUBLE, ParamKind.STRING):
        if type(value) is kind.value:
            return kind
    raise ConfigError(f"unsupported parameter default {value!r} of type {type(value).__name__}")


_CHECK_DOC = "A check: "


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: name, default (which fixes its type), meaning, and what it accepts.

    ``bounds`` (inclusive, in the parameter's unit) applies to a number or to every element
    of a number array; ``choices`` to a string or every element of a string array.
    ``check`` is a further test returning a reason, or None when the value is fine; the first
    line of its docstring, ``A check: <rule>``, says the rule (:attr:`rule`).
    ``read_only`` parameters are fixed once the node has started.
    """

    name: str
    default: Value
    description: str
    bounds: tuple[float, float] | None = None
    choices: tuple[str, ...] = ()
    read_only: bool = True
    check: Callable[[Value], str | None] | None = field(default=None, compare=False)

    @property
    def rule(self) -> str | None:
        """What ``check`` accepts, from its docstring; None without one (ros2 param describe showed none)."""
        line = (self.check.__doc__ or "").split("\n")[0] if self.check is not None else ""
        return line.removeprefix(_CHECK_DOC).rstrip(".") if line.startswith(_CHECK_DOC) else None

    def __post_init__(self) -> None:
        if isinstance(self.default, list):
            object.__setattr__(self, "default", tuple(self.default))
        reason = self.reason_to_reject(self.default)
        if reason is not None:
            raise ConfigError(f"parameter spec {self.name}: its default is invalid: {reason}")

    @property
    def kind(self) -> ParamKind:
        return kind_of(self.default)

    def normalise(self, value: object) -> Value:
        """``value`` as this spec's Python type (lists -> tuples, array.array -> tuple)."""
        if self.kind.is_array and not isinstance(value, str):
            try:
                return tuple(value)  # type: ignore[arg-type]  # any iterable: the TypeError says if not
            except TypeError:
                return value  # type: ignore[return-value]  # reason_to_reject refuses what is not a Value
        return value  # type: ignore[return-value]  # as above

    def reason_to_reject(self, value: object) -> str | None:
        """Why ``value`` is not acceptable (one sentence naming the parameter), or None."""
        value = self.normalise(value)
        kind = self.kind
        elements = value if kind.is_array and isinstance(value, tuple) else (value,)
        if kind.is_array and not isinstance(value, tuple):
            return f"{self.name} must be a list of {kind.element.__name__}, got {value!r}"
        for element in elements:
            # bool is an int in Python, never in a ROS parameter
            if type(element) is not kind.element:
                return f"{self.name} must be of type {kind.name.lower()}, got {value!r}"
            if isinstance(element, float) and not math.isfinite(element):
                return f"{self.name} must be finite, got {value!r}"
            if (self.bounds is not None and isinstance(element, (int, float))
                    and not self.bounds[0] <= element <= self.bounds[1]):
                return f"{self.name} must lie in [{self.bounds[0]:g}, {self.bounds[1]:g}], got {value!r}"
            if self.choices and element not in self.choices:
                return f"{self.name} must be one of {list(self.choices)}, got {element!r}"
        if self.check is not None:
            reason = self.check(value)
            if reason is not None:
                return f"{self.name}: {reason}"
        return None


CrossCheck = Callable[[Mapping[str, Value]], Union[str, None]]


# A validated value as its spec's kind: these raise TypeError only for a spec that says another kind.
def number(value: Value) -> float:
    """A DOUBLE (or INTEGER) parameter's value as a float."""
    if isinstance(value, (int, float)):
        return float(value)
    raise TypeError(f"not a number parameter: {value!r}")


def integer(value: Value) -> int:
    """An INTEGER parameter's value."""
    if isinstance(value, int):
        return int(value)
    raise TypeError(f"not an integer parameter: {value!r}")


def each(value: Value) -> list[Scalar]:
    """What a check tests of a parameter's value: an array's elements, or a scalar alone."""
    return list(value) if isinstance(value, tuple) else [value]


def elements(value: Value) -> tuple[Scalar, ...]:
    """An array parameter's value."""
    if isinstance(value, tuple):
        return value
    raise TypeError(f"not an array parameter: {value!r}")


def texts(value: Value) -> tuple[str, ...]:
    """A STRING_ARRAY parameter's value."""
    return tuple(str(item) for item in elements(value))


class ParamSpecs:
    """A node's parameters, with the checks that involve several of them at once."""

    def __init__(self, specs: Iterable[ParamSpec], cross_checks: Sequence[CrossCheck] = ()):
        self.specs: dict[str, ParamSpec] = {}
        for spec in specs:
            if spec.name in self.specs:
                raise ConfigError(f"parameter {spec.name} is specified twice")
            self.specs[spec.name] = spec
        self.cross_checks = tuple(cross_checks)

    def __iter__(self) -> Iterator[ParamSpec]:
        return iter(self.specs.values())

    def defaults(self) -> dict[str, Value]:
        return {name: spec.default for name, spec in self.specs.items()}

    def reason_to_reject(self, current: Mapping[str, object], updates: Mapping[str, object], *,
                         cross_checks: bool = True) -> str | None:
        """Why setting ``updates`` on top of ``current`` must be refused, or None.

        Names this node does not own (``use_sim_time``...) are let through.  Cross checks
        run only when every owned parameter has a value (not while they are being declared
        one by one), and not at all without ``cross_checks``.
        """
        for name, value in updates.items():
            spec = self.specs.get(name)
            if spec is not None:
                reason = spec.reason_to_reject(value)
                if reason is not None:
                    return reason
        merged = {name: self.specs[name].normalise(v)
                  for name, v in {**current, **updates}.items() if name in self.specs}
        if not cross_checks or len(merged) < len(self.specs):
            return None
        for cross_check in self.cross_checks:
            reason = cross_check(merged)
            if reason is not None:
                return reason
        return None

    def validated(self, values: Mapping[str, object]) -> dict[str, Value]:
        """Every owned parameter, defaults filled in; raises ConfigError with the reason."""
        unknown = sorted(set(values) - set(self.specs))
        if unknown:
            raise ConfigError(f"unknown parameters {unknown}; known: {sorted(self.specs)}")
        merged = {**self.defaults(), **values}
        reason = self.reason_to_reject({}, merged)
        if reason is not None:
            raise ConfigError(reason)
        return {name: self.specs[name].normalise(v) for name, v in merged.items()}


def same_length(*names: str) -> CrossCheck:
    """A cross check: the array parameters ``names`` have one element each per item."""

    def check(values: Mapping[str, Value]) -> str | None:
        lengths = {name: len(elements(values[name])) for name in names}
        if len(set(lengths.values())) > 1:
            return f"parameters {list(names)} must have the same length, got {lengths}"
        return None

    return check


#: A token of a ROS name (a sensor name becomes part of its topics: hvtir/imu/<name>/data_raw).
_NAME_TOKEN = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


def name_tokens(value: Value) -> str | None:
    """A check: every element can stand in a ROS topic name (letters, digits, '_'; a letter first)."""
    items = each(value)
    bad = [v for v in items if not _NAME_TOKEN.fullmatch(str(v))]
    return f"{bad} cannot stand in a ROS topic name (letters, digits and '_', starting with a letter)" if bad else None


def misspelled(given: Iterable[str], declared: Iterable[str]) -> dict[str, str]:
    """Each name of ``given`` that no parameter has but one nearly has: given -> that one.

    A params file's typo (comand_timeout_s) ran the node on the default without a word (a review's
    finding); names near none are another node's (a file keyed /** for the whole suite) and pass.
    A name is held against those of its own group only (``line_f.bus`` against ``line_f.*``): a
    sensor's block kept after the sensor left ``sensors`` is no typo of another sensor's.
    """
    known = set(declared)
    found = {}
    for name in given:
        group = name.rpartition(".")[0]
        match = difflib.get_close_matches(name, [k for k in known if k.rpartition(".")[0] == group], n=1,
                                          cutoff=0.85) if name not in known else []
        if match:
            found[name] = match[0]
    return found


def frame_ids(value: Value) -> str | None:
    """A check: tf2 frame ids: not empty, no whitespace, no leading '/'.

    REP 145 wants a frame on every message, tf2 drops a transform to '' and refuses a leading '/'.
    """
    items = each(value)
    bad = [v for v in items if not str(v) or str(v).startswith("/") or any(c.isspace() for c in str(v))]
    return (f"{bad} is no tf2 frame id (not empty, no whitespace, no leading '/')" if len(bad) == 1 else
            f"{bad} are no tf2 frame ids (not empty, no whitespace, no leading '/')") if bad else None


def distinct_name_tokens(value: Value) -> str | None:
    """A check: distinct names that can each stand in a ROS topic name."""
    return name_tokens(value) or distinct(value)


def distinct(value: Value) -> str | None:
    """A check: the elements of an array are all different."""
    items = each(value)
    duplicated = sorted({v for v in items if items.count(v) > 1}, key=str)
    return f"duplicated entries {duplicated}" if duplicated else None
