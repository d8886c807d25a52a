"""Evidence MCAPs: the raw records of a log around one violation, for an assessor to re-check.

`write_evidence(log_paths, out, start_ns, end_ns, topics, cloud_topic)` copies, byte for byte,
every message of the configured topics whose log time lies within the interval's stamps
[start_ns, end_ns] (header stamps, moved onto the log-time clock by the offset of the first cloud
message: a bag can log wall time while the headers carry another clock) widened by 1 s, plus
every /tf_static message (whenever it was sent: the static frames hold for the whole log; its
record is logged at the window's start), from the CRC-validated reader into a new indexed MCAP. `ssmcheck verify` on that file
re-finds the same violation: the same cycles, with the same robot state, command and cloud.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from mcap.writer import CompressionType, Writer

from ..errors import SsmcheckError, UsageError
from .decode import Decoders
from .pointcloud import decode_cloud
from .source import McapFile, RawMessage, merged_messages, open_files

#: Time copied before the first and after the last violating instant [ns].
MARGIN_NS = 1_000_000_000
TF_STATIC = "/tf_static"


@dataclass(frozen=True)
class EvidenceFile:
    """What was written: the path, the log times of its first and last message [ns], the count."""

    path: Path
    start_ns: int
    end_ns: int
    n_messages: int


class _Copier:
    """Registers each source schema and channel once in the writer, then copies messages."""

    def __init__(self, writer: Writer) -> None:
        self.writer = writer
        self.schemas: dict[tuple[int, int], int] = {}
        self.channels: dict[tuple[int, int], int] = {}
        self.sequence = 0

    def channel_id(self, msg: RawMessage) -> int:
        key = (msg.file_index, msg.channel.id)
        if key not in self.channels:
            schema_id = 0
            if msg.schema is not None:
                skey = (msg.file_index, msg.schema.id)
                if skey not in self.schemas:
                    self.schemas[skey] = self.writer.register_schema(
                        msg.schema.name, msg.schema.encoding, msg.schema.data
                    )
                schema_id = self.schemas[skey]
            self.channels[key] = self.writer.register_channel(
                msg.channel.topic, msg.channel.message_encoding, schema_id, dict(msg.channel.metadata)
            )
        return self.channels[key]

    def copy(self, msg: RawMessage) -> None:
        self.sequence += 1
        self.writer.add_message(
            self.channel_id(msg),
            log_time=msg.log_time,
            data=msg.data,
            publish_time=msg.log_time,
            sequence=self.sequence,
        )


def _profile(messages: Sequence[RawMessage]) -> str:
    encodings = {m.schema.encoding for m in messages if m.schema is not None}
    return "ros2" if "ros2msg" in encodings or "ros2idl" in encodings else ""


def clock_offset(files: Sequence[McapFile], cloud_topic: str | None) -> int:
    """log time - header stamp [ns] of the first decodable cloud message (0 without one)."""
    if not cloud_topic:
        return 0
    dec = Decoders([str(f.path) for f in files])
    for msg in merged_messages(files, [cloud_topic]):
        try:
            return int(msg.log_time) - int(decode_cloud(dec, msg).stamp_ns)
        except SsmcheckError:
            continue  # an undecodable cloud: try the next one
    return 0


def select_messages(
    log_paths: Sequence[Path],
    start_ns: int,
    end_ns: int,
    topics: Iterable[str],
    margin_ns: int = MARGIN_NS,
    cloud_topic: str | None = None,
) -> list[RawMessage]:
    """The messages to copy, in log-time order (static transforms first, whenever sent).

    start_ns / end_ns: header stamps of the interval's first and last cycle [ns].
    """
    _, files = open_files([Path(p) for p in log_paths])
    wanted = set(topics) | {TF_STATIC}
    offset = clock_offset(files, cloud_topic)
    lo, hi = start_ns + offset - margin_ns, end_ns + offset + margin_ns
    static: list[RawMessage] = []
    window: list[RawMessage] = []
    for msg in merged_messages(files, wanted):
        if msg.channel.topic == TF_STATIC:
            static.append(msg)
        elif lo <= msg.log_time <= hi:
            window.append(msg)
        elif msg.log_time > hi and all(f.indexed for f in files):
            break  # indexed files are read in log-time order: nothing later can be inside
    first = min((m.log_time for m in window), default=lo)
    # static transforms hold for the whole log: their records are logged at the window's start
    # (the payload is unchanged) so that they precede every cycle and t = 0 is the window's
    static = [m._replace(log_time=first) for m in static]
    return static + window


def write_evidence(
    log_paths: Sequence[Path],
    out: Path,
    start_ns: int,
    end_ns: int,
    topics: Iterable[str],
    cloud_topic: str | None = None,
    margin_ns: int = MARGIN_NS,
) -> EvidenceFile:
    """Write the evidence MCAP of one interval [start_ns, end_ns] (header stamps) to `out`."""
    messages = select_messages(log_paths, start_ns, end_ns, topics, margin_ns, cloud_topic)
    out = Path(out)
    tmp = out.with_name(f".{out.name}.tmp")
    try:
        with open(tmp, "wb") as stream:
            writer = Writer(stream, compression=CompressionType.ZSTD)
            writer.start(profile=_profile(messages), library="ssmcheck evidence")
            copier = _Copier(writer)
            for msg in messages:
                copier.copy(msg)
            writer.finish()
        os.replace(tmp, out)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise UsageError(f"cannot write the evidence log: {exc.strerror or exc}", file=str(out)) from None
    first = min((m.log_time for m in messages), default=start_ns)
    last = max((m.log_time for m in messages), default=end_ns)
    return EvidenceFile(out, first, last, len(messages))
