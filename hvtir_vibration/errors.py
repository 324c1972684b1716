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

"""The project's user-facing error types.

Anything raised as an :class:`HvtirError` is bad input (a config, a bag, a parameter):
the command line prints its message on one line and exits non-zero, and nodes log it and
keep running.  Anything else is a bug and keeps its traceback.
"""


class HvtirError(Exception):
    """Bad input, with a message that names what is wrong."""


class ConfigError(HvtirError):
    """A model, sensor or node configuration is invalid."""
