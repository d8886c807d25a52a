"""A LOG argument's files (one ``.mcap`` file or a ROS 2 bag directory) and file digests.

A directory is a ROS 2 bag: its ``metadata.yaml`` lists the split files (without it, every
``*.mcap`` in the directory, sorted by name). Imports errors only (source re-exports both).
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path

import yaml

from ..errors import InputError


def resolve_log(paths: Sequence[Path]) -> tuple[str, list[Path]]:
    """Files of one LOG argument in timeline order, and the recording's name.

    A directory is a ROS 2 bag: its metadata.yaml lists the split files (without it, every
    ``*.mcap`` in the directory, sorted by name).
    """
    if not paths:
        raise InputError("no log file given")
    files: list[Path] = []
    for p in (Path(x) for x in paths):
        if p.is_dir():
            files.extend(_bag_files(p))
        elif p.is_file():
            files.append(p)
        else:
            raise InputError("no such file or directory", file=str(p))
    first = Path(paths[0])
    return first.name or str(first), files


def _bag_files(directory: Path) -> list[Path]:
    meta = directory / "metadata.yaml"
    if not meta.is_file():
        found = sorted(directory.glob("*.mcap"))
        if not found:
            raise InputError("directory holds neither metadata.yaml nor .mcap files", file=str(directory))
        return found
    try:
        doc = yaml.safe_load(meta.read_text(encoding="utf-8"))
        info = doc["rosbag2_bagfile_information"]
        storage = info.get("storage_identifier", "mcap")
        rel = info["relative_file_paths"]
        if not isinstance(rel, list) or not all(isinstance(r, str) for r in rel) or not rel:
            raise ValueError("relative_file_paths must be a non-empty list of strings")
    except Exception as exc:  # yaml errors, missing keys, wrong types
        raise InputError(f"invalid ROS 2 bag metadata: {exc}", file=str(meta)) from None
    if storage != "mcap":
        raise InputError(f"bag storage {storage!r} is not supported (only mcap)", file=str(meta))
    out = []
    for r in rel:
        path = directory / Path(r).name if not (directory / r).is_file() else directory / r
        if not path.is_file():
            raise InputError(f"split file {r!r} listed in metadata.yaml is missing", file=str(meta))
        out.append(path)
    return out


def sha256_file(path: Path) -> str:
    """SHA-256 of a file's bytes, read in 1 MiB blocks."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
