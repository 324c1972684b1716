"""The ROS-free core never imports rclpy: only hvtir_vibration.nodes may."""
import subprocess
import sys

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
