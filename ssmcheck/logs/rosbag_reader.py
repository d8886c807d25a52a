"""rosbag1 and rosbag2 (sqlite3, compressed) storages read through the `rosbags` library.

A RosbagFile looks like an McapFile to the rest of log reading (LogFile in storage.py):
channels and schemas as MCAP records, messages as RawMessage with a CDR payload, so the
same decoders (decode.py, pointcloud.py) read every storage. rosbag2 payloads are already
CDR; ROS 1 payloads are converted with the bag's own message definitions
(deserialized as ROS 1, serialized as CDR; the ROS 1 Header's `seq` kept). The schema text is the definition
rosbags registered for the type, written as ros2msg (rosbag2's "MSG: " separators).

Damage: a file rosbags cannot open (a truncated sqlite3 database, a ROS 1 bag without its
index) raises LogDamagedError; an error while reading is recorded as tail damage after the
messages read before it (salvage up to the damage).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from importlib.metadata import version
from pathlib import Path

from mcap.records import Channel, Schema
from mcap.summary import Summary
from rosbags.highlevel import AnyReader
from rosbags.interfaces import Connection
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.store import Typestore

from ..errors import InputError, LogDamagedError
from .rosbag1_salvage import Bag1Connection, LinearBag1
from .source import ChunkHook, Damage, RawMessage

#: Types for bags that carry no message definitions (sqlite3 bags before Iron).
DEFAULT_TYPESTORE = Stores.ROS2_HUMBLE


def rosbags_reader_name() -> str:
    """The reader named in the verdict, e.g. 'rosbags 0.11.9'."""
    return f"rosbags {version('rosbags')}"


@dataclass
class RosbagFile:
    """One rosbags reader over `source` (a .bag, a .db3, or a rosbag2 directory).

    `path` is the path reported in messages; `data_files` are the files whose bytes are the
    recording (hashed in the verdict). `summary` is always None: no windowed reading.
    """

    path: Path
    data_files: list[Path]
    index: int = 0
    size: int = 0
    summary: Summary | None = None
    channels: dict[int, Channel] = field(default_factory=dict)
    schemas: dict[int, Schema] = field(default_factory=dict)
    damage: list[Damage] = field(default_factory=list)
    crc_missing: bool = False
    ros1: bool = False
    _connections: dict[int, Connection | Bag1Connection] = field(default_factory=dict)
    _linear: LinearBag1 | None = None  # a ROS 1 bag without index, read linearly

    @classmethod
    def open(cls, source: Path, data_files: list[Path], index: int = 0) -> RosbagFile:
        """Open and list the connections; a file rosbags cannot open is LogDamagedError
        (a ROS 1 bag without its index is read linearly up to the damage instead)."""
        f = cls(path=source, data_files=data_files, index=index, ros1=source.suffix == ".bag")
        f.size = sum(p.stat().st_size for p in data_files)
        try:
            with f._reader() as reader:
                for conn in reader.connections:
                    f._add_connection(conn, reader.typestore)
        except LogDamagedError:
            if not f.ros1 or not f._salvage():
                raise
        return f

    def _salvage(self) -> bool:
        """Linear reading of an unindexed ROS 1 bag; False when nothing could be read."""
        linear = LinearBag1(self.path)
        linear.scan()
        if not linear.connections:
            return False
        self._linear = linear
        store = linear.typestore()
        for conn in linear.connections.values():
            self._add_connection(conn, store)
        cut = linear.error or "no damaged record found"
        self.damage.append(
            Damage(
                f"no index (recording cut short or not closed; `rosbag reindex` repairs it): read "
                f"linearly up to the damage ({cut}); the rest of the file is lost",
                linear.last_time,
                None,
                tail=True,
            )
        )
        return True

    @property
    def indexed(self) -> bool:
        """False: rosbags storages are read in one pass (never in windows)."""
        return False

    def scan_channels(self) -> None:
        """Channels are known from opening."""

    @contextlib.contextmanager
    def _reader(self) -> Iterator[AnyReader]:
        try:
            reader = AnyReader([self.path], default_typestore=get_typestore(DEFAULT_TYPESTORE))
            reader.open()
        except FileNotFoundError as exc:
            raise InputError(f"cannot read: {exc}", file=str(self.path)) from None
        except Exception as exc:  # noqa: BLE001 - rosbags' errors on a truncated or corrupt file
            raise LogDamagedError(
                f"damaged (truncated or corrupt), nothing could be read: {_describe(exc)}",
                file=str(self.path),
            ) from None
        try:
            yield reader
        finally:
            reader.close()

    def _add_connection(self, conn: Connection | Bag1Connection, typestore: Typestore) -> None:
        # ROS 1 bags hold one connection per publisher: one channel per (topic, type)
        if any((c.topic, c.msgtype) == (conn.topic, conn.msgtype) for c in self._connections.values()):
            return
        cid = len(self.channels) + 1
        self._connections[cid] = conn
        try:
            text = typestore.generate_msgdef(conn.msgtype, ros_version=2)[0]
        except Exception as exc:  # noqa: BLE001 - a type the bag does not define
            text = ""
            self.damage.append(Damage(f"{conn.topic}: no usable message definition ({_describe(exc)})"))
        self.schemas[cid] = Schema(id=cid, name=conn.msgtype, encoding="ros2msg", data=text.encode())
        # ROS 1 names are global: "joint_states" is "/joint_states"
        topic = conn.topic if conn.topic.startswith("/") else "/" + conn.topic
        self.channels[cid] = Channel(id=cid, topic=topic, message_encoding="cdr", metadata={}, schema_id=cid)

    def messages(
        self,
        topics: Iterable[str] | None,
        damage: list[Damage] | None = None,
        hook: ChunkHook | None = None,
    ) -> Iterator[RawMessage]:
        """Messages of `topics` (None: all) in log-time order; read errors go to `damage`.

        `hook` is not called: the rosbags readers hand out messages one at a time.
        """
        wanted = None if topics is None else set(topics)
        sink: list[Damage] = damage if damage is not None else []
        ids = [c for c, ch in self.channels.items() if wanted is None or ch.topic in wanted]
        if not ids:
            return
        if self._linear is not None:
            yield from self._linear_messages(self._linear, ids, sink)
            return
        last: int | None = None
        with self._reader() as reader:
            # the reader's connections are new objects: match them by topic and type
            keys = {(self._connections[c].topic, self._connections[c].msgtype): c for c in ids}
            conns = [x for x in reader.connections if (x.topic, x.msgtype) in keys]
            by_conn = {id(x): keys[(x.topic, x.msgtype)] for x in conns}
            stream = reader.messages(connections=conns)
            while True:
                try:
                    conn, log_time, raw = next(stream)
                    cid = by_conn[id(conn)]
                    data = _cdr_of_ros1(reader.typestore, raw, conn.msgtype) if self.ros1 else raw
                except StopIteration:
                    return
                except Exception as exc:  # noqa: BLE001 - damage mid-file: keep what was read
                    sink.append(
                        Damage(
                            f"unreadable after log time {last}: {_describe(exc)}; the rest is lost",
                            last,
                            None,
                            True,
                        )
                    )
                    return
                last = log_time if last is None else max(last, log_time)
                yield RawMessage(log_time, self.channels[cid], self.schemas[cid], bytes(data), self.index)

    def _linear_messages(
        self, linear: LinearBag1, ids: list[int], sink: list[Damage]
    ) -> Iterator[RawMessage]:
        keys = {(self._connections[c].topic, self._connections[c].msgtype): c for c in ids}
        by_conn = {i: keys.get((c.topic, c.msgtype)) for i, c in linear.connections.items()}
        store = linear.typestore()
        for m in linear.records():  # the damage that ends it is the open-time damage
            cid = by_conn.get(m.conn)
            if cid is None:
                continue
            try:
                data = _cdr_of_ros1(store, m.data, self._connections[cid].msgtype)
            except Exception as exc:  # noqa: BLE001 - a message that does not fit its definition
                sink.append(Damage(f"message at log time {m.time}: {_describe(exc)}", m.time, m.time))
                continue
            yield RawMessage(m.time, self.channels[cid], self.schemas[cid], data, self.index)


def _cdr_of_ros1(typestore: Typestore, raw: bytes, msgtype: str) -> bytes:
    # through the message object: Typestore.ros1_to_cdr misreads some JointState payloads
    return bytes(typestore.serialize_cdr(typestore.deserialize_ros1(raw, msgtype), msgtype))


def _describe(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or exc.__class__.__name__
    return text
