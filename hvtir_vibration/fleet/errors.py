"""Errors of fleet runs, all :class:`~hvtir_vibration.errors.HvtirError` (one line on the CLI)."""
from __future__ import annotations

from hvtir_vibration.errors import HvtirError


class FleetError(HvtirError):
    """A fleet run that cannot start as asked: no bag found, Dask missing, a scheduler out of reach."""
