"""The same messages as an MCAP test log, written to the other storages with rosbags' writers.

rosbag2 (sqlite3 or mcap storage, optionally zstd per file or per message) gets the MCAP
log's CDR payloads unchanged; a ROS 1 bag gets each message deserialized and written as
ROS 1 (std_msgs/Header with `seq`), as `rosbag record` on a ROS 1 cell would.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from mcap.reader import make_reader
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import Writer as Writer2
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

ROS2 = get_typestore(Stores.ROS2_HUMBLE)


def ros1_store(extra: dict[str, str] | None = None):
    """Noetic types plus tf2_msgs/TFMessage (not in rosbags' noetic store) and `extra` (type -> msg text)."""
    store = get_typestore(Stores.ROS1_NOETIC)
    defs = {"tf2_msgs/msg/TFMessage": "geometry_msgs/TransformStamped[] transforms", **(extra or {})}
    for name, text in defs.items():
        store.register(get_types_from_msg(text, name))
    return store


def mcap_messages(path: Path) -> list[tuple[str, str, str, int, bytes]]:
    """(topic, type, definition, log time [ns], CDR payload) of every message of an MCAP file."""
    with open(path, "rb") as f:
        return [
            (ch.topic, sc.name, sc.data.decode(), msg.log_time, bytes(msg.data))
            for sc, ch, msg in make_reader(f).iter_messages(log_time_order=False)
        ]


def write_rosbag2(
    mcap: Path,
    out: Path,
    storage: str = "sqlite3",
    compression: str | None = None,
) -> Path:
    """A rosbag2 directory `out` with the MCAP file's messages; compression 'file' / 'message'."""
    plugin = StoragePlugin.SQLITE3 if storage == "sqlite3" else StoragePlugin.MCAP
    writer = Writer2(out, version=8, storage_plugin=plugin)
    if compression:
        writer.set_compression(CompressionMode[compression.upper()], CompressionFormat.ZSTD)
    conns: dict[str, object] = {}
    with writer:
        for topic, typ, _, log_time, data in mcap_messages(mcap):
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, typ, typestore=ROS2)
            writer.write(conns[topic], log_time, data)
    return out


def _to_ros1(store, obj):
    if dataclasses.is_dataclass(obj):
        cls = store.types[obj.__msgtype__]
        kw = {
            f.name: _to_ros1(store, getattr(obj, f.name)) if hasattr(obj, f.name) else 0
            for f in dataclasses.fields(cls)
        }
        return cls(**kw)
    if isinstance(obj, list):
        return [_to_ros1(store, x) for x in obj]
    return obj


def write_rosbag1(
    mcap: Path, out: Path, *, strip_slash: bool = False, chunk_threshold: int | None = None
) -> Path:
    """A ROS 1 bag with the MCAP file's messages (topics without their leading slash if asked)."""
    store = ros1_store()
    writer = Writer1(out)
    if chunk_threshold:
        writer.chunk_threshold = chunk_threshold
    conns: dict[str, object] = {}
    with writer:
        for topic, typ, _, log_time, data in mcap_messages(mcap):
            name = topic.lstrip("/") if strip_slash else topic
            if name not in conns:
                conns[name] = writer.add_connection(name, typ, typestore=store)
            msg = _to_ros1(store, ROS2.deserialize_cdr(data, typ))
            writer.write(conns[name], log_time, store.serialize_ros1(msg, typ))
    return out
