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

"""Reading what a cut-short mcap bag still holds: the bag left when power fails during a landing.

rosbag2 writes an mcap's summary and footer when it closes; without them (and with the last
chunk cut) no indexed reader opens the file.  The ``mcap`` package reads it as a stream
instead, record after record, and the messages of every whole chunk before the cut are
still there.  What the cut took is reported, not hidden.
"""
from __future__ import annotations

import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from hvtir_vibration.replay.errors import BagError


@dataclass(frozen=True)
class Cut:
    """Where the stream of a cut-short bag ends, and what was read before it."""

    messages: int
    last_log_time_ns: int | None
    reason: str


@dataclass(frozen=True)
class SkippedChunk:
    """A damaged mcap chunk left out: the log times (ns) its messages span, and why it was unreadable."""

    start_ns: int
    end_ns: int
    reason: str


def _reason(exc: Exception) -> str:
    return f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__


class SalvagedMcap:
    """An mcap file read as a stream, chunk by chunk, up to where it is cut: its topics, types and
    messages, in file order.

    A chunk whose data do not decompress or fail their CRC (a damaged block in the middle of
    the file) is left out and listed in ``skipped``, and the chunks after it are still read;
    a damaged record header ends the stream there (the cut).  ``complete``: the stream reached
    the file's footer.
    """

    def __init__(self, path: Path):
        try:
            from mcap.records import Channel, Chunk, Footer, Message, Schema
            from mcap.stream_reader import StreamReader, breakup_chunk
        except ImportError:
            raise BagError(f"{path} is cut short or damaged; reading what it holds needs the "
                           "'mcap' package: pip install mcap") from None
        self.path = path
        self.topics: dict[str, str] = {}
        self.skipped: list[SkippedChunk] = []
        self.complete = False
        messages: list[tuple[int, int, bytes]] = []  # channel id, log time, data
        channels: dict[int, tuple[str, int]] = {}  # id -> topic, schema id (a later summary may repeat them)
        schemas: dict[int, str] = {}
        reason = "the file ends after its last complete record"

        def take(record: object) -> None:
            if isinstance(record, Schema):
                schemas[record.id] = record.name
            elif isinstance(record, Channel):
                channels[record.id] = (record.topic, record.schema_id)
            elif isinstance(record, Message):
                messages.append((record.channel_id, record.log_time, bytes(record.data)))

        try:
            with path.open("rb") as stream:
                for record in StreamReader(stream, emit_chunks=True, validate_crcs=True).records:
                    if isinstance(record, Chunk):
                        try:
                            inner = breakup_chunk(record, validate_crc=True)
                        except Exception as exc:  # noqa: BLE001 - the chunk's decompressor and CRC check
                            self.skipped.append(SkippedChunk(record.message_start_time, record.message_end_time,
                                                             _reason(exc)))
                            continue
                        for inner_record in inner:
                            take(inner_record)
                    else:
                        take(record)
                        self.complete = self.complete or isinstance(record, Footer)
        except Exception as exc:  # noqa: BLE001 - the stream reader's errors on a cut (struct, EOF, CRC)
            reason = _reason(exc)
        self.topics = {topic: schemas.get(schema, "") for topic, schema in channels.values()}
        self._messages = [(channels[c][0], t, raw) for c, t, raw in messages if c in channels]
        self.cut = Cut(len(self._messages), self._messages[-1][1] if self._messages else None, reason)

    @property
    def message_count(self) -> int:
        return len(self._messages)

    def messages(self, topics: Sequence[str]) -> Iterator[tuple[str, bytes]]:
        wanted = set(topics)
        for topic, _, raw in self._messages:
            if topic in wanted:
                yield topic, raw


def storage_file(path: Path) -> Path | None:
    """The one .mcap or .db3 of ``path`` (a file, or a bag directory holding one), else None."""
    if path.is_file():
        return path if path.suffix in (".mcap", ".db3") else None
    files = sorted([*path.glob("*.mcap"), *path.glob("*.db3")]) if path.is_dir() else []
    return files[0] if len(files) == 1 else None


def split_files(path: Path, suffix: str = ".mcap") -> list[Path]:
    """The ``suffix`` files of a split bag directory in recording order (rosbag2 names them
    ``<bag>_<n>``); [] for fewer than two, or files that are not so named parts of one bag
    (two bare landings side by side were read as one, the second silently dropped)."""
    files = list(path.glob(f"*{suffix}")) if path.is_dir() else []
    parts = [re.fullmatch(r"(.*)_(\d+)", file.stem) for file in files]
    if len(files) < 2 or None in parts or len({part.group(1) for part in parts if part}) != 1:
        return []
    return [file for _, file in sorted((int(part.group(2)), file) for part, file in zip(parts, files) if part)]


class SalvagedSplit:
    """A split mcap bag read file by file in recording order.

    Without its metadata.yaml (rosbag2 writes it when recording stops) the recording stopped at
    the first file that rosbags cannot open: each file before it is read whole, that one as a
    stream up to its cut (:class:`SalvagedMcap`), and files after it are counted, not read.
    With ``finished`` (the metadata is whole, the recording stopped normally, but rosbags
    stopped at a damaged chunk: it opens a file whose summary is whole and fails only on
    reading it) every file is read as a stream, which leaves its damaged chunks out.  Streams
    are read once here for their counts and again, one file at a time, for their messages.
    """

    def __init__(self, files: Sequence[Path], *, finished: bool = False):
        from rosbags.rosbag2 import Reader

        self.topics: dict[str, str] = {}
        self.skipped: list[SkippedChunk] = []
        self._parts: list[tuple[Path, bool]] = []  # each file, and whether it is read as a stream
        self._counts = 0
        self.cut: Cut | None = None
        last_ns: int | None = None  # log time of the last message read
        for index, file in enumerate(files):
            if not finished:
                try:
                    with Reader(file) as reader:
                        self.topics.update({c.topic: c.msgtype for c in reader.connections})
                        self._counts += reader.message_count
                        last_ns = reader.end_time - 1 if reader.message_count else last_ns
                    self._parts.append((file, False))
                    continue
                except Exception:  # noqa: BLE001 - rosbags refuses a cut file many ways (see BagReader)
                    pass
            stream = SalvagedMcap(file)
            self._parts.append((file, True))
            self.topics.update(stream.topics)
            self.skipped.extend(stream.skipped)
            self._counts += stream.message_count
            last_ns = stream.cut.last_log_time_ns if stream.cut.last_log_time_ns is not None else last_ns
            if not stream.complete:
                later = len(files) - index - 1
                after = f"; {later} later file(s) not read" if later else ""
                self.cut = Cut(self._counts, last_ns, f"{file.name} of {len(files)} files: {stream.cut.reason}{after}")
                break

    @property
    def message_count(self) -> int:
        return self._counts

    def messages(self, topics: Sequence[str]) -> Iterator[tuple[str, bytes]]:
        from rosbags.rosbag2 import Reader

        for file, streamed in self._parts:
            if streamed:
                yield from SalvagedMcap(file).messages(topics)
                continue
            with Reader(file) as reader:
                wanted = [c for c in reader.connections if c.topic in topics]
                for connection, _, raw in reader.messages(connections=wanted):
                    yield connection.topic, raw
