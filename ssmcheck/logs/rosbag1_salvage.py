"""A ROS 1 bag without its index (recording cut short, not closed): read linearly.

rosbags needs the index at the end of the file; a bag whose recorder died has none. The
records before the cut are still complete: the bag header, then chunks holding connection
and message records. This reads them in file order with rosbags' record parser and stops at
the first record that is cut or inconsistent (the damage). Messages come in file order
(time order within a chunk, as rosbag writes them).
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path
from typing import BinaryIO

from rosbags.rosbag1.reader import Header, RecordType, decompressors, normalize, read_bytes, read_uint32
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.msg import normalize_msgtype
from rosbags.typesys.store import Typestore

MAGIC = b"#ROSBAG V2.0\n"


@dataclass(frozen=True)
class Bag1Connection:
    """One connection record: id, topic, ROS 2 style type name, message definition text."""

    id: int
    topic: str
    msgtype: str
    msgdef: str


class Bag1Message:
    """One message record: connection id, time [ns], ROS 1 payload."""

    __slots__ = ("conn", "time", "data")

    def __init__(self, conn: int, time: int, data: bytes) -> None:
        self.conn, self.time, self.data = conn, time, data


class LinearBag1:
    """Linear reading of a ROS 1 bag; `error` holds the damage that ended the last pass."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.connections: dict[int, Bag1Connection] = {}
        self.error: str | None = None
        self.last_time: int | None = None

    def scan(self) -> None:
        """One pass for the connections (messages skipped)."""
        for _ in self.records():
            pass

    def typestore(self) -> Typestore:
        """Types from the bag's own message definitions."""
        store = get_typestore(Stores.EMPTY)
        for c in self.connections.values():
            store.register(get_types_from_msg(c.msgdef, c.msgtype))
        return store

    def records(self) -> Iterator[Bag1Message]:
        """Messages in file order, up to the first damaged record (then `error` is set)."""
        self.error, self.last_time = None, None
        with open(self.path, "rb") as f:
            if f.readline() != MAGIC:
                self.error = "not a ROS 1 bag v2.0"
                return
            try:
                Header.read(f, RecordType.BAGHEADER)
                f.seek(read_uint32(f), os.SEEK_CUR)
                yield from self._top_level(f)
            except Exception as exc:  # noqa: BLE001 - rosbags' ReaderError, struct errors, bad chunks
                self.error = f"cut or corrupt record at about byte {f.tell()}: {' '.join(str(exc).split())}"

    def _top_level(self, f: BinaryIO) -> Iterator[Bag1Message]:
        size = os.fstat(f.fileno()).st_size
        while f.tell() < size:
            header = Header.read(f)
            op = header.get_uint8("op")
            length = read_uint32(f)
            if op == RecordType.CHUNK:
                raw = decompressors[header.get_string("compression")](read_bytes(f, length))
                yield from self._chunk(BytesIO(raw), len(raw))
            elif op == RecordType.CONNECTION:
                self._connection(header, read_bytes(f, length))
            else:  # index data, chunk info: rebuilt from the data itself
                f.seek(length, os.SEEK_CUR)

    def _chunk(self, chunk: BytesIO, size: int) -> Iterator[Bag1Message]:
        while chunk.tell() < size:
            header = Header.read(chunk)
            op = header.get_uint8("op")
            data = read_bytes(chunk, read_uint32(chunk))
            if op == RecordType.CONNECTION:
                self._connection(header, data)
            elif op == RecordType.MSGDATA:
                time = header.get_time("time")
                self.last_time = time if self.last_time is None else max(self.last_time, time)
                yield Bag1Message(header.get_uint32("conn"), time, data)

    def _connection(self, header: Header, data: bytes) -> None:
        cid = header.get_uint32("conn")
        if cid in self.connections:
            return
        inner = Header.read(BytesIO(len(data).to_bytes(4, "little") + data))
        self.connections[cid] = Bag1Connection(
            cid,
            normalize(header.get_string("topic")),
            normalize_msgtype(inner.get_string("type")),
            inner.get_string("message_definition"),
        )
