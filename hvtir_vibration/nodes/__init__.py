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

"""The rclpy layer: thin nodes over ``hvtir_vibration.live`` (the only package importing rclpy).

Importing it limits BLAS to one thread, unless the environment already says otherwise.
The nodes multiply small matrices every few milliseconds, where BLAS worker threads gain
nothing; waking and spinning beside the executor on a two-core machine they stalled a
10 000-sample correlation for ~20 ms.  The limit must be set before numpy loads its BLAS,
which is why it is here: every node entry point (``ros2 run``) imports this package before
any numerical module, and ``python -m hvtir_vibration bringup`` imports it first too.
"""
import os

for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")
