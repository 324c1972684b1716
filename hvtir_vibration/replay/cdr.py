"""sensor_msgs/Imu in CDR, read and written in bulk with numpy.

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

import numpy as np

from hvtir_vibration import conversions
from hvtir_vibration.messages import IMU, WRENCH_STAMPED, rosbags_types, typestore

#: Encapsulation header of little-endian plain CDR (rosbags' and rclpy's default).
CDR_LE_HEADER = b"\x00\x01\x00\x00"
_HEADER = len(CDR_LE_HEADER)
#: Doubles between the end of header.frame_id (8-aligned) and linear_acceleration:
#: orientation (4), orientation_covariance (9), angular_velocity (3), its covariance (9).
_DOUBLES_BEFORE_ACCEL = 4 + 9 + 3 + 9
#: Doubles from linear_acceleration to the end: the vector (3) and its covariance (9).
_DOUBLES_FROM_ACCEL = 3 + 9


def _aligned_body(frame_id_bytes: int | np.ndarray) -> int | np.ndarray:
    """Offset (after the encapsulation header) of the first double after a std_msgs/Header.

    The header is stamp (int32 sec, uint32 nanosec), then frame_id as a uint32 length
    (NUL included) and its bytes; CDR aligns the next double to 8 bytes, counted from the
    first byte after the encapsulation header.
    """
    return -(-(12 + frame_id_bytes) // 8) * 8


def _imu_size(frame_id_bytes: np.ndarray) -> np.ndarray:
    """Bytes of a little-endian Imu message with the given frame_id lengths (NUL included)."""
    return _HEADER + _aligned_body(frame_id_bytes) + 8 * (_DOUBLES_BEFORE_ACCEL + _DOUBLES_FROM_ACCEL)


def _decode_generic(store, raw: bytes | memoryview) -> tuple[int, np.ndarray]:  # noqa: ANN001 - rosbags Typestore
    msg = store.deserialize_cdr(raw, IMU)
    a = msg.linear_acceleration
    return conversions.stamp_to_ns(msg.header.stamp), np.array([a.x, a.y, a.z], dtype=float)


def _u32(block: np.ndarray, offset: int, dtype: str) -> np.ndarray:
    return np.ascontiguousarray(block[:, offset:offset + 4]).view(dtype)[:, 0].astype(np.int64)


def _decode_block(block: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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


def decode_imu(raws: Sequence[bytes | memoryview]) -> tuple[np.ndarray, np.ndarray]:
    """(header stamps, ns int64 (K,), linear_acceleration m/s² (K, 3)) of serialised Imu messages.

    Values are returned as stored (NaN included); the caller decides what to skip.
    """
    store = typestore()
    stamps = np.empty(len(raws), dtype=np.int64)
    accel = np.empty((len(raws), 3))
    by_size: dict[int, list[int]] = {}
    for i, raw in enumerate(raws):
        by_size.setdefault(len(raw), []).append(i)
    for size, index in by_size.items():
        index = np.array(index)
        block = np.frombuffer(b"".join(raws[i] for i in index), dtype=np.uint8).reshape(index.size, size)
        fast_stamps, fast_accel, fast = _decode_block(block)
        if np.any(fast):
            first = int(index[fast][0])
            check_stamp, check_accel = _decode_generic(store, raws[first])
            if fast_stamps[0] != check_stamp or not np.array_equal(fast_accel[0], check_accel, equal_nan=True):
                fast[:] = False
        if np.any(fast):
            stamps[index[fast]], accel[index[fast]] = fast_stamps, fast_accel
        for i in index[~fast]:
            stamps[i], accel[i] = _decode_generic(store, raws[i])
    return stamps, accel


class StampedEncoder:
    """Serialises many messages of one type and frame_id that differ only in stamp and a few doubles.

    ``build(stamp_ns, values)`` makes one message the ordinary way; it is serialised once
    by rosbags as a template, and each message is that template with its stamp and
    ``values`` patched in at ``value_offset`` bytes after the 8-aligned end of
    header.frame_id.  The encoder checks itself against rosbags when it is made, so a
    wrong offset fails at once instead of writing wrong numbers.
    """

    def __init__(self, msgtype: str, build: Callable[[int, np.ndarray], object], value_offset: int, count: int):
        store = typestore()
        self.count = count
        template = bytes(store.serialize_cdr(build(0, np.zeros(count)), msgtype))
        (frame_id_bytes,) = struct.unpack_from("<I", template, _HEADER + 8)
        self._offset = _HEADER + _aligned_body(frame_id_bytes) + value_offset
        self._template = np.frombuffer(template, dtype=np.uint8)
        probe_ns, probe = 1_234_567_890_987_654_321, np.arange(1.0, count + 1.0) * -1.125
        expected = bytes(store.serialize_cdr(build(probe_ns, probe), msgtype))
        if self.encode(np.array([probe_ns]), probe[None, :])[0] != expected:
            raise AssertionError(f"{msgtype}: the patched template differs from rosbags' serialisation")

    def encode(self, stamp_ns: np.ndarray, values: np.ndarray) -> list[bytes]:
        """One serialised message per stamp (K,) ns, with ``values`` (K, count)."""
        stamp_ns = np.asarray(stamp_ns, dtype=np.int64)
        values = np.ascontiguousarray(values, dtype="<f8").reshape(stamp_ns.size, self.count)
        block = np.tile(self._template, (stamp_ns.size, 1))
        sec, nanosec = np.divmod(stamp_ns, conversions.NS_PER_S)
        block[:, _HEADER:_HEADER + 4] = sec.astype("<i4").view(np.uint8).reshape(-1, 4)
        block[:, _HEADER + 4:_HEADER + 8] = nanosec.astype("<u4").view(np.uint8).reshape(-1, 4)
        block[:, self._offset:self._offset + 8 * self.count] = values.view(np.uint8).reshape(stamp_ns.size, -1)
        return [row.tobytes() for row in block]


def imu_encoder(frame_id: str) -> StampedEncoder:
    """Imu messages of ``frame_id`` carrying a specific force (m/s², (K, 3)), as :func:`conversions.imu` builds them."""
    types = rosbags_types()
    return StampedEncoder(IMU, lambda ns, v: conversions.imu(types, ns, frame_id, v), 8 * _DOUBLES_BEFORE_ACCEL, 3)


def wrench_encoder(frame_id: str) -> StampedEncoder:
    """WrenchStamped messages of ``frame_id`` carrying a vertical force (N, (K, 1))."""
    types = rosbags_types()
    # force.x and force.y come first; the patched value is force.z.
    return StampedEncoder(
        WRENCH_STAMPED, lambda ns, v: conversions.contact_wrench(types, ns, frame_id, v[0]), 2 * 8, 1
    )
