"""A hand-advanced clock for deterministic tests, dry runs and faster-than-real-time runs."""

from __future__ import annotations


class ManualClock:
    """Time (s) that moves only when told to; ``sleep`` advances it instead of waiting.

    Pass ``clock`` as the driver's and emulator's clock and ``clock.sleep`` as the driver's
    sleep: the driver's waits then cost no wall time and every run repeats exactly.
    """

    def __init__(self, start_s: float = 0.0):
        self._now_s = float(start_s)

    def __call__(self) -> float:
        return self._now_s

    def advance(self, seconds: float) -> None:
        if seconds < 0.0:
            raise ValueError(f"a clock cannot go backwards ({seconds} s)")
        self._now_s += float(seconds)

    def sleep(self, seconds: float) -> None:
        self.advance(max(0.0, float(seconds)))
