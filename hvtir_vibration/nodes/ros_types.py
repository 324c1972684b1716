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

"""The rclpy counterpart of ``messages.rosbags_types()``: the same fields, rclpy's classes."""
from __future__ import annotations

from functools import lru_cache

from hvtir_vibration.messages import MessageTypes


@lru_cache(maxsize=1)
def rclpy_types() -> MessageTypes:
    from builtin_interfaces.msg import Time
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import (
        Quaternion, Transform, TransformStamped, Vector3, Vector3Stamped, Wrench, WrenchStamped,
    )
    from sensor_msgs.msg import Imu, JointState, Temperature
    from std_msgs.msg import Bool, Float64MultiArray, Header, MultiArrayDimension, MultiArrayLayout
    from tf2_msgs.msg import TFMessage

    return MessageTypes(
        Time=Time, Header=Header, Vector3=Vector3, Quaternion=Quaternion, Wrench=Wrench, Imu=Imu,
        JointState=JointState, Temperature=Temperature, WrenchStamped=WrenchStamped, Bool=Bool,
        MultiArrayDimension=MultiArrayDimension, MultiArrayLayout=MultiArrayLayout,
        Float64MultiArray=Float64MultiArray, KeyValue=KeyValue, DiagnosticStatus=DiagnosticStatus,
        DiagnosticArray=DiagnosticArray, Transform=Transform, TransformStamped=TransformStamped,
        TFMessage=TFMessage, Vector3Stamped=Vector3Stamped,
        level_is_bytes=True,
        float_sequence_is_array=True,
    )
