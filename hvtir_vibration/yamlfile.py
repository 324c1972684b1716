"""Reading the project's YAML files with one clear message when a file cannot be used."""
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import yaml

from hvtir_vibration.errors import ConfigError, HvtirError

T = TypeVar("T")


def read_yaml(path: str | Path, what: str, error: type[HvtirError] = ConfigError) -> Any:
    """The parsed contents of ``path``; ``error`` names ``what`` the file is and what is wrong."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise error(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise error(f"cannot read {what} {path}: not UTF-8 text") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise error(f"{what} {path} is not valid YAML: {exc}") from None


def load_yaml(path: str | Path, what: str, build: Callable[[Any], T]) -> T:
    """``build`` applied to the contents of ``path``; a ConfigError it raises is prefixed with the path."""
    data = read_yaml(path, what)
    try:
        return build(data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
