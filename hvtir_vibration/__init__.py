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

"""HVTIR-line rigid-flexible coupled landing vibration.

Layout (data flows one way):

* ``model/``    config -> element list -> state space -> streaming predictions
* ``mpu6050/``  I2C driver, register-level emulator and sensor model -> samples
* ``compare/``  prediction + measurement -> error metrics
* ``replay/``   rosbag -> model + comparator -> report (an adapter at the edge)
* ``live/``     the nodes' logic without rclpy: parameters, stepping, pairing, health
* ``nodes/``    thin rclpy adapters over ``live/``; the only modules that import rclpy
"""

__version__ = "0.1.0"
