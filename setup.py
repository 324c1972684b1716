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

"""ament_python package that is also a plain pip-installable Python package.

On a ROS 2 machine ``colcon build`` installs the node executables under
``lib/hvtir_vibration`` (see setup.cfg) where ``ros2 run`` finds them.  Without ROS,
``pip install -e ".[test]"`` installs the ROS-free core, and ``hvtir_vibration COMMAND``
(or ``python -m hvtir_vibration COMMAND``) runs its commands.
"""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "hvtir_vibration"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", sorted(glob("config/*.yaml"))),
        (f"share/{PACKAGE}/config/params", sorted(glob("config/params/*.yaml"))),
        (f"share/{PACKAGE}/launch", sorted(glob("launch/*.launch.py"))),
    ],
    package_data={PACKAGE: ["py.typed"]},
    python_requires=">=3.10",
    install_requires=[
        "numpy>=1.24",
        "scipy>=1.10",
        "PyYAML>=6.0",
        "smbus2>=0.4",
        "rosbags>=0.11.6",  # the whole suite passes on 0.11.6; 0.11.5 drops a restarted publisher's connection
        # reads an mcap bag cut short (no summary or footer) as a stream: replay's salvage
        "mcap>=1.1",
    ],
    extras_require={
        # mypy checks the core as pyproject.toml configures it on 1.17.1, 2.4.1 and 2.5.0 (1.16 misses a type)
        "test": ["pytest>=7", "ruff>=0.4", "mypy>=1.17", "types-PyYAML>=6.0"],
        "plot": ["matplotlib>=3.6"],
        # fleet runs on Dask (replay --workers / --scheduler); the fleet tests pass on 2024.1.1 and 2026.11.0
        "fleet": ["dask[distributed]>=2024.1.1"],
    },
    zip_safe=True,
    maintainer="hvtir_vibration maintainers",
    maintainer_email="maintainers@users.noreply.github.com",
    description="HVTIR-line coupled landing vibration: model, MPU6050 driver, comparator, ROS 2 nodes",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            f"model_node = {PACKAGE}.nodes.entry:model_node",
            f"imu_node = {PACKAGE}.nodes.entry:imu_node",
            f"comparator_node = {PACKAGE}.nodes.entry:comparator_node",
            f"observer_node = {PACKAGE}.nodes.entry:observer_node",
            f"rotor_profile = {PACKAGE}.nodes.entry:rotor_profile",
            f"bringup = {PACKAGE}.nodes.entry:bringup",
            # the ROS-free command line (python -m hvtir_vibration): `hvtir_vibration replay BAG`
            f"{PACKAGE} = {PACKAGE}.cli:main",
        ],
    },
)
