"""One reader interface over every storage a LOG argument may be (docs/log-format.md).

open_log detects the storage of a LOG argument and opens its files:

- an ``.mcap`` file, or a rosbag2 directory with storage ``mcap`` and no compression (or
  no metadata.yaml and ``*.mcap`` files): the project's MCAP reader (source.McapFile, CRC
  checks and salvage);
- a lone ``*.mcap.zstd`` (a file of a bag compressed per file): decompressed to a temporary
  file, then the MCAP reader;
- a rosbag2 directory with storage ``sqlite3`` or with compression (``file`` / ``message``,
  zstd), a ``.db3`` file, a ROS 1 ``.bag``: the rosbags library (rosbag_reader.RosbagFile).

Every opened file satisfies LogFile; the OpenedLog names the storage and its reader for the
verdict. Imports: source, rosbag_reader (same package), errors.
"""

from __future__ import annotations

import atexit
import heapq
import shutil
import tempfile
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import yaml
from mcap.records import Channel, Schema
from mcap.summary import Summary

from ..errors import InputError, LogDamagedError
from .rosbag_reader import RosbagFile, rosbags_reader_name
from .source import ChunkHook, Damage, McapFile, RawMessage, resolve_log

MCAP_READER = "ssmcheck mcap reader"
SQLITE_MAGIC = b"SQLite format 3\x00"
ROSBAG1_MAGIC = b"#ROSBAG V2.0"


class LogFile(Protocol):
    """What log reading needs of one opened file (McapFile and RosbagFile both are)."""

    path: Path
    index: int
    size: int
    summary: Summary | None
    channels: dict[int, Channel]
    schemas: dict[int, Schema]
    damage: list[Damage]
    crc_missing: bool

    @property
    def indexed(self) -> bool: ...

    def scan_channels(self) -> None: ...

    def messages(
        self,
        topics: Iterable[str] | None,
        damage: list[Damage] | None = None,
        hook: ChunkHook | None = None,
    ) -> Iterator[RawMessage]: ...


@dataclass(frozen=True)
class OpenedLog:
    """One LOG argument opened: its name, files, storage and reader, and the input files.

    data_files: the files whose bytes are the recording (hashed in the verdict); for a
    decompressed ``.mcap.zstd`` the compressed input, not the temporary copy.
    """

    name: str
    files: list[LogFile]
    storage: str
    reader: str
    data_files: list[Path]


def open_log(paths: Sequence[Path]) -> OpenedLog:
    """Detect the storage of a LOG argument and open its files."""
    if not paths:
        raise InputError("no log file given")
    first = Path(paths[0])
    name = first.name or str(first)
    if len(paths) == 1 and first.is_dir():
        meta = _bag_metadata(first)
        if meta is not None and (meta[0] != "mcap" or meta[1]):
            return _rosbags_log(name, first, _listed_files(first, meta[2]), _storage_name(meta))
        if meta is None and not any(first.glob("*.mcap")) and any(first.glob("*.db3")):
            dbs = sorted(first.glob("*.db3"))
            return _rosbags_files(name, dbs, "rosbag2 sqlite3")
    elif len(paths) == 1 and first.is_file():
        kind = _file_kind(first)
        if kind == "rosbag1":
            return _rosbags_files(name, [first], "rosbag1")
        if kind == "sqlite3":
            return _rosbags_files(name, [first], "rosbag2 sqlite3")
        if kind == "zstd":
            return _decompressed(name, first)
    return _mcap_log(paths)


def _mcap_log(paths: Sequence[Path]) -> OpenedLog:
    name, found = resolve_log([Path(p) for p in paths])
    files: list[LogFile] = [McapFile.open(p, i) for i, p in enumerate(found)]
    storage = "rosbag2 mcap" if any(Path(p).is_dir() for p in paths) else "mcap"
    return OpenedLog(name, files, storage, MCAP_READER, found)


def _rosbags_files(name: str, found: list[Path], storage: str) -> OpenedLog:
    files: list[LogFile] = [RosbagFile.open(p, [p], i) for i, p in enumerate(found)]
    return OpenedLog(name, files, storage, rosbags_reader_name(), found)


def _rosbags_log(name: str, directory: Path, data: list[Path], storage: str) -> OpenedLog:
    return OpenedLog(name, [RosbagFile.open(directory, data)], storage, rosbags_reader_name(), data)


