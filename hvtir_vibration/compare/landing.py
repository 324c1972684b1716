"""Finding the landing in the rotor commands: the window the paper's Table 3 compares.

The landing is the rotors' deceleration: from the last command at hover speed to the
first with the rotors stopped.  :class:`LandingDetector` finds it command by command (the
live comparator) and :func:`deceleration_window` runs the same detector over a recorded
track (replay), so both compare the same window of the same run.
"""
from __future__ import annotations

import numpy as np

#: A command slower than this share of the reference speed leaves hover...
LEAVING_HOVER = 0.999
#: ... and one at or below this share of it has the rotors stopped.
STOPPED = 0.001


class LandingDetector:
    """Command by command: the deceleration window (t_start, t_stop) when the rotors stop.

    The reference is the fastest mean rotor speed since the start or the last landing (the
    hover).  The window opens at the last command before the mean speed falls below
    ``LEAVING_HOVER`` of it, closes at the first command at or below ``STOPPED`` of it, and
    is dropped if the speed comes back to hover first (a dip is no landing).  Times are in
    whatever unit the caller uses (s offline, ns of ROS time live).
    """

    def __init__(self) -> None:
        self._reference = 0.0
        self._previous: float | None = None
        self._start: float | None = None

    def on_command(self, t: float, speeds_rads: np.ndarray) -> tuple[float, float] | None:
        """The landing's window if this command ends one, else None."""
        mean = float(np.mean(speeds_rads))
        if self._start is None:
            self._reference = max(self._reference, mean)
            if self._previous is not None and mean < LEAVING_HOVER * self._reference:
                self._start = self._previous
        elif mean >= LEAVING_HOVER * self._reference:
            self._start = None
        self._previous = t
        if self._start is not None and mean <= STOPPED * self._reference:
            window = (self._start, t)
            self._start, self._reference = None, 0.0
            return window
        return None


def deceleration_window(time_s: np.ndarray, speeds_rads: np.ndarray) -> tuple[float, float] | None:
    """The first landing's deceleration (s) in recorded commands (K,) s, (K, 4) rad/s; None if the rotors never stop."""
    detector = LandingDetector()
    for t, speeds in zip(np.asarray(time_s, dtype=float).tolist(), np.asarray(speeds_rads, dtype=float)):
        window = detector.on_command(t, speeds)
        if window is not None:
            return window
    return None
