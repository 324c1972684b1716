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

"""Topic names shared by the live nodes and offline replay (documented in the README).

Every name is relative to the node namespace's root, so ``--ros-args -r __ns:=/robot1``
moves the whole suite, and each one can be remapped.
"""
from __future__ import annotations

from hvtir_vibration.model.config import ROTORS

#: sensor_msgs/JointState, one joint per rotor, velocity in rad/s.
ROTOR_COMMAND = "hvtir/rotors/command"
#: Joint names of the four rotors in the command, in the model's rotor order a..d.
ROTOR_JOINTS: tuple[str, ...] = tuple(f"rotor_{r}" for r in ROTORS)
#: Measured IMUs of the paper's rig: one at the gripper centre, two near the line coupling points.
MEASURED_SENSORS: tuple[str, ...] = ("gripper", "line_e", "line_f")
#: Default comparison pairs: measured sensor -> model prediction point.
DEFAULT_PAIRS: dict[str, str] = {"gripper": "gripper_e", "line_e": "line_e", "line_f": "line_f"}
DIAGNOSTICS = "/diagnostics"
#: tf2_msgs/TFMessage: each sensor frame on the link it is mounted on (latched, as tf2's static broadcaster).
TF_STATIC = "/tf_static"


def gripper_contact(gripper: str) -> str:
    """std_msgs/Bool: true while gripper ``gripper`` (e or f) holds the line."""
    return f"hvtir/gripper_{gripper}/engaged"


def predicted_imu(point: str) -> str:
    """sensor_msgs/Imu: the model's virtual IMU at ``point`` (gripper_e, line_e, body...)."""
    return f"hvtir/model/{point}/imu"


def contact_wrench(gripper: str) -> str:
    """geometry_msgs/WrenchStamped: the line's force on gripper ``gripper``."""
    return f"hvtir/model/contact_{gripper}/wrench"


def observer_wrench(gripper: str) -> str:
    """geometry_msgs/WrenchStamped: the observer's estimate of the line's force on gripper ``gripper``."""
    return f"hvtir/observer/contact_{gripper}/wrench"


def observer_imu(point: str) -> str:
    """sensor_msgs/Imu: the observer's estimate of what a virtual IMU at ``point`` reads (specific force,
    unfiltered), in the frame model_node's virtual IMU there uses."""
    return f"hvtir/observer/{point}/imu"


def observer_innovation(sensor: str) -> str:
    """geometry_msgs/Vector3Stamped: x the innovation of sensor ``sensor``'s vertical specific force (m/s²),
    y its normalised square (NIS), z its predicted 1 sigma (m/s²); in its point's :func:`mount_link`."""
    return f"hvtir/observer/{sensor}/innovation"


def measured_imu(sensor: str) -> str:
    """sensor_msgs/Imu from the MPU6050 named ``sensor`` (REP 145 data_raw)."""
    return f"hvtir/imu/{sensor}/data_raw"


def measured_temperature(sensor: str) -> str:
    return f"hvtir/imu/{sensor}/temperature"


def calibration_service(sensor: str) -> str:
    """std_srvs/Trigger: estimate the bias of sensor ``sensor`` at rest and save it."""
    return f"hvtir/imu/{sensor}/calibrate"


def comparison_metrics(pair: str) -> str:
    """std_msgs/Float64MultiArray: the comparator's metrics of ``pair``, labels in the layout."""
    return f"hvtir/comparator/{pair}/metrics"


def landing_metrics(pair: str) -> str:
    """std_msgs/Float64MultiArray: the comparator's summary of the last landing of ``pair`` (transient local)."""
    return f"hvtir/comparator/{pair}/landing"


def imu_frame(sensor: str) -> str:
    return f"{sensor}_imu_link"


def mount_link(point: str) -> str:
    """The link a sensor at model point ``point`` is mounted on: z up (REP 103), at the point."""
    return f"{point}_link"


def contact_frame(gripper: str) -> str:
    """frame_id of the contact wrench on gripper ``gripper``."""
    return mount_link(f"gripper_{gripper}")
