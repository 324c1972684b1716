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

"""Reading recorded topics from, and writing results to, rosbag2 bags (sqlite3 or mcap).

Everything goes through ``rosbags`` with the pinned Jazzy typestore.  Whatever can go
wrong with a bag (missing, corrupt, truncated, empty, a topic missing or of another type,
stamps that go backwards) is a :class:`BagError` naming the bag and the topic.  Messages
that cannot be used (NaN, a missing joint) are skipped and counted, never used.
"""
from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import yaml

from hvtir_vibration import conversions, names
from hvtir_vibration.arrays import FloatArray, IntArray
from hvtir_vibration.qos import QosSpec
from hvtir_vibration.topics import TF_STATIC
from hvtir_vibration.messages import (
    IMU,
    JOINT_STATE,
    TF_MESSAGE,
    deserialized_imu,
    deserialized_joint_state,
    deserialized_tf_message,
    typestore,
)
from hvtir_vibration.cdr import DESERIALISE_ERRORS, decode_imu
from hvtir_vibration.replay.errors import BagError
from hvtir_vibration.replay.salvage import Cut, SalvagedMcap, SalvagedSplit, SkippedChunk, split_files, storage_file

if TYPE_CHECKING:
    from rosbags.interfaces import Connection, Qos

#: Messages decoded per batch: bounds the memory of raw bytes held at once.
_BATCH = 8192


@dataclass(frozen=True)
class ImuRecord:
    """Accelerometer samples of one Imu topic, in bag order, non-finite ones removed."""

    topic: str
    stamp_ns: IntArray  # (K,) int64, header stamps
    accel_mps2: FloatArray  # (K, 3) linear_acceleration, sensor frame
    skipped: int  # messages left out: linear_acceleration not finite, or past conversions.MAX_ACCEL_MPS2
    frame_id: str = ""  # the sensor frame, as the first message names it
    #: why the topic gives no sample at all ("": it has some): a dead sensor, which leaves the others compared
    unusable: str = ""

    def __len__(self) -> int:
        return int(self.stamp_ns.size)


@dataclass(frozen=True)
class CommandRecord:
    """Rotor commands of one JointState topic, in bag order, unusable ones removed."""

    topic: str
    stamp_ns: IntArray  # (K,) int64, header stamps
    speeds_rads: FloatArray  # (K, 4) rad/s, rotor order of ``joints``
    skipped: int  # messages left out: a joint missing, velocity not finite or negative
    first_skip_reason: str | None  # why the first skipped message was left out

    def __len__(self) -> int:
        return int(self.stamp_ns.size)


def _check_order(path: Path, topic: str, stamp_ns: IntArray, *, strict: bool) -> None:
    steps = np.diff(stamp_ns)
    bad = steps <= 0 if strict else steps < 0
    if np.any(bad):
        i = int(np.argmax(bad)) + 1
        what = "goes backwards or repeats" if strict else "goes backwards"
        raise BagError(
            f"{path}: topic {topic!r}: header stamp of message {i + 1} ({_seconds(stamp_ns[i])} s) {what} "
            f"after {_seconds(stamp_ns[i - 1])} s"
        )
    if not strict and stamp_ns.size > 1 and stamp_ns[-1] == stamp_ns[0]:
        raise BagError(f"{path}: topic {topic!r}: every message has the header stamp {_seconds(stamp_ns[0])} s: "
                       "its publisher does not stamp them")


def _compressed_parts(path: Path) -> list[str]:
    """The storage files of bag folder ``path`` compressed file by file (``ros2 bag record
    --compression-mode file``) and not beside their decompressed selves."""
    if not path.is_dir():
        return []
    return sorted(f.name for f in path.iterdir()
                  if f.name.endswith((".mcap.zstd", ".db3.zstd")) and not f.with_suffix("").exists())


