"""A generated MCAP log rewritten to the other storages with rosbags' writers (validation suite).

rosbag2 sqlite3 (optionally zstd per message) gets the MCAP log's CDR payloads unchanged; a ROS 1
bag gets each message deserialized and written as ROS 1 (std_msgs/Header with `seq`), as
`rosbag record` writes it. The messages are the same, so the cycles must be too.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from mcap.reader import make_reader
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import Writer as Writer2
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.typesys import Stores, get_types_from_msg, get_typestore


def _messages(path: Path) -> list[tuple[str, str, int, bytes]]:
    """(topic, type, log time [ns], CDR payload) of every message of an MCAP file."""
    with open(path, "rb") as f:
        return [
            (ch.topic, sc.name, msg.log_time, bytes(msg.data))
            for sc, ch, msg in make_reader(f).iter_messages(log_time_order=False)
            if sc is not None  # every message of a generated log has its schema
        ]


def write_rosbag2(mcap: Path, out: Path, *, per_message_zstd: bool = False) -> Path:
    """A rosbag2 sqlite3 bag directory `out` with the MCAP file's messages."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    writer = Writer2(out, version=8, storage_plugin=StoragePlugin.SQLITE3)
    if per_message_zstd:
        writer.set_compression(CompressionMode.MESSAGE, CompressionFormat.ZSTD)
    conns: dict[str, Any] = {}
    with writer:
        for topic, typ, log_time, data in _messages(mcap):
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, typ, typestore=store)
            writer.write(conns[topic], log_time, data)
    return out


def _to_ros1(store: Any, obj: Any) -> Any:
    if dataclasses.is_dataclass(obj):
        cls = store.types[getattr(obj, "__msgtype__")]  # noqa: B009 - rosbags' generated attribute
        kw = {
            f.name: _to_ros1(store, getattr(obj, f.name)) if hasattr(obj, f.name) else 0
            for f in dataclasses.fields(cls)
        }
        return cls(**kw)
    if isinstance(obj, list):
        return [_to_ros1(store, x) for x in obj]
    return obj


def write_rosbag1(mcap: Path, out: Path) -> Path:
    """A ROS 1 bag with the MCAP file's messages (a missing Header.seq written as 0)."""
    ros2 = get_typestore(Stores.ROS2_HUMBLE)
    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(
        get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage")
    )
    conns: dict[str, Any] = {}
    with Writer1(out) as writer:
        for topic, typ, log_time, data in _messages(mcap):
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, typ, typestore=store)
            msg = _to_ros1(store, ros2.deserialize_cdr(data, typ))
            writer.write(conns[topic], log_time, store.serialize_ros1(msg, typ))
    return out
