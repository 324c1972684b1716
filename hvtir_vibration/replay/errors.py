"""Errors of offline replay, all :class:`~hvtir_vibration.errors.HvtirError` (one line on the CLI)."""
from __future__ import annotations

from hvtir_vibration.errors import HvtirError


class ReplayError(HvtirError):
    """A replay that cannot go on as asked (settings, pairing, output directory)."""


class BagError(ReplayError):
    """A bag that cannot be used: missing, corrupt, truncated, empty, or with unusable topics."""
