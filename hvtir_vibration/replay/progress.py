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

"""Progress of a long replay: a one-line bar on a terminal's stderr, nothing otherwise."""
from __future__ import annotations

import sys
from typing import Protocol, TextIO


class Progress(Protocol):

    def stage(self, label: str, total: float) -> None:
        """Start a stage of ``total`` units (messages, seconds of model time)."""
        ...

    def update(self, done: float) -> None:
        """``done`` of the stage's units are finished."""
        ...

    def finish(self) -> None:
        ...


class SilentProgress:
    """For logs, pipes and tests: says nothing."""

    def stage(self, label: str, total: float) -> None:
        pass

    def update(self, done: float) -> None:
        pass

    def finish(self) -> None:
        pass


class ProgressBar:
    """``label [#####.....]  42%`` redrawn in place with a carriage return."""

    def __init__(self, stream: TextIO, width: int = 30):
        self._stream = stream
        self._width = width
        self._label = ""
        self._total = 1.0
        self._drawn = -1

    def stage(self, label: str, total: float) -> None:
        self.finish()
        self._label, self._total = label, max(float(total), 1e-12)
        self.update(0.0)

    def update(self, done: float) -> None:
        percent = int(100 * min(max(done / self._total, 0.0), 1.0))
        if percent == self._drawn:
            return
        self._drawn = percent
        filled = percent * self._width // 100
        bar = "#" * filled + "." * (self._width - filled)
        self._stream.write(f"\r{self._label:<14} [{bar}] {percent:3d}%")
        self._stream.flush()

    def finish(self) -> None:
        if self._drawn >= 0:
            self._stream.write("\n")
            self._stream.flush()
        self._drawn = -1


def progress_for(stream: TextIO | None = None) -> Progress:
    """A bar when ``stream`` (default: the present sys.stderr) is a terminal, silence otherwise."""
    stream = stream or sys.stderr
    isatty = getattr(stream, "isatty", None)
    return ProgressBar(stream) if isatty is not None and isatty() else SilentProgress()
