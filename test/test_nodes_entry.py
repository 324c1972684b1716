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

"""A node's program as ``ros2 run`` starts it: rclpy's refusals in one line, Ctrl-C twice ends it cleanly."""
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.node import Node  # noqa: E402

from rclpy_harness import own_domain_id  # noqa: E402

MODEL_NODE = "import sys; from hvtir_vibration.nodes.entry import model_node; sys.exit(model_node())"


def _start(tmp_path: Path, *ros_args: str) -> tuple[subprocess.Popen[bytes], Path]:
    log = tmp_path / "node.log"  # a file, not a pipe: nothing blocks on a full pipe meanwhile
    process = subprocess.Popen([sys.executable, "-c", MODEL_NODE, "--ros-args", *ros_args],
                               stdout=log.open("w"), stderr=subprocess.STDOUT, start_new_session=True,
                               env={**os.environ, "ROS_DOMAIN_ID": str(own_domain_id())})
    return process, log


@pytest.mark.parametrize("ros_args", [["--params-file", "/nonexistent/model_node.yaml"],
                                      ["-p", "use_sim_time:=1"]], ids=["missing params file", "wrong type"])
def test_what_rclpy_refuses_at_the_start_is_one_error_line(tmp_path, ros_args):
    """rclpy.init's RCLError and a parameter of the wrong type for rclpy's own were tracebacks, exit 1."""
    process, log = _start(tmp_path, *ros_args)
    assert process.wait(timeout=60.0) == 2
    errors = [line for line in log.read_text().splitlines() if line.startswith("error: ")]
    assert len(errors) == 1 and "Traceback" not in log.read_text()


def test_a_second_ctrl_c_while_it_shuts_down_ends_it_cleanly():
    """It raised KeyboardInterrupt out of the clean-up: a traceback, and exit -2 (ros2 launch sends a
    node one more SIGINT when its stdin is no terminal, and every node 'died').  Here the first
    Ctrl-C is a timer's KeyboardInterrupt, the second comes while the node is destroyed."""
    from hvtir_vibration.nodes.runtime import spin

    class Interrupted(Node):

        def __init__(self) -> None:
            super().__init__("interrupted", context=None)
            self.create_timer(0.01, self._ctrl_c)

        def _ctrl_c(self) -> None:
            raise KeyboardInterrupt

        def destroy_node(self) -> None:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.1)  # where Python takes the signal
            super().destroy_node()

    try:
        assert spin(lambda: [Interrupted()], []) == 0
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)  # ignored from spin's clean-up on


def test_a_ctrl_c_while_the_nodes_are_built_is_no_error():
    """Ctrl-C shuts the context down from rclpy's signal handler; a node built after that gets
    RCLError 'context is not valid', which was taken for rclpy refusing the start: exit 2."""
    from hvtir_vibration.nodes.runtime import spin

    def built_after_ctrl_c() -> list[Node]:
        rclpy.shutdown()  # as rclpy's signal handler does
        return [Node("too_late")]

    try:
        assert spin(built_after_ctrl_c, []) == 0
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.mark.parametrize("shut_down", [True, False], ids=["context shut down just after", "no shutdown"])
def test_an_rclpy_error_while_the_context_is_being_shut_down_is_a_ctrl_c(shut_down):
    """rclpy's signal thread shuts the context down under the executor: a polled take failed with
    pybind11's "Unable to convert call argument '0'" while rclpy.ok() still said True, and bringup
    ended with a traceback, exit 1 (colcon test, the host busy).  The same error with the context
    left up is a bug, and is raised."""
    from hvtir_vibration.nodes.runtime import spin

    class Racing(Node):

        def __init__(self) -> None:
            super().__init__("racing", context=None)
            self.create_timer(0.01, self._take)

        def _take(self) -> None:
            if shut_down:
                threading.Timer(0.05, rclpy.shutdown).start()  # as rclpy's signal thread does, a moment later
            raise RuntimeError("Unable to convert call argument '0' to Python object")

    try:
        if shut_down:
            assert spin(lambda: [Racing()], []) == 0
        else:
            with pytest.raises(RuntimeError, match="Unable to convert"):
                spin(lambda: [Racing()], [])
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