def _metadata_readable(path: Path) -> bool:
    """Whether bag folder ``path`` has a metadata.yaml that reads as rosbag2's."""
    try:
        document = yaml.safe_load((path / "metadata.yaml").read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return False
    return isinstance(document, dict) and isinstance(document.get("rosbag2_bagfile_information"), dict)


def _seconds(ns: int) -> str:
    """A stamp (ns) as seconds, exactly: as a float of seconds, 1.7e9 s lost its last digits."""
    sign, whole, fraction = "-" if ns < 0 else "", *divmod(abs(int(ns)), conversions.NS_PER_S)
    return f"{sign}{whole}.{fraction:09d}"


class BagReader:
    """An open rosbag2 bag: a directory with metadata.yaml, or a bare .mcap or .db3 file.

    An mcap cut short (no summary or footer: the power failed while recording) is read as a
    stream up to the cut (``salvage``); ``cut`` then says what was read, else it is None.
    """

    def __init__(self, path: str | Path):
        from rosbags.rosbag2 import Reader

        self.path = Path(path)
        if not self.path.exists():
            raise BagError(f"bag {self.path} does not exist")
        self._reader = None
        self._salvaged: SalvagedMcap | SalvagedSplit | None = None
        #: files of a split bag read in order because its metadata.yaml is missing (0: not such a bag)
        self.split_without_metadata = 0
        #: messages the skipped chunks held, where the bag's summary tells (None: it does not)
        self.messages_lost: int | None = None
        try:
            self._reader = Reader(self.path)
            self._reader.open()
        except Exception as exc:  # noqa: BLE001 - rosbags' reader and its storage libraries (zstd, lz4, sqlite,
            # YAML: which ones depends on the rosbags version) raise many types on bytes that are not a bag
            self._reader = None
            self._salvaged = self._salvage(exc)
        self.metadata_ignored = (self._reader is not None and self._reader.path != self.path) or bool(
            self.split_without_metadata)
        if self._reader is not None:
            self.topics: dict[str, str] = {c.topic: c.msgtype for c in self._reader.connections}
        else:
            self.topics = dict(self._salvaged.topics)  # type: ignore[union-attr]  # no reader: _salvage's
        self._mounts: conversions.Mounts | None = None
        if not self.topics or self.message_count == 0:
            self.close()
            raise BagError(f"bag {self.path} holds no messages")

    def _salvage(self, error: Exception) -> SalvagedMcap | SalvagedSplit | None:
        """What to read when rosbags refuses the bag: its one storage file alone (a ``metadata.yaml``
        missing or stale), the files of a split bag in order, else an mcap cut short as a stream;
        else the refusal."""
        from rosbags.rosbag2 import Reader

        refused = f"cannot read bag {self.path}: it is corrupt, truncated or not a rosbag2 bag ({error})"
        compressed = _compressed_parts(self.path)
        if compressed and _metadata_readable(self.path):  # rosbags read it and failed on a part: a cut or a bad one
            raise BagError(f"{refused}; its parts are compressed file by file ({', '.join(compressed)}), and a "
                           "compressed part cut short or damaged cannot be read up to the damage") from None
        if compressed:  # what is left would be read alone, the recording's earlier parts ignored
            raise BagError(f"{self.path} holds parts compressed file by file ({', '.join(compressed)}) and no "
                           "readable metadata.yaml, without which they cannot be read in order: decompress them "
                           "beside it (zstd -d) and replay again") from None
        file = storage_file(self.path)
        if file is not None and file != self.path:
            try:
                self._reader = Reader(file)
                self._reader.open()
                return None
            except Exception:  # noqa: BLE001 - as in __init__; the mcap stream is tried next
                self._reader = None
        split = split_files(self.path)
        if split:
            salvaged_split = SalvagedSplit(split)
            if salvaged_split.message_count == 0:
                raise BagError(refused) from None
            self.split_without_metadata = len(split)
            return salvaged_split
        if file is None and self.path.is_dir():
            stored = sorted(f.name for f in self.path.iterdir() if f.suffix in (".mcap", ".db3"))
            if split_files(self.path, ".db3") and all(name.endswith(".db3") for name in stored):
                raise BagError(f"{self.path} holds {len(stored)} sqlite3 files ({', '.join(stored)}) and no readable "
                               "metadata.yaml, without which a split sqlite3 recording is not read: `ros2 bag "
                               "reindex` writes it again") from None
            if len(stored) > 1:
                raise BagError(f"{self.path} holds {len(stored)} storage files ({', '.join(stored)}) that are not the "
                               f"parts of one split recording (<bag>_<n>.mcap): replay each file on its own") from None
        if file is None or file.suffix != ".mcap":
            raise BagError(refused) from None
        salvaged = SalvagedMcap(file)
        if salvaged.message_count == 0:
            raise BagError(refused) from None
        return salvaged

    @property
    def cut(self) -> Cut | None:
        """What a cut-short bag still held (None for a whole bag)."""
        if self._salvaged is None or (isinstance(self._salvaged, SalvagedMcap) and self._salvaged.complete):
            return None
        return self._salvaged.cut

    @property
    def skipped_chunks(self) -> tuple[SkippedChunk, ...]:
        """Damaged chunks of an mcap left out, the chunks after them read (none for a bag read whole)."""
        return tuple(self._salvaged.skipped) if self._salvaged is not None else ()

    @property
    def message_count(self) -> int:
        if self._salvaged is not None:
            return self._salvaged.message_count
        return int(self._reader.message_count)  # type: ignore[union-attr]  # a reader, or else salvaged

    def close(self) -> None:
        if self._reader is not None and self._reader.is_open:
            self._reader.close()

    def __enter__(self) -> BagReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _recorded_name(self, topic: str) -> str | None:
        """The bag's own name of ``topic`` (fully qualified, or relative to the root), None if absent."""
        wanted = names.as_recorded(topic)
        return next((t for t in self.topics if names.as_recorded(t) == wanted), None)

    def has(self, topic: str, msgtype: str) -> bool:
        """Whether ``topic`` (fully qualified, or relative to the root) is in the bag with type ``msgtype``."""
        recorded = self._recorded_name(topic)
        return recorded is not None and self.topics[recorded] == msgtype

    def require(self, topic: str, msgtype: str) -> str:
        """The bag's own name of ``topic`` (fully qualified, as ``names.resolve`` gives it), which must
        hold ``msgtype``; else :class:`BagError`, naming any candidates in another namespace."""
        recorded = self._recorded_name(topic)
        if recorded is None:
            qualified = sorted(names.as_recorded(t) for t in self.topics)
            candidates = names.namespace_candidates(names.as_recorded(topic), qualified)
            hint = (f"; it is in the bag under another namespace: {', '.join(candidates)} "
                    "(give --namespace, or the topic in full)") if candidates else ""
            listing = ", ".join(f"{t} [{m}]" for t, m in sorted(self.topics.items()))
            raise BagError(f"{self.path}: topic {topic!r} ({msgtype}) is not in the bag{hint}; it has {listing}")
        if self.topics[recorded] != msgtype:
            raise BagError(f"{self.path}: topic {topic!r} has type {self.topics[recorded]}, expected {msgtype}")
        return recorded

    def read(
        self,
        imu_topics: Sequence[str],
        command_topic: str,
        joints: Sequence[str],
        on_message: Callable[[int], None] | None = None,
        max_speed_rads: float = math.inf,
    ) -> tuple[dict[str, ImuRecord], CommandRecord]:
        """All samples of ``imu_topics`` (sensor_msgs/Imu) and ``command_topic`` (JointState), in one pass;
        a command past ``max_speed_rads`` (the model's ``rotors.max_speed``) is skipped and counted.

        Topics are named fully qualified or relative to the root (``require``); the records are
        keyed by the names asked for.

        ``on_message(count)`` is told how many messages have been read so far (progress).
        """
        try:
            return self._read(imu_topics, command_topic, joints, on_message, max_speed_rads)
        except BagError:
            # rosbags stops at a damaged chunk of an mcap whose summary is whole: read it again as a
            # stream, which leaves that chunk out (``skipped_chunks``) and reads every later one
            # (in a split bag, every later file too)
            if self._salvaged is not None:
                raise
            file, split = storage_file(self.path), split_files(self.path)
            salvaged: SalvagedMcap | SalvagedSplit
            if split:
                salvaged = SalvagedSplit(split, finished=True)
            elif file is not None and file.suffix == ".mcap":
                salvaged = SalvagedMcap(file)
            else:
                raise
            if not salvaged.skipped:
                raise
            self.messages_lost = self.message_count - salvaged.message_count  # the summary's count, then what is left
            self._salvaged = salvaged
            return self._read(imu_topics, command_topic, joints, on_message, max_speed_rads)

    def _read(
        self, imu_topics: Sequence[str], command_topic: str, joints: Sequence[str],
        on_message: Callable[[int], None] | None, max_speed_rads: float,
    ) -> tuple[dict[str, ImuRecord], CommandRecord]:
        recorded = {self.require(topic, IMU): topic for topic in imu_topics}
        recorded_command = self.require(command_topic, JOINT_STATE)
        recorded_tf = self._tf_static_topic()
        per_topic = Counter(c.topic for c in self._connections())
        imus = {asked: _ImuCollector(self.path, asked, merged=per_topic[rec] > 1) for rec, asked in recorded.items()}
        commands = _CommandCollector(self.path, command_topic, joints, max_speed_rads)
        mounts: conversions.Mounts = {}
        count = 0
        wanted = [*recorded, recorded_command, *([recorded_tf] if recorded_tf else [])]
        for count, (topic, raw) in enumerate(self._raw_messages(wanted), 1):
            if topic == recorded_command:
                commands.add(raw)
            elif topic == recorded_tf:
                mounts.update(self._mounts_of(raw))
            else:
                imus[recorded[topic]].add(raw)
            if on_message is not None and count % _BATCH == 0:
                on_message(count)
        if on_message is not None:
            on_message(count)
        self._mounts = mounts  # in the same pass: a second one decompresses every chunk again
        return {topic: collector.record() for topic, collector in imus.items()}, commands.record()

    def sensor_mounts(self) -> conversions.Mounts:
        """Sensor frame -> its mount, from the bag's /tf_static (empty if it has none); the latest wins.

        Taken in :meth:`read`'s pass when that ran, else in a pass of its own.
        """
        if self._mounts is None:
            recorded = self._tf_static_topic()
            self._mounts = {}
            for _, raw in self._raw_messages([recorded] if recorded else []):
                self._mounts.update(self._mounts_of(raw))
        return dict(self._mounts)

    def _tf_static_topic(self) -> str | None:
        return self._recorded_name(TF_STATIC) if self.has(TF_STATIC, TF_MESSAGE) else None

    def _mounts_of(self, raw: bytes) -> conversions.Mounts:
        try:
            return conversions.sensor_mounts(deserialized_tf_message(typestore(), raw))
        except DESERIALISE_ERRORS as exc:
            raise BagError(
                f"{self.path}: a /tf_static message cannot be deserialised, the bag is corrupt ({exc})") from None

    def _connections(self) -> list[Connection]:
        """The bag's connections (a salvaged stream has one per topic)."""
        if self._reader is None:
            return []
        return list(self._reader.connections)

    def _raw_messages(self, topics: Sequence[str]) -> Iterator[tuple[str, bytes]]:
        if self._salvaged is not None:
            yield from self._salvaged.messages(topics)
            return
        assert self._reader is not None
        wanted = [c for c in self._reader.connections if c.topic in topics]
        # Only rosbags' own reading runs inside this try (the caller's loop body does not).
        try:
            for connection, _, raw in self._reader.messages(connections=wanted):
                yield connection.topic, raw
        except Exception as exc:  # noqa: BLE001 - as in __init__: only rosbags' reading runs in this try
            raise BagError(f"cannot read bag {self.path}: it is corrupt or truncated ({exc})") from None


class _ImuCollector:
    """Decodes Imu messages in batches into growing stamp/acceleration arrays.

    ``merged``: the topic has several connections (a publisher that restarted), whose
    messages a reader need not interleave in time: they are put in stamp order.
    """

    def __init__(self, path: Path, topic: str, *, merged: bool = False):
        self._path, self._topic = path, topic
        self._merged = merged
        self._pending: list[bytes] = []
        self._stamps: list[IntArray] = []
        self._accel: list[FloatArray] = []
        self._frame_id: str | None = None

    def add(self, raw: bytes) -> None:
        if self._frame_id is None:
            try:
                self._frame_id = str(deserialized_imu(typestore(), raw).header.frame_id)
            except DESERIALISE_ERRORS as exc:
                raise BagError(
                    f"{self._path}: topic {self._topic!r}: an Imu message cannot be deserialised, "
                    f"the bag is corrupt ({exc})"
                ) from None
        self._pending.append(raw)
        if len(self._pending) >= _BATCH:
            self._flush()

    def _flush(self) -> None:
        if self._pending:
            try:
                stamps, accel = decode_imu(self._pending)
            except DESERIALISE_ERRORS as exc:  # rosbags' deserialiser on bytes that are not an Imu
                raise BagError(
                    f"{self._path}: topic {self._topic!r}: an Imu message cannot be deserialised, "
                    f"the bag is corrupt ({exc})"
                ) from None
            self._stamps.append(stamps)
            self._accel.append(accel)
            self._pending = []

    def record(self) -> ImuRecord:
        path, topic = self._path, self._topic
        self._flush()
        if not self._stamps:
            return _unusable(topic, f"{path}: topic {topic!r} has no messages", 0)
        stamps = np.concatenate(self._stamps)
        accel = np.vstack(self._accel)
        if self._merged:
            order = np.argsort(stamps, kind="stable")
            stamps, accel = stamps[order], accel[order]
        finite = conversions.readings(accel)  # a damaged message is skipped as a NaN is
        _check_order(path, topic, stamps, strict=True)
        if not np.any(finite):
            return _unusable(topic, f"{path}: topic {topic!r}: no message has a finite linear_acceleration "
                             f"within ±{conversions.MAX_ACCEL_MPS2:g} m/s^2", len(stamps), self._frame_id or "")
        return ImuRecord(topic, stamps[finite], accel[finite], int(np.count_nonzero(~finite)), self._frame_id or "")


def _unusable(topic: str, reason: str, skipped: int, frame_id: str = "") -> ImuRecord:
    return ImuRecord(topic, np.zeros(0, dtype=np.int64), np.zeros((0, 3)), skipped, frame_id, reason)


class _CommandCollector:
    """Rotor speeds of JointState messages (few: ~100 Hz), through rosbags' deserialiser."""

    def __init__(self, path: Path, topic: str, joints: Sequence[str], max_speed_rads: float):
        self._path, self._topic = path, topic
        self._joints = tuple(joints)
        self._max_speed_rads = max_speed_rads
        self._stamps: list[int] = []
        self._speeds: list[FloatArray] = []
        self._skipped = 0
        self._first_reason: str | None = None
        self._store = typestore()

    def add(self, raw: bytes) -> None:
        try:
            msg = deserialized_joint_state(self._store, raw)
        except DESERIALISE_ERRORS as exc:  # rosbags' deserialiser on bytes that are not a JointState
            raise BagError(
                f"{self._path}: topic {self._topic!r}: a JointState message cannot be deserialised, "
                f"the bag is corrupt ({exc})"
            ) from None
        try:
            speeds = conversions.rotor_speeds(msg, self._joints, self._max_speed_rads)
        except conversions.MessageError as exc:
            self._skipped += 1
            self._first_reason = self._first_reason or str(exc)
            return
        self._stamps.append(conversions.stamp_to_ns(msg.header.stamp))
        self._speeds.append(speeds)

    def record(self) -> CommandRecord:
        path, topic = self._path, self._topic
        if not self._stamps:
            why = f" usable ({self._skipped} skipped: {self._first_reason})" if self._skipped else ""
            raise BagError(f"{path}: topic {topic!r} has no messages{why}")
        stamps = np.array(self._stamps, dtype=np.int64)
        _check_order(path, topic, stamps, strict=False)
        return CommandRecord(topic, stamps, np.vstack(self._speeds), self._skipped, self._first_reason)


#: rmw's infinite duration as rosbag2 (Jazzy) writes it in offered_qos_profiles.
_INFINITE = (9223372036, 854775807)


def _offered(spec: QosSpec) -> Qos:
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    infinite = QosTime(*_INFINITE)
    return Qos(QosHistory.KEEP_LAST, spec.depth,
               QosReliability.RELIABLE if spec.reliable else QosReliability.BEST_EFFORT,
               QosDurability.TRANSIENT_LOCAL if spec.transient_local else QosDurability.VOLATILE,
               infinite, infinite, QosLiveliness.AUTOMATIC, infinite, False)


class BagWriter:
    """Writes a new mcap rosbag2 bag (version 9, the Jazzy default) directory at ``path``.

    ``compress`` stores chunks zstd-compressed (MCAP's own chunk compression).  Messages
    are written with their stamps as log times and nothing from the wall clock, so the
    same messages give the same bytes.  Each topic offers the QoS its live publisher
    offers, and the metadata says ``ros_distro: jazzy`` (rosbags writes "rosbags"): the
    bag holds Jazzy's message types and type hashes, as ``ros2 bag record`` there writes it.
    """

    def __init__(self, path: str | Path, *, compress: bool = False, custom_data: Mapping[str, str] | None = None):
        from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
        from rosbags.rosbag2.enums import CompressionFormat, CompressionMode

        self.path = Path(path)
        self._store = typestore()
        try:
            self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
            if compress:
                self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
            for key, value in (custom_data or {}).items():
                self._writer.set_custom_data(key, value)
            self._writer.open()
        except (WriterError, OSError) as exc:
            raise BagError(f"cannot write bag {self.path}: {exc}") from None
        self._connections: dict[str, Connection] = {}

    def add_topic(self, topic: str, msgtype: str, offered: QosSpec) -> None:
        self._connections[topic] = self._writer.add_connection(topic, msgtype, typestore=self._store,
                                                               offered_qos_profiles=[_offered(offered)])

    def write(self, topic: str, stamp_ns: int, msg: object, msgtype: str) -> None:
        self.write_raw(topic, stamp_ns, bytes(self._store.serialize_cdr(msg, msgtype)))

    def write_raw(self, topic: str, stamp_ns: int, raw: bytes) -> None:
        self._writer.write(self._connections[topic], int(stamp_ns), raw)

    def close(self) -> None:
        self._writer.close()
        metadata = self.path / "metadata.yaml"
        document = yaml.safe_load(metadata.read_text(encoding="utf-8"))
        document["rosbag2_bagfile_information"]["ros_distro"] = "jazzy"
        metadata.write_text(yaml.safe_dump(document, sort_keys=False), encoding="utf-8")

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        if exc_type is None:
            self.close()
        else:
            self._writer.abort()
