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

"""Fixtures shared across the test files."""
from __future__ import annotations

import pytest


@pytest.fixture
def context():
    """An rclpy context of the test's own, in a DDS domain of its own, shut down after it (skips without rclpy)."""
    rclpy = pytest.importorskip("rclpy")
    from rclpy.context import Context
    from rclpy_harness import own_domain_id

    ctx = Context()
    rclpy.init(context=ctx, domain_id=own_domain_id())
    yield ctx
    rclpy.try_shutdown(context=ctx)


@pytest.fixture
def textbook_runs(monkeypatch):
    """Every run of the observer's textbook filter (``_TextbookRun``), in order, as the test steps it."""
    from hvtir_vibration.observe.kalman import ContactForceObserver

    runs = []
    textbook = ContactForceObserver._textbook_steps
    monkeypatch.setattr(ContactForceObserver, "_textbook_steps", lambda self, *a: runs.append(textbook(self, *a))
                        or runs[-1])
    return runs
