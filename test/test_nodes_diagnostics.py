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

"""nodes.runtime.DiagnosticsPublisher on rclpy: a status that turns bad, and its recovery, reach the console."""
import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.node import Node  # noqa: E402

from hvtir_vibration.live.health import Level, Status  # noqa: E402
from hvtir_vibration.nodes.runtime import DiagnosticsPublisher  # noqa: E402

S = 1_000_000_000


def test_a_status_that_turns_bad_is_logged_once_and_its_recovery_too(context, capfd):
    node = Node("diag_probe", context=context)
    try:
        diagnostics = DiagnosticsPublisher(node)
        sensor = "diag_probe: gripper"
        for t_s, level, message in [(0, Level.STALE, "no samples yet"), (6, Level.OK, "streaming"),
                                    (7, Level.WARN, "260 samples lost since the last report"),
                                    (8, Level.WARN, "12 samples lost since the last report"),
                                    (9, Level.OK, "streaming"), (10, Level.ERROR, "sensor down: [Errno 5] EIO")]:
            diagnostics.publish(t_s * S, [Status(level, sensor, message)])  # one call site, every severity
    finally:
        node.destroy_node()
    lines = [line for line in capfd.readouterr().err.splitlines() if "[diag_probe]" in line]
    assert len(lines) == 3, lines
    assert lines[0].startswith("[WARN]") and lines[0].endswith("[diag_probe]: gripper: 260 samples lost since the "
                                                               "last report")
    assert lines[1].startswith("[INFO]") and lines[1].endswith("gripper: streaming")
    assert lines[2].startswith("[ERROR]") and lines[2].endswith("gripper: sensor down: [Errno 5] EIO")
