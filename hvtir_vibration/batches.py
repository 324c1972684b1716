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

"""A stream's samples in batches: one ``std_msgs/Float64MultiArray`` per publish, in CDR.

A Python subscriber pays rclpy about 30 µs per message it takes, whatever the message
holds: six 1 kHz streams cost a node in its own process 0.2 of a core before it does any
work.  So every 1 kHz stream also goes out as ``<topic>/batch``, the samples of one
publish as a matrix, and the suite's own consumers take that, a message per tick or poll
instead of per sample.  The per-sample topic stays an ordinary ``sensor_msgs/Imu`` (or
``WrenchStamped``) for everyone else.

The matrix is row-major with one row per sample: ``layout.dim[0]`` is ``sample`` (its size
the sample count), ``layout.dim[1]`` lists the columns, ``stamp.sec``, ``stamp.nanosec``,
then the per-sample topic's fields (``linear_acceleration.x``...).  A stamp in two columns
is exact, as header stamps are; one float64 of ns since the epoch is not.  The frame_id is
the per-sample topic's.  ROS-free: CI tests the codec against rosbags' serialisation.
"""
from __future__ import annotations

import struct
from collections.abc import Sequence

import numpy as np

from hvtir_vibration.arrays import FloatArray, IntArray
from hvtir_vibration.cdr import CDR_LE_HEADER, DESERIALISE_ERRORS
from hvtir_vibration.conversions import NS_PER_S, MessageError
from hvtir_vibration.messages import FLOAT64_MULTI_ARRAY, deserialized_float64_multi_array, rosbags_types, typestore

#: The batch companion of a per-sample topic is this suffix after its resolved name.
BATCH_SUFFIX = "/batch"
SAMPLE_LABEL = "sample"
STAMP_COLUMNS = ("stamp.sec", "stamp.nanosec")

_ENCAPSULATION = len(CDR_LE_HEADER)


def batch_topic(topic: str) -> str:
    """The batch companion of the per-sample ``topic`` (resolved or relative alike)."""
    return topic + BATCH_SUFFIX


def _cdr_string(text: str) -> bytes:
    """A CDR string: its length with the NUL, the bytes, the NUL, padded to the next uint32."""
    raw = text.encode() + b"\x00"
    return struct.pack("<I", len(raw)) + raw + b"\x00" * (-len(raw) % 4)


class BatchEncoder:
    """Serialises the batches of a stream whose samples carry ``fields`` (their names, in order).

    The layout's labels are fixed, so a batch is a fixed prefix, the sizes and the data; the
    encoder checks itself against rosbags and :func:`decode_batch` when it is made.
    """

    def __init__(self, fields: Sequence[str]):
        self.fields = tuple(fields)
        self.columns = STAMP_COLUMNS + self.fields
        self._sample = _cdr_string(SAMPLE_LABEL)
        self._column = _cdr_string(",".join(self.columns))
        # dim count, dim[0] label, size, stride, dim[1] label, size, stride, data_offset, data count;
        # CDR aligns the doubles to 8 counting from after the encapsulation header
        body = 4 + len(self._sample) + 8 + len(self._column) + 8 + 4 + 4
        self._padding = b"\x00" * (-body % 8)
        self._check_against_rosbags()

    def encode(self, stamps_ns: IntArray, values: FloatArray) -> bytes:
        """One serialised batch of the samples at ``stamps_ns`` (K,) with ``values`` (K, len(fields))."""
        stamps_ns = np.asarray(stamps_ns, dtype=np.int64)
        count, width = stamps_ns.size, len(self.columns)
        matrix = np.empty((count, width), dtype="<f8")
        matrix[:, 0], matrix[:, 1] = np.divmod(stamps_ns, NS_PER_S)
        matrix[:, 2:] = np.asarray(values, dtype=float).reshape(count, width - 2)
        return b"".join((
            CDR_LE_HEADER, struct.pack("<I", 2),
            self._sample, struct.pack("<II", count, count * width),
            self._column, struct.pack("<II", width, width),
            struct.pack("<II", 0, count * width), self._padding if count else b"", matrix.tobytes(),
        ))

    def _check_against_rosbags(self) -> None:
        types = rosbags_types()
        stamps = np.array([1_766_000_000_123_456_789, 1_766_000_000_124_456_789])
        values = np.arange(2.0 * len(self.fields)).reshape(2, -1) * -1.125
        raw = self.encode(stamps, values)
        width = len(self.columns)
        dims = [types.MultiArrayDimension(label=SAMPLE_LABEL, size=2, stride=2 * width),
                types.MultiArrayDimension(label=",".join(self.columns), size=width, stride=width)]
        matrix = np.column_stack([[1_766_000_000] * 2, [123_456_789, 124_456_789], values]).ravel()
        expected = types.Float64MultiArray(layout=types.MultiArrayLayout(dim=dims, data_offset=0), data=matrix)
        if bytes(typestore().serialize_cdr(expected, FLOAT64_MULTI_ARRAY)) != raw:
            raise AssertionError(f"batch of {self.fields}: the encoding differs from rosbags' serialisation")
        decoded_stamps, decoded = decode_batch(raw, self.fields)
        if not (np.array_equal(decoded_stamps, stamps) and np.array_equal(decoded, values)):
            raise AssertionError(f"batch of {self.fields}: a batch does not decode to what was encoded")


