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

"""Topic names resolve as rcl resolves them."""
import pytest

from hvtir_vibration import names
from hvtir_vibration.errors import ConfigError


@pytest.mark.parametrize(("name", "namespace", "expected"), [
    ("hvtir/imu/gripper/data_raw", "/", "/hvtir/imu/gripper/data_raw"),
    ("hvtir/imu/gripper/data_raw", "/robot1", "/robot1/hvtir/imu/gripper/data_raw"),
    ("hvtir/imu/gripper/data_raw", "robot1/", "/robot1/hvtir/imu/gripper/data_raw"),
    ("hvtir/imu/gripper/data_raw", "", "/hvtir/imu/gripper/data_raw"),
    ("/diagnostics", "/robot1", "/diagnostics"),
])
def test_relative_names_resolve_in_the_namespace_absolute_ones_stay(name, namespace, expected):
    assert names.resolve(name, namespace) == expected


@pytest.mark.parametrize("name", ["", "~/imu", "{node}/imu", "hvtir//imu", "hvtir/imu/", "hvtir/1imu", "hvtir/im-u"])
def test_names_ros_refuses_are_refused(name):
    with pytest.raises(ConfigError):
        names.resolve(name)


def test_a_bag_name_without_its_slash_is_read_against_the_root():
    assert names.as_recorded("hvtir/rotors/command") == "/hvtir/rotors/command"
    assert names.as_recorded("/hvtir/rotors/command") == "/hvtir/rotors/command"


def test_candidates_are_the_same_name_in_another_namespace():
    available = ["/robot1/hvtir/imu/gripper/data_raw", "/robot2/hvtir/imu/gripper/data_raw",
                 "/robot1/hvtir/imu/line_e/data_raw", "/other/data_raw"]
    assert names.namespace_candidates("/hvtir/imu/gripper/data_raw", available) == available[:2]
    assert names.namespace_candidates("/hvtir/imu/body/data_raw", available) == []
