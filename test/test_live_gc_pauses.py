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

"""What start-up made stays out of later collections; its garbage is collected first."""
import gc
import weakref

from hvtir_vibration.live.gc_pauses import freeze_startup


class _Node:
    pass


def test_startup_objects_are_frozen_and_its_garbage_is_collected_first():
    kept = [_Node() for _ in range(1000)]
    cycle = _Node()
    cycle.itself = cycle  # garbage only a collection finds
    gone = weakref.ref(cycle)
    del cycle
    try:
        freeze_startup()
        assert gone() is None  # collected, not frozen
        assert gc.get_freeze_count() >= len(kept)
        tracked = {id(o) for o in gc.get_objects()}
        assert not any(id(o) in tracked for o in kept)  # out of every later collection's walk
    finally:
        gc.unfreeze()  # the rest of the test run collects as usual