def decode_batch(raw: bytes | memoryview, fields: Sequence[str]) -> tuple[IntArray, FloatArray]:
    """(stamps (K,) ns, the columns ``fields`` (K, len(fields))) of one serialised batch.

    A batch may carry more columns than asked for (a measured IMU's angular rate, say).  One
    that is not a batch, lacks a field or is broken raises :class:`MessageError` saying why.
    """
    raw = bytes(raw)
    try:
        labels, rows, data = _parse_le(raw) if raw[:_ENCAPSULATION] == CDR_LE_HEADER else _parse_generic(raw)
    except (struct.error, ValueError, UnicodeDecodeError) as exc:
        raise MessageError(f"batch: not a Float64MultiArray ({exc})") from None
    if len(labels) != 2 or labels[0] != SAMPLE_LABEL:
        raise MessageError(f"batch: layout {labels} is not ['{SAMPLE_LABEL}', <columns>]")
    columns = labels[1].split(",")
    missing = [f for f in (*STAMP_COLUMNS, *fields) if f not in columns]
    if missing:
        raise MessageError(f"batch: no column {', '.join(missing)} in {labels[1]!r}")
    if data.size != rows * len(columns):
        raise MessageError(f"batch: {data.size} values for {rows} samples of {len(columns)} columns")
    matrix = data.reshape(rows, len(columns))
    sec, nanosec = matrix[:, columns.index(STAMP_COLUMNS[0])], matrix[:, columns.index(STAMP_COLUMNS[1])]
    # sec - sec is 0, or NaN where sec is not finite: few numpy calls, which are most of a decode's cost
    if not ((sec - sec + nanosec) >= 0).all() or not (nanosec < NS_PER_S).all():
        raise MessageError("batch: a stamp is not a time (not finite, or nanosec outside [0, 1e9))")
    stamps = sec.astype(np.int64) * NS_PER_S + nanosec.astype(np.int64)
    first = columns.index(fields[0]) if fields else 0
    if columns[first:first + len(fields)] == list(fields):  # a view, as the streams' fields come in order
        return stamps, matrix[:, first:first + len(fields)]
    return stamps, matrix[:, [columns.index(f) for f in fields]]


def _parse_le(raw: bytes) -> tuple[list[str], int, FloatArray]:
    """Labels, rows and the data after data_offset of little-endian CDR, read in place."""
    (ndim,), offset = struct.unpack_from("<I", raw, _ENCAPSULATION), _ENCAPSULATION + 4
    labels: list[str] = []
    rows = 0  # the first dimension's size
    for _ in range(min(ndim, 8)):  # a batch has two; the bound keeps a garbage count from looping long
        (length,) = struct.unpack_from("<I", raw, offset)
        labels.append(raw[offset + 4:offset + 3 + length].decode())
        offset += 4 + length + (-length % 4)
        if len(labels) == 1:
            (rows,) = struct.unpack_from("<I", raw, offset)
        offset += 8
    data_offset, count = struct.unpack_from("<II", raw, offset)
    offset += 8
    if count:  # CDR aligns the doubles, and with none there is nothing to align (rosbags' empty batch)
        offset += -(offset - _ENCAPSULATION) % 8
    if len(raw) != offset + 8 * count or data_offset > count:
        raise ValueError(f"{len(raw)} bytes where the sizes give {offset + 8 * count}")
    data = np.frombuffer(raw, dtype="<f8", count=count, offset=offset)[data_offset:]
    return labels, rows, data


def _parse_generic(raw: bytes) -> tuple[list[str], int, FloatArray]:
    """Big-endian CDR: rosbags parses it."""
    try:
        msg = deserialized_float64_multi_array(typestore(), raw)
    except DESERIALISE_ERRORS as exc:
        raise ValueError(str(exc)) from None
    labels = [d.label for d in msg.layout.dim]
    rows = int(msg.layout.dim[0].size) if labels else 0
    return labels, rows, np.asarray(msg.data, dtype=np.float64)[msg.layout.data_offset:]
