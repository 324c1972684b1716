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

"""A stream's batches as Float64MultiArray, against rosbags' own (de)serialiser."""
from __future__ import annotations

import numpy as np
import pytest

from hvtir_vibration.batches import STAMP_COLUMNS, BatchEncoder, batch_topic, decode_batch
from hvtir_vibration.cdr import imu_encoder, vector3_encoder, wrench_encoder
from hvtir_vibration.conversions import MessageError
from hvtir_vibration.messages import FLOAT64_MULTI_ARRAY, typestore

STORE = typestore()
ACCEL = tuple(f"linear_acceleration.{a}" for a in "xyz")
GYRO = tuple(f"angular_velocity.{a}" for a in "xyz")
RNG = np.random.default_rng(7)
# 1 kHz stamps of an epoch around the project's time, and one with a nanosec of 999 999 999
STAMPS = np.array([1_766_000_000_999_999_999, *(1_766_000_001_000_000_000 + 1_000_000 * np.arange(9))])


def test_the_batch_rosbags_reads_holds_every_sample_exactly() -> None:
    values = RNG.normal(size=(STAMPS.size, 6))
    raw = BatchEncoder(ACCEL + GYRO).encode(STAMPS, values)
    msg = STORE.deserialize_cdr(raw, FLOAT64_MULTI_ARRAY)
    assert [d.label for d in msg.layout.dim] == ["sample", ",".join(STAMP_COLUMNS + ACCEL + GYRO)]
    assert [d.size for d in msg.layout.dim] == [STAMPS.size, 8]
    matrix = msg.data.reshape(STAMPS.size, 8)
    np.testing.assert_array_equal(matrix[:, 0].astype(np.int64) * 10**9 + matrix[:, 1].astype(np.int64), STAMPS)
    np.testing.assert_array_equal(matrix[:, 2:], values)


def test_a_consumer_takes_the_columns_it_names_from_a_wider_batch() -> None:
    values = RNG.normal(size=(STAMPS.size, 6))
    stamps, accel = decode_batch(BatchEncoder(ACCEL + GYRO).encode(STAMPS, values), ACCEL)
    np.testing.assert_array_equal(stamps, STAMPS)
    np.testing.assert_array_equal(accel, values[:, :3])
    _, gyro = decode_batch(BatchEncoder(ACCEL + GYRO).encode(STAMPS, values), GYRO)
    np.testing.assert_array_equal(gyro, values[:, 3:])


def test_big_endian_batches_decode_through_rosbags() -> None:
    values = RNG.normal(size=(STAMPS.size, 3))
    msg = STORE.deserialize_cdr(BatchEncoder(ACCEL).encode(STAMPS, values), FLOAT64_MULTI_ARRAY)
    big = bytes(STORE.serialize_cdr(msg, FLOAT64_MULTI_ARRAY, little_endian=False))
    stamps, accel = decode_batch(big, ACCEL)
    np.testing.assert_array_equal(stamps, STAMPS)
    np.testing.assert_array_equal(accel, values)


@pytest.mark.parametrize("fields", [ACCEL, ("force.z",)], ids=["accel", "force"])
def test_an_empty_publish_is_an_empty_batch_as_rosbags_writes_it(fields: tuple[str, ...]) -> None:
    """With no doubles CDR has no padding before them: the encoder wrote 8 bytes of it, which rosbags
    refused, and the decoder refused rosbags' empty batch."""
    raw = BatchEncoder(fields).encode(np.empty(0, np.int64), np.empty((0, len(fields))))
    store = typestore()
    again = bytes(store.serialize_cdr(store.deserialize_cdr(raw, FLOAT64_MULTI_ARRAY), FLOAT64_MULTI_ARRAY))
    assert again == raw
    stamps, values = decode_batch(raw, fields)
    assert stamps.shape == (0,) and values.shape == (0, len(fields))


def test_the_encoders_name_what_their_batches_carry() -> None:
    assert imu_encoder("x").names == ACCEL
    assert imu_encoder("x", gyro=True).names == ACCEL + GYRO
    assert wrench_encoder("x").names == ("force.z",)
    assert vector3_encoder("x").names == tuple(f"vector.{a}" for a in "xyz")
    assert batch_topic("/robot1/hvtir/imu/gripper/data_raw") == "/robot1/hvtir/imu/gripper/data_raw/batch"


def _multiarray(labels: list[str], data: np.ndarray, rows: int) -> bytes:
    dim, layout = STORE.types["std_msgs/msg/MultiArrayDimension"], STORE.types["std_msgs/msg/MultiArrayLayout"]
    dims = [dim(label=label, size=rows if i == 0 else 0, stride=0) for i, label in enumerate(labels)]
    msg = STORE.types[FLOAT64_MULTI_ARRAY](layout=layout(dim=dims, data_offset=0), data=data)
    return bytes(STORE.serialize_cdr(msg, FLOAT64_MULTI_ARRAY))


@pytest.mark.parametrize(("raw", "says"), [
    (_multiarray(["sample", "stamp.sec,stamp.nanosec,force.z"], np.zeros(6), 2), "no column linear_acceleration.x"),
    (_multiarray(["metrics"], np.zeros(3), 3), "layout ['metrics'] is not"),
    (_multiarray(["sample", ",".join(STAMP_COLUMNS + ACCEL)], np.zeros(9), 2), "9 values for 2 samples"),
    (_multiarray(["sample", ",".join(STAMP_COLUMNS + ACCEL)], np.array([1.0, 2e9, 0, 0, 0]), 1), "not a time"),
    (_multiarray(["sample", ",".join(STAMP_COLUMNS + ACCEL)], np.array([np.nan, 0, 0, 0, 0]), 1), "not a time"),
    (BatchEncoder(ACCEL).encode(STAMPS, np.zeros((STAMPS.size, 3)))[:-5], "not a Float64MultiArray"),
    (b"\x00\x01\x00\x00\xff\xff", "not a Float64MultiArray"),
    (b"\x00\x00\x00\x00\xff\xff", "not a Float64MultiArray"),
])
def test_what_is_not_this_streams_batch_is_refused_saying_why(raw: bytes, says: str) -> None:
    with pytest.raises(MessageError, match="^batch: ") as refused:
        decode_batch(raw, ACCEL)
    assert says in str(refused.value)
