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

"""Which offered QoS a subscription of the suite can hear (DDS's request-offered rules)."""
import pytest

from hvtir_vibration.qos import COMMAND, LATCHED, SENSOR, QosSpec, unheard

BEST_EFFORT = QosSpec(10, reliable=False)
RELIABLE = QosSpec(10, reliable=True)
LATCHED_OFFER = QosSpec(1, reliable=True, transient_local=True)
BEST_EFFORT_LATCHED = QosSpec(1, reliable=False, transient_local=True)


@pytest.mark.parametrize("offered", [BEST_EFFORT, RELIABLE, LATCHED_OFFER, BEST_EFFORT_LATCHED])
def test_a_best_effort_volatile_subscription_hears_every_publisher(offered: QosSpec) -> None:
    assert unheard(SENSOR, offered) is None


def test_a_reliable_subscription_does_not_hear_a_best_effort_publisher() -> None:
    assert unheard(COMMAND, RELIABLE) is None and unheard(COMMAND, LATCHED_OFFER) is None
    assert unheard(COMMAND, BEST_EFFORT) == "it is best effort, the subscription reliable"


def test_a_latched_subscription_needs_a_reliable_transient_local_publisher() -> None:
    assert unheard(LATCHED, LATCHED_OFFER) is None
    assert unheard(LATCHED, RELIABLE) == "it is volatile, the subscription transient local"
    assert unheard(LATCHED, BEST_EFFORT) == (
        "it is best effort, the subscription reliable; it is volatile, the subscription transient local")
    assert unheard(LATCHED, BEST_EFFORT_LATCHED) == "it is best effort, the subscription reliable"
