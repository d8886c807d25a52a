"""MCAP files as message streams: LOG resolution (log_paths), CRC-validated chunk reading, salvage.

A LOG argument is one ``.mcap`` file or a ROS 2 bag directory (``metadata.yaml`` plus split
``.mcap`` files). Every file is read with CRC validation. Indexed files (summary with chunk
indexes) are read chunk by chunk in log-time order (like mcap's SeekingReader, one chunk in
memory at a time, overlapping chunks merged); files without usable indexes are read linearly.
Damage (bad CRC, truncation, a cut chunk, an impossible length) never raises: what can be
read is yielded, a description goes to ``damage`` and the affected log-time range to
``gaps``. Only input that is not an MCAP file at all raises InputError.
"""

from __future__ import annotations

import heapq
import io
import struct
import zlib
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, ChunkIndex, DataEnd, Message, Schema
from mcap.stream_reader import MAGIC_SIZE, StreamReader
from mcap.summary import Summary

from ..errors import InputError
from .chunks import check_declared_size, chunk_contents
from .log_paths import resolve_log as resolve_log  # re-exported: the LOG argument's files
from .log_paths import sha256_file as sha256_file

MAGIC = bytes([137, 77, 67, 65, 80, 48, 13, 10])
FOOTER_RECORD_SIZE = 1 + 8 + 8 + 8 + 4


class RawMessage(NamedTuple):
    """One message as read: log time [ns], channel and schema records, payload, file index."""

    log_time: int
    channel: Channel
    schema: Schema | None
    data: bytes
    file_index: int


@dataclass
class Damage:
    """Damage found in one file: a description and the affected log-time range [ns]."""

    text: str
    start_ns: int | None = None
    end_ns: int | None = None
    tail: bool = False  # the rest of the file after the damage is lost


ChunkHook = Callable[[list[RawMessage]], None]  # sees a chunk's messages before they are yielded


