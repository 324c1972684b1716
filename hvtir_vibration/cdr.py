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

"""sensor_msgs/Imu and geometry_msgs/WrenchStamped in CDR, read and written in bulk with numpy.

A landing bag holds hundreds of thousands of Imu messages; rosbags' generic
``deserialize_cdr``/``serialize_cdr`` cost several microseconds each, more than the
whole model.  The fields replay needs (stamp and linear_acceleration) sit at fixed
offsets once the frame_id length is known, so messages of one layout are decoded as one
numpy array.  Anything else (big-endian CDR, a length that does not match the layout)
goes through rosbags, and the fast path checks itself against rosbags on the first
message of every batch, so a wrong offset can never pass unnoticed.
"""
from __future__ import annotations

import struct
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, TypeVar

import numpy as np
from rosbags.serde import SerdeError

from hvtir_vibration import conversions
from hvtir_vibration.arrays import BoolArray, ByteArray, FloatArray, IntArray
from hvtir_vibration.messages import IMU, VECTOR3_STAMPED, WRENCH_STAMPED, deserialized_imu, rosbags_types, typestore

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

#: What rosbags' ``deserialize_cdr`` raises on bytes that are not the message it was told:
#: SerdeError in recent releases; struct.error, IndexError or UnicodeDecodeError (a string
#: field cut mid-character) in older ones.  Anything else is a bug and keeps its traceback.
DESERIALISE_ERRORS: tuple[type[Exception], ...] = (SerdeError, struct.error, IndexError, UnicodeDecodeError)

#: Encapsulation header of little-endian plain CDR (rosbags' and rclpy's default).
CDR_LE_HEADER = b"\x00\x01\x00\x00"
_HEADER = len(CDR_LE_HEADER)
#: Doubles between the end of header.frame_id (8-aligned) and linear_acceleration:
#: orientation (4), orientation_covariance (9), angular_velocity (3), its covariance (9).
_DOUBLES_BEFORE_ACCEL = 4 + 9 + 3 + 9
#: Doubles from linear_acceleration to the end: the vector (3) and its covariance (9).
_DOUBLES_FROM_ACCEL = 3 + 9
#: One frame_id length (a template's) or one per message (a block's).
_Lengths = TypeVar("_Lengths", int, IntArray)


