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

"""The ROS-free core never imports rclpy: only hvtir_vibration.nodes may."""
import subprocess
import sys

import pytest

CHECK = """
import importlib, pkgutil, sys
import hvtir_vibration
for module in pkgutil.walk_packages(hvtir_vibration.__path__, "hvtir_vibration."):
    if module.name == "hvtir_vibration.__main__" or module.name.startswith("hvtir_vibration.nodes"):
        continue
    importlib.import_module(module.name)
    loaded = sorted(m for m in sys.modules if m == "rclpy" or m.startswith("rclpy."))
    assert not loaded, f"{module.name} imports {loaded}"
print("checked")
"""


def test_no_core_module_imports_rclpy():
    # a fresh interpreter, so that a node test that imported rclpy cannot hide an import
    result = subprocess.run([sys.executable, "-c", CHECK], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.strip() == "checked"


def test_nodes_that_never_touch_i2c_import_without_smbus2():
    """model_node and comparator_node import the chip's settings (live.specs.imu_node), not a bus."""
    code = ("import sys; sys.modules['smbus2'] = None\n"
            "import hvtir_vibration.live.specs.imu_node, hvtir_vibration.live.specs.comparator_node, "
            "hvtir_vibration.mpu6050, hvtir_vibration.live.simulated_imu")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_the_i2c_constants_are_smbus2s():
    smbus2 = pytest.importorskip("smbus2.smbus2")
    from hvtir_vibration.mpu6050.link import I2C_M_RD, I2C_SMBUS_BLOCK_MAX

    assert (I2C_M_RD, I2C_SMBUS_BLOCK_MAX) == (smbus2.I2C_M_RD, smbus2.I2C_SMBUS_BLOCK_MAX)


@pytest.mark.parametrize("entry", [
    "import hvtir_vibration.nodes.model_node",  # as ros2 run's console script does (rclpy or not)
    "from hvtir_vibration import cli\ntry:\n    cli.main(['bringup', '--help'])\nexcept SystemExit:\n    pass",
])
def test_the_node_entry_points_limit_blas_to_one_thread_before_numpy_loads(entry):
    code = ("import os, sys\n"
            "for v in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS'): os.environ.pop(v, None)\n"
            "import hvtir_vibration.nodes as nodes\n"
            "sys.modules.pop('hvtir_vibration.nodes')\n"
            "os.environ.pop('OPENBLAS_NUM_THREADS')\n"
            "seen = []\n"
            "class Watch:\n"
            "    def find_spec(self, name, path=None, target=None):\n"
            "        if name == 'numpy': seen.append(os.environ.get('OPENBLAS_NUM_THREADS'))\n"
            "sys.meta_path.insert(0, Watch())\n"
            f"try:\n    exec({entry!r})\nexcept ImportError:\n    pass\n"  # no rclpy here: the node stops at it
            "import numpy\n"  # loaded by the entry already, or first now
            "assert seen[:1] == ['1'], seen\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
