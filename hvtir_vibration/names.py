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

"""ROS 2 topic names resolved as rcl resolves them, for replay's settings and the bags it reads.

A relative name (``hvtir/imu/gripper/data_raw``) lives in a namespace (default ``/``); an
absolute one (``/hvtir/...``) is taken as given.  ``ros2 bag record`` stores fully
qualified names; a bag written by other tools (rosbags, the shipped sample) may store them
relative, which rosbag2 reads against the root namespace, as here.  Private names (``~``)
and substitutions (``{node}``) belong to a node, which replay is not: they are refused.
"""
from __future__ import annotations

import re

from hvtir_vibration.errors import ConfigError

#: One token: letters, digits and underscores, not starting with a digit (rcl's rule).
_TOKEN = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def _check_tokens(name: str, what: str, original: str) -> None:
    tokens = name.strip("/").split("/")
    if name != "/" and (name.endswith("/") or "//" in name or not all(_TOKEN.match(t) for t in tokens)):
        raise ConfigError(
            f"{what} {original!r} is not a valid ROS 2 name: tokens of letters, digits and '_', "
            "not starting with a digit, separated by single '/'"
        )


def namespace(text: str) -> str:
    """A namespace, fully qualified: ``robot1`` and ``/robot1/`` give ``/robot1``; empty or ``/`` is the root."""
    stripped = text.strip()
    if stripped in ("", "/"):
        return "/"
    if "//" in stripped:  # as ROS refuses it; "//" alone was taken for the root, "//robot1" for /robot1
        raise ConfigError(f"namespace {text!r}: repeated '/' (the root is '/')")
    qualified = "/" + stripped.strip("/")
    _check_tokens(qualified, "namespace", text)
    return qualified


def resolve(name: str, in_namespace: str = "/") -> str:
    """The fully qualified name of topic ``name`` seen from ``in_namespace``."""
    if not name or name.startswith("~") or "{" in name:
        raise ConfigError(f"topic {name!r}: expected a relative or absolute topic name (no '~', no substitutions)")
    if name.startswith("/"):
        qualified = name
    else:
        ns = namespace(in_namespace)
        qualified = f"{ns.rstrip('/')}/{name}"
    _check_tokens(qualified, "topic", name)
    return qualified


def as_recorded(topic: str) -> str:
    """A bag's topic name, fully qualified (a relative one is read against the root, as rosbag2 does)."""
    return topic if topic.startswith("/") else "/" + topic


def namespace_candidates(wanted: str, available: list[str]) -> list[str]:
    """The names of ``available`` (fully qualified) that end as ``wanted`` does but sit in another namespace.

    ``/hvtir/imu/gripper/data_raw`` is wanted and the bag holds ``/robot1/hvtir/imu/gripper/data_raw``:
    the robot ran under ``--ros-args -r __ns:=/robot1``.  Tried from the longest tail of
    ``wanted`` down to its last two tokens, so that a lone ``data_raw`` does not match everything.
    """
    tokens = wanted.strip("/").split("/")
    for keep in range(len(tokens), 1, -1):
        tail = "/" + "/".join(tokens[-keep:])
        found = sorted(t for t in available if t != wanted and t.endswith(tail))
        if found:
            return found
    return []