def _aligned_body(frame_id_bytes: _Lengths) -> _Lengths:
    """Offset (after the encapsulation header) of the first double after a std_msgs/Header.

    The header is stamp (int32 sec, uint32 nanosec), then frame_id as a uint32 length
    (NUL included) and its bytes; CDR aligns the next double to 8 bytes, counted from the
    first byte after the encapsulation header.
    """
    return -(-(12 + frame_id_bytes) // 8) * 8


def _imu_size(frame_id_bytes: IntArray) -> IntArray:
    """Bytes of a little-endian Imu message with the given frame_id lengths (NUL included)."""
    return _HEADER + _aligned_body(frame_id_bytes) + 8 * (_DOUBLES_BEFORE_ACCEL + _DOUBLES_FROM_ACCEL)


def _decode_generic(store: Typestore, raw: bytes | memoryview) -> tuple[int, FloatArray]:
    msg = deserialized_imu(store, raw)
    a = msg.linear_acceleration
    return conversions.stamp_to_ns(msg.header.stamp), np.array([a.x, a.y, a.z], dtype=float)


def _u32(block: ByteArray, offset: int, dtype: str) -> IntArray:
    return np.ascontiguousarray(block[:, offset:offset + 4]).view(dtype)[:, 0].astype(np.int64)


def _decode_block(block: ByteArray) -> tuple[IntArray, FloatArray, BoolArray]:
    """Stamps, accelerations and a mask of the rows of ``block`` (K, size) in the fast layout."""
    size = block.shape[1]
    if size < _HEADER + 12:
        return np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros(block.shape[0], dtype=bool)
    frame_id_bytes = _u32(block, _HEADER + 8, "<u4")
    fast = np.all(block[:, :_HEADER] == np.frombuffer(CDR_LE_HEADER, np.uint8), axis=1)
    fast &= _imu_size(frame_id_bytes) == size
    # Within one message size every fast row has the same frame_id length, hence one offset.
    offset = size - 8 * _DOUBLES_FROM_ACCEL
    rows = block[fast]
    stamps = _u32(rows, _HEADER, "<i4") * conversions.NS_PER_S + _u32(rows, _HEADER + 4, "<u4")
    accel = np.ascontiguousarray(rows[:, offset:offset + 24]).view("<f8").astype(float)
    return stamps, accel, fast


class ImuDecoder:
    """Decodes serialised Imu messages in bulk; see :func:`decode_imu`.

    The fast layout of each message size is checked against rosbags on the first message
    of that size this decoder sees (a stream keeps one size, so a live subscriber checks
    once); a message the check refuses, and every later one of that size, goes through rosbags.
    """

    def __init__(self) -> None:
        self._store = typestore()
        self._fast_sizes: dict[int, bool] = {}

    def decode(self, raws: Sequence[bytes | memoryview]) -> tuple[IntArray, FloatArray]:
        """(header stamps, ns int64 (K,), linear_acceleration m/s² (K, 3)) of ``raws``.

        Values are returned as stored (NaN included); the caller decides what to skip.
        """
        stamps = np.empty(len(raws), dtype=np.int64)
        accel = np.empty((len(raws), 3))
        by_size: dict[int, list[int]] = {}
        for i, raw in enumerate(raws):
            by_size.setdefault(len(raw), []).append(i)
        for size, members in by_size.items():
            index = np.array(members)
            block = np.frombuffer(b"".join(raws[i] for i in index), dtype=np.uint8).reshape(index.size, size)
            fast_stamps, fast_accel, fast = _decode_block(block)
            if np.any(fast) and not self._layout_checked(size, raws[int(index[fast][0])], fast_stamps, fast_accel):
                fast[:] = False
            if np.any(fast):
                stamps[index[fast]], accel[index[fast]] = fast_stamps, fast_accel
            for i in index[~fast]:
                stamps[i], accel[i] = _decode_generic(self._store, raws[i])
        return stamps, accel

    def decode_valid(self, raws: Sequence[bytes | memoryview]) -> tuple[IntArray, FloatArray, int]:
        """As :meth:`decode`, leaving out (and counting, third) the messages that are not an Imu's CDR.

        For a live subscriber: one bad message must not cost the batch, nor raise in a node.
        """
        try:
            stamps, accel = self.decode(raws)
            return stamps, accel, 0
        except DESERIALISE_ERRORS:
            decoded = []
            for raw in raws:
                try:
                    decoded.append(self.decode([raw]))
                except DESERIALISE_ERRORS:
                    pass
            if not decoded:
                return np.empty(0, dtype=np.int64), np.empty((0, 3)), len(raws)
            return (np.concatenate([s for s, _ in decoded]), np.vstack([a for _, a in decoded]),
                    len(raws) - len(decoded))

    def _layout_checked(self, size: int, raw: bytes | memoryview, stamps: IntArray, accel: FloatArray) -> bool:
        if size not in self._fast_sizes:
            check_stamp, check_accel = _decode_generic(self._store, raw)
            self._fast_sizes[size] = bool(
                stamps[0] == check_stamp and np.array_equal(accel[0], check_accel, equal_nan=True)
            )
        return self._fast_sizes[size]


def decode_imu(raws: Sequence[bytes | memoryview]) -> tuple[IntArray, FloatArray]:
    """(header stamps, ns int64 (K,), linear_acceleration m/s² (K, 3)) of serialised Imu messages.

    Values are returned as stored (NaN included); the caller decides what to skip.
    """
    return ImuDecoder().decode(raws)


class StampedEncoder:
    """Serialises many messages of one type and frame_id that differ only in stamp and a few doubles.

    ``build(stamp_ns, values)`` makes one message the ordinary way; it is serialised once
    by rosbags as a template, and each message is that template with its stamp and
    ``values`` patched in: ``fields`` lists (byte offset after the 8-aligned end of
    header.frame_id, the names of the doubles there) and ``values`` fills them in that
    order; :attr:`names` are the names of a sample's values.  The
    encoder checks itself against rosbags when it is made, so a wrong offset fails at once
    instead of writing wrong numbers.
    """

    def __init__(
        self, msgtype: str, build: Callable[[int, FloatArray], object], fields: Sequence[tuple[int, Sequence[str]]],
    ):
        store = typestore()
        self.names = tuple(name for _, names in fields for name in names)
        self.count = len(self.names)
        template = bytes(store.serialize_cdr(build(0, np.zeros(self.count)), msgtype))
        (frame_id_bytes,) = struct.unpack_from("<I", template, _HEADER + 8)
        body = _HEADER + _aligned_body(frame_id_bytes)
        self._spans = [(body + offset, body + offset + 8 * len(names)) for offset, names in fields]
        self._splits = np.cumsum([0] + [len(names) for _, names in fields])
        self._template = np.frombuffer(template, dtype=np.uint8)
        self.size = self._template.size
        probe_ns, probe = 1_234_567_890_987_654_321, np.arange(1.0, self.count + 1.0) * -1.125
        expected = bytes(store.serialize_cdr(build(probe_ns, probe), msgtype))
        if self.encode(np.array([probe_ns]), probe[None, :])[0] != expected:
            raise AssertionError(f"{msgtype}: the patched template differs from rosbags' serialisation")

    def encode(self, stamp_ns: IntArray, values: FloatArray) -> list[bytes]:
        """One serialised message per stamp (K,) ns, with ``values`` (K, count)."""
        stamp_ns = np.asarray(stamp_ns, dtype=np.int64)
        values = np.asarray(values, dtype="<f8").reshape(stamp_ns.size, self.count)
        block = np.empty((stamp_ns.size, self.size), dtype=np.uint8)
        block[:] = self._template
        sec, nanosec = np.divmod(stamp_ns, conversions.NS_PER_S)
        block[:, _HEADER:_HEADER + 4] = sec.astype("<i4").view(np.uint8).reshape(-1, 4)
        block[:, _HEADER + 4:_HEADER + 8] = nanosec.astype("<u4").view(np.uint8).reshape(-1, 4)
        for (start, end), first, last in zip(self._spans, self._splits[:-1], self._splits[1:]):
            block[:, start:end] = np.ascontiguousarray(values[:, first:last]).view(np.uint8)
        flat, size = block.tobytes(), self.size
        return [flat[i:i + size] for i in range(0, len(flat), size)]


#: Byte offsets after header.frame_id of Imu.angular_velocity and Imu.linear_acceleration.
_GYRO_OFFSET = 8 * (4 + 9)
_ACCEL_OFFSET = 8 * _DOUBLES_BEFORE_ACCEL


def _xyz(field: str) -> tuple[str, ...]:
    return tuple(f"{field}.{axis}" for axis in "xyz")


#: The names of an Imu's specific force and angular rate values, as its encoder and its batches name them.
ACCEL_FIELDS = _xyz("linear_acceleration")
GYRO_FIELDS = _xyz("angular_velocity")


def imu_encoder(
    frame_id: str, *, gyro: bool = False, accel_stddev_mps2: float = 0.0, gyro_stddev_rads: float = 0.0,
) -> StampedEncoder:
    """Imu messages of ``frame_id``, as :func:`conversions.imu` builds them.

    Values per message: the specific force (m/s², 3), then with ``gyro`` the angular rate
    (rad/s, 3); the covariances are the constant ones of the stddevs given.
    """
    types = rosbags_types()
    if gyro:
        return StampedEncoder(
            IMU,
            lambda ns, v: conversions.imu(types, ns, frame_id, v[:3], v[3:], accel_stddev_mps2, gyro_stddev_rads),
            [(_ACCEL_OFFSET, ACCEL_FIELDS), (_GYRO_OFFSET, GYRO_FIELDS)],
        )
    return StampedEncoder(
        IMU, lambda ns, v: conversions.imu(types, ns, frame_id, v, None, accel_stddev_mps2),
        [(_ACCEL_OFFSET, ACCEL_FIELDS)],
    )


def wrench_encoder(frame_id: str) -> StampedEncoder:
    """WrenchStamped messages of ``frame_id`` carrying a vertical force (N, (K, 1))."""
    types = rosbags_types()
    # force.x and force.y come first; the patched value is force.z.
    return StampedEncoder(
        WRENCH_STAMPED, lambda ns, v: conversions.contact_wrench(types, ns, frame_id, v[0]),
        [(2 * 8, ("force.z",))],
    )


def vector3_encoder(frame_id: str) -> StampedEncoder:
    """Vector3Stamped messages of ``frame_id``: three values per message (K, 3)."""
    types = rosbags_types()
    return StampedEncoder(
        VECTOR3_STAMPED, lambda ns, v: conversions.vector3_stamped(types, ns, frame_id, v), [(0, _xyz("vector"))]
    )
