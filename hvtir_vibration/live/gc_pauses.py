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

"""Short pauses for Python's garbage collector in a process that runs for hours.

A full collection walks every object the interpreter tracks, and holds the GIL meanwhile.
With rclpy, numpy, scipy, the rosbags typestore and the models loaded, bringup's process
held it 77 and 105 ms at 26 and 45 s into a run (a ``gc.callbacks`` log, 2026-12-18's
VM), long enough, beside bus 1's polls already 40-60 % into the FIFO's 170 ms, for a FIFO
to overflow at the same time in run after run; the simulated robot's process held it 46
ms.  Almost all of those objects are made at start-up and live as long as the process.
"""
from __future__ import annotations

import gc


def freeze_startup() -> None:
    """Collect the garbage start-up left, then keep the survivors out of every later collection.

    Call it once everything long-lived is made, before the loop starts.  After it, the same
    run's full collections took 0.9 ms.  What start-up made and later drops is never freed,
    which for a node's construction is little.
    """
    gc.collect()
    gc.freeze()
