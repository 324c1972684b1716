"""The comparator's own error: data that cannot be compared as given."""
from __future__ import annotations

from hvtir_vibration.errors import HvtirError


class CompareError(HvtirError):
    """Prediction or measurement samples that cannot be compared (lengths, times, windows)."""