@dataclass
class McapFile:
    """One MCAP file: its summary (if usable), channels, schemas and the damage found."""

    path: Path
    index: int = 0
    size: int = 0
    summary: Summary | None = None
    channels: dict[int, Channel] = field(default_factory=dict)
    schemas: dict[int, Schema] = field(default_factory=dict)
    damage: list[Damage] = field(default_factory=list)
    crc_missing: bool = False
    _scanned: bool = False

    @classmethod
    def open(cls, path: Path, index: int = 0) -> McapFile:
        """Check the magic and read the summary; a file that is not MCAP raises InputError."""
        f = cls(path=Path(path), index=index)
        try:
            f.size = f.path.stat().st_size
            with open(f.path, "rb") as stream:
                head = stream.read(MAGIC_SIZE)
        except OSError as exc:
            raise InputError(f"cannot read: {exc.strerror or exc}", file=str(path)) from None
        if head == b"version ":
            raise InputError(
                "a Git LFS pointer, not the MCAP data (fetch it with `git lfs pull`)", file=str(path)
            )
        if head != MAGIC:
            raise InputError("not an MCAP file (bad magic bytes)", file=str(path))
        f._read_summary()
        return f

    @property
    def indexed(self) -> bool:
        """True when the summary gives chunk indexes (chunk-by-chunk reading)."""
        return self.summary is not None and bool(self.summary.chunk_indexes) and bool(self.summary.channels)

    def _read_summary(self) -> None:
        with open(self.path, "rb") as stream:
            try:
                stream.seek(-MAGIC_SIZE, io.SEEK_END)
                tail = stream.read(MAGIC_SIZE)
                if self.size < 2 * MAGIC_SIZE + FOOTER_RECORD_SIZE or tail != MAGIC:
                    raise McapError("no closing magic: file truncated or not closed")
                stream.seek(0)
                reader = SeekingReader(stream, validate_crcs=True, record_size_limit=self.size)
                summary = reader.get_summary()
                if summary is not None:
                    self._check_summary_crc(stream)
                    self._check_chunk_indexes(summary)
            except Exception as exc:  # noqa: BLE001 - any failure here is damage, salvaged below
                self.damage.append(
                    Damage(
                        f"no valid summary/footer ({_describe(exc)}); read linearly up to the damage",
                        tail=True,
                    )
                )
                return
        self.summary = summary
        if summary is not None and summary.channels:
            self.channels = dict(summary.channels)
            self.schemas = dict(summary.schemas)
            self._scanned = True

    def _check_summary_crc(self, stream: io.BufferedReader) -> None:
        stream.seek(-(MAGIC_SIZE + FOOTER_RECORD_SIZE), io.SEEK_END)
        raw = stream.read(FOOTER_RECORD_SIZE)
        summary_start, _, crc = struct.unpack("<QQI", raw[9:])
        if crc == 0 or summary_start == 0:
            return
        footer_pos = self.size - MAGIC_SIZE - FOOTER_RECORD_SIZE
        if not MAGIC_SIZE <= summary_start <= footer_pos:
            raise McapError(f"summary offset {summary_start} outside the file")
        stream.seek(summary_start)
        body = stream.read(footer_pos - summary_start)
        value = zlib.crc32(raw[:-4], zlib.crc32(body))
        if value != crc:
            raise McapError("summary CRC mismatch")

    def _check_chunk_indexes(self, summary: Summary) -> None:
        for ci in summary.chunk_indexes:
            if ci.chunk_start_offset < MAGIC_SIZE or ci.chunk_start_offset + ci.chunk_length > self.size:
                raise McapError(f"chunk index points outside the file (offset {ci.chunk_start_offset})")

    # ------------------------------------------------------------------ streaming

    def scan_channels(self) -> None:
        """Know every channel: from the summary, or (unindexed file) by one linear pass."""
        if self._scanned:
            return
        for _ in self.messages(None):
            pass
        self._scanned = True

    def messages(
        self, topics: Iterable[str] | None, damage: list[Damage] | None = None, hook: ChunkHook | None = None
    ) -> Iterator[RawMessage]:
        """Messages of `topics` (None: all); log-time order when indexed, file order otherwise.

        Damage found while reading is appended to `damage` (the file's open-time damage, such
        as a missing footer, stays in `self.damage`); `hook` sees each chunk's (indexed files).
        """
        wanted = None if topics is None else set(topics)
        sink: list[Damage] = damage if damage is not None else []
        if self.indexed:
            yield from self._indexed(wanted, sink, hook)
        else:
            yield from self._linear(wanted, sink)

    def _indexed(
        self, wanted: set[str] | None, damage: list[Damage], hook: ChunkHook | None
    ) -> Iterator[RawMessage]:
        assert self.summary is not None
        ids = {c.id for c in self.channels.values() if wanted is None or c.topic in wanted}
        chunks = sorted(
            (ci for ci in self.summary.chunk_indexes if _chunk_may_hold(ci, ids)),
            key=lambda c: (c.message_start_time, c.chunk_start_offset),
        )
        with open(self.path, "rb") as stream:
            yield from self.merge_chunks(stream, chunks, ids, damage, hook=hook)

    def merge_chunks(
        self,
        stream: io.BufferedReader,
        chunks: list[ChunkIndex],
        ids: set[int],
        damage: list[Damage],
        seed: Iterable[RawMessage] = (),
        hook: ChunkHook | None = None,
    ) -> Iterator[RawMessage]:
        """The messages of `chunks` (sorted by start time) and `seed`, merged in log-time order.

        A chunk is loaded only when the merge reaches its start time, so memory holds about one
        chunk's messages at a time; ties keep file order (seed first); `hook`: each chunk's.
        """
        heap: list[tuple[int, int, RawMessage]] = [(m.log_time, k, m) for k, m in enumerate(seed)]
        heapq.heapify(heap)
        seq, i = len(heap), 0
        while i < len(chunks) or heap:
            while i < len(chunks) and (not heap or chunks[i].message_start_time <= heap[0][0]):
                loaded = self._load_chunk(stream, chunks[i], ids, damage)
                if hook is not None and len(loaded) > 1:  # one message: nothing to decode together
                    hook(loaded)
                for msg in loaded:
                    heapq.heappush(heap, (msg.log_time, seq, msg))
                    seq += 1
                i += 1
            if heap:
                yield heapq.heappop(heap)[2]

    def _load_chunk(
        self, stream: io.BufferedReader, ci: ChunkIndex, ids: set[int], damage: list[Damage]
    ) -> list[RawMessage]:
        try:
            stream.seek(ci.chunk_start_offset)
            head = stream.read(9)
            opcode, length = struct.unpack("<BQ", head)
            if opcode != Opcode.CHUNK or length + 9 != ci.chunk_length:
                raise McapError("chunk record header does not match its index")
            check_declared_size(ci.uncompressed_size)  # before reading: chunks.py
            chunk = Chunk.read(ReadDataStream(stream))
            if (
                chunk.uncompressed_size != ci.uncompressed_size
                or chunk.compression != ci.compression
                or chunk.message_start_time != ci.message_start_time
                or chunk.message_end_time != ci.message_end_time
            ):
                raise McapError("chunk does not match its index")
            return self._chunk_messages(chunk, ids)
        except Exception as exc:  # noqa: BLE001 - damage: salvage the other chunks
            damage.append(
                Damage(
                    f"chunk at byte {ci.chunk_start_offset}: {_describe(exc)}",
                    ci.message_start_time,
                    ci.message_end_time,
                )
            )
            return []

    def _chunk_messages(self, chunk: Chunk, ids: set[int] | None) -> list[RawMessage]:
        if chunk.uncompressed_crc == 0:
            self.crc_missing = True
        messages, records = chunk_contents(chunk)  # bounded inflation, CRC (chunks.py)
        if messages is None:
            return self._record_messages(records, ids)
        out = []
        channels, schemas, index = self.channels, self.schemas, self.index
        for channel_id, log_time, data in messages:  # all the chunk's records (chunks.message_table)
            if ids is not None and channel_id not in ids:
                continue
            ch = channels.get(channel_id)
            if ch is None:
                raise McapError(f"message on unknown channel id {channel_id}")
            out.append(RawMessage(log_time, ch, schemas.get(ch.schema_id), data, index))
        return out

    def _record_messages(self, records: Sequence[object], ids: set[int] | None) -> list[RawMessage]:
        """The messages among a chunk's mcap records; its Schema and Channel records are learned."""
        out = []
        for rec in records:
            if isinstance(rec, Message):
                if ids is not None and rec.channel_id not in ids:
                    continue
                ch = self.channels.get(rec.channel_id)
                if ch is None:
                    raise McapError(f"message on unknown channel id {rec.channel_id}")
                out.append(RawMessage(rec.log_time, ch, self.schemas.get(ch.schema_id), rec.data, self.index))
            elif isinstance(rec, Schema):
                self.schemas.setdefault(rec.id, rec)
            elif isinstance(rec, Channel):
                self.channels.setdefault(rec.id, rec)
        return out

    def _linear(self, wanted: set[str] | None, damage: list[Damage]) -> Iterator[RawMessage]:
        last_time: int | None = None
        with open(self.path, "rb") as stream:
            reader = StreamReader(stream, emit_chunks=True, validate_crcs=True, record_size_limit=self.size)
            records = reader.records
            while True:
                try:
                    rec = next(records)
                except StopIteration:
                    return
                except Exception as exc:  # noqa: BLE001 - truncation or structural damage
                    damage.append(
                        Damage(
                            f"unreadable from about byte {stream.tell()}: {_describe(exc)}; "
                            "the rest of the file is lost",
                            last_time,
                            None,
                            tail=True,
                        )
                    )
                    return
                if isinstance(rec, DataEnd):  # the summary section after it repeats the data section's
                    return  # records; read linearly, its copy is not trusted
                for msg in self._linear_record(rec, wanted, damage):
                    last_time = msg.log_time if last_time is None else max(last_time, msg.log_time)
                    yield msg

    def _linear_record(self, rec: object, wanted: set[str] | None, damage: list[Damage]) -> list[RawMessage]:
        if isinstance(rec, Schema):
            self.schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            self.channels[rec.id] = rec
        elif isinstance(rec, Chunk):
            try:
                msgs = self._chunk_messages(rec, None)
            except Exception as exc:  # noqa: BLE001
                damage.append(
                    Damage(f"chunk ({_describe(exc)})", rec.message_start_time, rec.message_end_time)
                )
                return []
            return [m for m in msgs if wanted is None or m.channel.topic in wanted]
        elif isinstance(rec, Message):
            ch = self.channels.get(rec.channel_id)
            if ch is None:
                damage.append(
                    Damage(f"message on unknown channel id {rec.channel_id}", rec.log_time, rec.log_time)
                )
                return []
            if wanted is None or ch.topic in wanted:
                return [RawMessage(rec.log_time, ch, self.schemas.get(ch.schema_id), rec.data, self.index)]
        return []


def _chunk_may_hold(ci: ChunkIndex, ids: set[int]) -> bool:
    return not ci.message_index_offsets or any(c in ids for c in ci.message_index_offsets)


def _describe(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or exc.__class__.__name__
    if "crc" in text.lower():
        return f"CRC check failed ({text})"
    return f"{exc.__class__.__name__}: {text}" if exc.__class__.__name__ not in text else text


def open_files(paths: Sequence[Path]) -> tuple[str, list[McapFile]]:
    """Resolve a LOG argument and open every file (magic and summary checked)."""
    name, files = resolve_log(paths)
    return name, [McapFile.open(p, i) for i, p in enumerate(files)]


def merged_messages(
    files: Sequence[McapFile], topics: Iterable[str] | None, damage: dict[int, list[Damage]] | None = None
) -> Iterator[RawMessage]:
    """Messages of all files on one timeline (log-time merge of the per-file streams).

    Damage found while reading file i is appended to damage[i].
    """
    topics = None if topics is None else list(topics)
    sinks = damage if damage is not None else {}
    streams = [f.messages(topics, sinks.setdefault(f.index, [])) for f in files]
    if len(streams) == 1:
        return streams[0]
    return heapq.merge(*streams, key=lambda m: m.log_time)
