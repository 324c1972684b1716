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

"""Parameter offsets: a second model that is not the prediction, for a "real" robot.

In a dry run the emulated sensors measure a model whose parameters differ from the
predicting model's, as a real robot's would; the synthetic sample bag is made the same way.
An offset is ``path*=factor`` (scale) or ``path+=delta`` (add, in the key's SI unit) on a
numeric key of the model config, for example ``contact.stiffness*=0.8`` or
``robot.hang_depth+=0.05``; the changed config is validated like a loaded one.
"""
from __future__ import annotations

import dataclasses
import re
from collections.abc import Iterable
from dataclasses import dataclass

from hvtir_vibration.errors import ConfigError
from hvtir_vibration.model.config import ModelConfig, config_from_dict

_OFFSET = re.compile(r"^\s*(?P<path>[a-z_]+(?:\.[a-z_]+)*)\s*(?P<op>\*=|\+=)\s*(?P<amount>[-+0-9.eE]+)\s*$")


@dataclass(frozen=True)
class ModelOffset:
    path: tuple[str, ...]
    scale: bool  # True: multiply by amount; False: add amount
    amount: float

    @classmethod
    def parse(cls, text: str) -> ModelOffset:
        match = _OFFSET.match(text)
        if match is None:
            raise ConfigError(
                f"model offset {text!r} must look like 'contact.stiffness*=0.8' or 'robot.hang_depth+=0.05'")
        try:
            amount = float(match["amount"])
        except ValueError:
            raise ConfigError(f"model offset {text!r}: {match['amount']!r} is not a number") from None
        return cls(tuple(match["path"].split(".")), match["op"] == "*=", amount)

    def __str__(self) -> str:
        return f"{'.'.join(self.path)}{'*=' if self.scale else '+='}{self.amount:g}"


def _no_key(offset: ModelOffset) -> ConfigError:
    return ConfigError(f"model offset {offset}: the model config has no key {'.'.join(offset.path)!r}")


def _apply(node: dict[str, object], path: tuple[str, ...], offset: ModelOffset) -> None:
    """Apply ``offset`` to the plain config ``node`` (a config's ``dataclasses.asdict``) in place."""
    key = path[0]
    if key not in node:
        raise _no_key(offset)
    value = node[key]
    if len(path) > 1:
        if not isinstance(value, dict):  # a number has no keys
            raise _no_key(offset)
        _apply(value, path[1:], offset)
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"model offset {offset}: {'.'.join(offset.path)} is not a single number")
    changed = value * offset.amount if offset.scale else value + offset.amount
    if isinstance(value, int) and float(changed).is_integer():
        changed = int(changed)  # a count stays a count; a fractional one is left for the schema to refuse
    node[key] = changed


def apply_offsets(config: ModelConfig, offsets: Iterable[str | ModelOffset]) -> ModelConfig:
    """``config`` with every offset applied in order, then validated once (ConfigError naming the key).

    Applied to the config as plain data: replaced section by section, each config in between was
    validated, so ``line.span*=0.5, line.span*=4`` (6 m in the end) was refused for the 1.5 m on
    the way (a review's finding).
    """
    data = dataclasses.asdict(config)
    for item in offsets:
        offset = item if isinstance(item, ModelOffset) else ModelOffset.parse(item)
        _apply(data, offset.path, offset)
    # rebuilt through the schema, the offsets meet the same checks as a config file
    try:
        return config_from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f"the model offsets make the config invalid: {exc}") from None
