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

"""The bulk Imu/WrenchStamped CDR codec against rosbags' own (de)serialiser."""
from __future__ import annotations

import numpy as np
import pytest

from hvtir_vibration import conversions
from hvtir_vibration.messages import IMU, WRENCH_STAMPED, rosbags_types, typestore
from hvtir_vibration.cdr import ImuDecoder, decode_imu, imu_encoder, wrench_encoder

STORE = typestore()
TYPES = rosbags_types()


def serialised_imu(ns: int, frame_id: str, accel: np.ndarray) -> bytes:
    return bytes(STORE.serialize_cdr(conversions.imu(TYPES, ns, frame_id, accel), IMU))


@pytest.mark.parametrize("frame_id", ["", "a", "imu", "gripper_imu_link", "x" * 8, "y" * 13])
def test_decode_matches_rosbags_for_every_frame_id_length(frame_id: str) -> None:
    rng = np.random.default_rng(1)
    stamps = 1_700_000_000_000_000_000 + rng.integers(0, 10**12, 20)
    accel = rng.normal(size=(20, 3))
    raws = [serialised_imu(int(ns), frame_id, a) for ns, a in zip(stamps, accel)]
    got_ns, got_accel = decode_imu(raws)
    for raw, ns, a in zip(raws, got_ns, got_accel):
        msg = STORE.deserialize_cdr(raw, IMU)
        assert ns == conversions.stamp_to_ns(msg.header.stamp)
        v = msg.linear_acceleration
        assert a.tolist() == [v.x, v.y, v.z]


def test_decode_mixed_layouts_keeps_message_order() -> None:
    frames = ["gripper_imu_link", "a", "line_e_imu_link", "", "gripper_imu_link"]
    accel = np.arange(15.0).reshape(5, 3)
    raws = [serialised_imu(10**9 * (i + 1), f, a) for i, (f, a) in enumerate(zip(frames, accel))]
    ns, got = decode_imu(raws)
    assert ns.tolist() == [10**9 * (i + 1) for i in range(5)]
    assert np.array_equal(got, accel)


def test_decode_big_endian_falls_back_to_rosbags() -> None:
    msg = conversions.imu(TYPES, 5 * 10**9 + 7, "imu", [1.0, -2.0, 9.5])
    raw = bytes(STORE.serialize_cdr(msg, IMU, little_endian=False))
    ns, accel = decode_imu([raw])
    assert ns.tolist() == [5 * 10**9 + 7]
    assert accel.tolist() == [[1.0, -2.0, 9.5]]


def test_decode_keeps_nan_for_the_caller_to_skip() -> None:
    ns, accel = decode_imu([serialised_imu(1, "imu", [np.nan, 0.0, 9.8])])
    assert np.isnan(accel[0, 0]) and accel[0, 2] == 9.8


def test_encoders_write_exactly_what_rosbags_writes() -> None:
    stamps = np.array([0, 1_700_000_000_123_456_789, 42])
    accel = np.array([[0.0, 0.0, 9.81], [0.1, -0.2, 10.3], [np.inf, 0.0, -1.0]])
    for raw, ns, a in zip(imu_encoder("line_f_imu_link").encode(stamps, accel), stamps, accel):
        assert raw == serialised_imu(int(ns), "line_f_imu_link", a)
    forces = np.array([[12.5], [-3.0], [0.0]])
    for raw, ns, f in zip(wrench_encoder("gripper_e").encode(stamps, forces), stamps, forces):
        expected = STORE.serialize_cdr(conversions.contact_wrench(TYPES, int(ns), "gripper_e", f[0]), WRENCH_STAMPED)
        assert raw == bytes(expected)


def test_decode_valid_leaves_out_and_counts_what_is_not_an_imu() -> None:
    good = imu_encoder("gripper_imu_link").encode(np.array([5, 6]), np.array([[0.0, 0.0, 9.81], [0.0, 0.0, 9.8]]))
    stamps, accel, bad = ImuDecoder().decode_valid([good[0], b"\x00\x01\x00\x00garbage", good[1], b""])
    assert bad == 2 and stamps.tolist() == [5, 6] and accel[:, 2].tolist() == [9.81, 9.8]
    assert ImuDecoder().decode_valid([b"x"])[2] == 1
