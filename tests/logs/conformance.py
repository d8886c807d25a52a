"""The MCAP conformance files of /work/shared/mcap-conformance, as real MCAP bytes.

The shared copies may be Git LFS pointers (the data not fetched). Then each file is rebuilt
from its .json (the records a conforming reader must produce) with mcap's writer, using the
variant flags in its name: ch chunked, mx message index, chx chunk index, ax attachment index,
mdx metadata index, st statistics, sum summary offsets, rsh/rch repeated schemas/channels.
(`pad`, extra bytes after each record, cannot be reproduced with this writer.)
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from mcap.writer import CompressionType, IndexType, Writer


# shared/ lies beside the repository (in sessions and in CI's fresh clone alike)
def _shared() -> Path:
    if os.environ.get("SSMCHECK_SHARED"):
        return Path(os.environ["SSMCHECK_SHARED"])
    beside = Path(__file__).resolve().parents[3] / "shared"
    return beside if beside.is_dir() else Path("/work/shared")


ROOT = _shared() / "mcap-conformance"
LFS_PREFIX = b"version https://git-lfs"


def conformance_files() -> list[Path]:
    return sorted(ROOT.glob("*/*.mcap"))


def is_lfs_pointer(path: Path) -> bool:
    with open(path, "rb") as f:
        return f.read(len(LFS_PREFIX)) == LFS_PREFIX


def _flags(path: Path) -> set[str]:
    return set(path.stem.split("-")[1:])


def rebuild(path: Path, out: Path) -> tuple[Path, int]:
    """(a real MCAP for `path`, number of messages its .json lists)."""
    records = json.loads(path.with_suffix(".json").read_text())["records"]
    if not is_lfs_pointer(path):
        return path, sum(r["type"] == "Message" for r in records)
    flags = _flags(path)
    index = IndexType.NONE
    for flag, kind in (
        ("mx", IndexType.MESSAGE),
        ("chx", IndexType.CHUNK),
        ("ax", IndexType.ATTACHMENT),
        ("mdx", IndexType.METADATA),
    ):
        if flag in flags:
            index |= kind
    w = Writer(
        str(out),
        compression=CompressionType.NONE,
        index_types=index,
        repeat_channels="rch" in flags,
        repeat_schemas="rsh" in flags,
        use_chunking="ch" in flags,
        use_statistics="st" in flags,
        use_summary_offsets="sum" in flags,
    )
    data_end = False
    n = 0
    for r in records:
        f = dict((k, v) for k, v in r["fields"])
        t = r["type"]
        if t == "DataEnd":
            data_end = True
        if data_end:
            continue  # the summary is the writer's
        if t == "Header":
            w.start(profile=f["profile"], library=f["library"])
        elif t == "Schema":
            w.register_schema(f["name"], f["encoding"], bytes(int(b) for b in f["data"]))
        elif t == "Channel":
            w.register_channel(f["topic"], f["message_encoding"], int(f["schema_id"]), dict(f["metadata"]))
        elif t == "Message":
            n += 1
            w.add_message(
                int(f["channel_id"]),
                int(f["log_time"]),
                bytes(int(b) for b in f["data"]),
                int(f["publish_time"]),
                int(f["sequence"]),
            )
        elif t == "Attachment":
            w.add_attachment(
                int(f["create_time"]),
                int(f["log_time"]),
                f["name"],
                f["media_type"],
                bytes(int(b) for b in f["data"]),
            )
        elif t == "Metadata":
            w.add_metadata(f["name"], dict(f["metadata"]))
    w.finish()
    return out, n