def _file_kind(path: Path) -> str:
    try:
        with open(path, "rb") as f:
            head = f.read(16)
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror or exc}", file=str(path)) from None
    if head.startswith(b"#ROSBAG V") and not head.startswith(ROSBAG1_MAGIC):
        version = head[9:12].decode("ascii", "replace")
        raise InputError(f"ROS 1 bag format version {version} is not supported (only 2.0)", file=str(path))
    if head.startswith(ROSBAG1_MAGIC):
        if path.suffix != ".bag":
            raise InputError("a ROS 1 bag: name it *.bag to read it", file=str(path))
        return "rosbag1"
    if head.startswith(SQLITE_MAGIC):
        return "sqlite3"
    if head.startswith(b"\x28\xb5\x2f\xfd") and path.name.endswith(".zstd"):
        return "zstd"
    if path.suffix == ".bag" or path.suffix == ".db3":
        # the name says rosbag1 / sqlite3 but the start of the file does not: rosbags decides
        return "rosbag1" if path.suffix == ".bag" else "sqlite3"
    return "mcap"  # the MCAP reader names a file that is not MCAP either


def _bag_metadata(directory: Path) -> tuple[str, str, list[str]] | None:
    """(storage_identifier, compression_mode, relative_file_paths) of a rosbag2 directory."""
    meta = directory / "metadata.yaml"
    if not meta.is_file():
        return None
    try:
        info = yaml.safe_load(meta.read_text(encoding="utf-8"))["rosbag2_bagfile_information"]
        rel = info["relative_file_paths"]
        if not isinstance(rel, list) or not rel or not all(isinstance(r, str) for r in rel):
            raise ValueError("relative_file_paths must be a non-empty list of strings")
        storage = str(info.get("storage_identifier") or "mcap")
        mode = str(info.get("compression_mode") or "").lower()
    except Exception as exc:  # noqa: BLE001 - yaml errors, missing keys, wrong types
        raise InputError(f"invalid ROS 2 bag metadata: {exc}", file=str(meta)) from None
    if storage not in ("mcap", "sqlite3"):
        raise InputError(
            f"bag storage {storage!r} is not supported (mcap or sqlite3; see docs/log-format.md)",
            file=str(meta),
        )
    if mode not in ("", "none", "file", "message"):
        raise InputError(f"unknown compression_mode {mode!r}", file=str(meta))
    return storage, "" if mode == "none" else mode, rel


def _listed_files(directory: Path, rel: list[str]) -> list[Path]:
    out = []
    for r in rel:
        path = directory / r if (directory / r).is_file() else directory / Path(r).name
        if not path.is_file():
            raise InputError(f"split file {r!r} listed in metadata.yaml is missing", file=str(directory))
        out.append(path)
    return out


def _storage_name(meta: tuple[str, str, list[str]]) -> str:
    storage, mode, _ = meta
    return f"rosbag2 {storage}" + (f" (zstd {mode} compression)" if mode else "")


def _decompressed(name: str, path: Path) -> OpenedLog:
    """A lone zstd-compressed bag file: decompressed next to nothing (a temporary directory)."""
    import zstandard

    tmp = Path(tempfile.mkdtemp(prefix="ssmcheck-"))
    atexit.register(shutil.rmtree, tmp, True)
    out = tmp / path.name[: -len(".zstd")]
    try:
        with open(path, "rb") as src, open(out, "wb") as dst:
            zstandard.ZstdDecompressor().copy_stream(src, dst)
    except zstandard.ZstdError as exc:
        raise LogDamagedError(
            f"damaged zstd compression, nothing could be read: {exc}", file=str(path)
        ) from None
    if out.suffix == ".db3":
        return OpenedLog(
            name,
            [RosbagFile.open(out, [out])],
            "rosbag2 sqlite3 (zstd file compression)",
            rosbags_reader_name(),
            [path],
        )
    return OpenedLog(
        name,
        [McapFile.open(out)],
        "rosbag2 mcap (zstd file compression)",
        f"{MCAP_READER} (after zstd decompression)",
        [path],
    )


def merged_messages(
    files: Sequence[LogFile],
    topics: Iterable[str] | None,
    damage: dict[int, list[Damage]] | None = None,
    hook: ChunkHook | None = None,
) -> Iterator[RawMessage]:
    """Messages of all files on one timeline (log-time merge of the per-file streams).

    Damage found while reading file i is appended to damage[i]; `hook` sees each chunk's
    messages as it is loaded (source.ChunkHook; MCAP files only).
    """
    wanted = None if topics is None else list(topics)
    sinks = damage if damage is not None else {}
    streams = [f.messages(wanted, sinks.setdefault(f.index, []), hook) for f in files]
    if len(streams) == 1:
        return streams[0]
    return heapq.merge(*streams, key=lambda m: m.log_time)
