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
    """model_node and comparator_node import the chip's settings (live.specs), not a bus."""
    code = ("import sys; sys.modules['smbus2'] = None\n"
            "import hvtir_vibration.live.specs, hvtir_vibration.mpu6050, hvtir_vibration.live.simulated_imu")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_the_i2c_constants_are_smbus2s():
    smbus2 = pytest.importorskip("smbus2.smbus2")
    from hvtir_vibration.mpu6050.link import I2C_M_RD, I2C_SMBUS_BLOCK_MAX

    assert (I2C_M_RD, I2C_SMBUS_BLOCK_MAX) == (smbus2.I2C_M_RD, smbus2.I2C_SMBUS_BLOCK_MAX)
