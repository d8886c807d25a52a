"""The recordings of a fleet and their cells: a directory tree, or a FLEET.toml list.

Directory: every recording found by `is_recording` (an .mcap file, or a ROS 2 bag directory
with metadata.yaml); its cell is `NAME.toml` beside it, else `cell.toml` in the bag
directory, else `cell.toml` in the recording's folder. FLEET.toml: `[[recording]]` tables
with `log` and `config` (paths relative to FLEET.toml) and an optional `cell` label.
A recording without a cell is kept with its `problem` set (the run goes on with the others).
"""

from __future__ import annotations

import os
import re
import tomllib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from ..errors import UsageError

#: Files that are one recording each; the readers' other storages are added here
#: (bag directories of any storage are found by their metadata.yaml).
RECORDING_SUFFIXES: tuple[str, ...] = (".mcap",)
BAG_METADATA = "metadata.yaml"
CELL_FILE = "cell.toml"


@dataclass(frozen=True)
class FleetEntry:
    """One recording of the fleet.

    rid: unique id (output folder and Parquet partition name); log, config: absolute paths
    (config None when no cell was found); cell: the cell's label; problem: why it cannot be
    audited (None when it can).
    """

    rid: str
    log: Path
    config: Path | None
    cell: str
    problem: str | None = None


def is_recording(path: Path) -> bool:
    """True for one recording: a file with a recording suffix, or a bag directory."""
    if path.is_dir():
        return (path / BAG_METADATA).is_file()
    return path.is_file() and path.suffix.lower() in RECORDING_SUFFIXES


def cell_of(log: Path) -> Path | None:
    """The cell configuration of a recording found in a directory (None: it has none)."""
    candidates = [log.with_suffix(".toml") if log.is_file() else log.parent / f"{log.name}.toml"]
    if log.is_dir():
        candidates.append(log / CELL_FILE)
    candidates.append(log.parent / CELL_FILE)
    return next((c for c in candidates if c.is_file()), None)


def discover(source: Path, exclude: Sequence[Path] = ()) -> list[FleetEntry]:
    """The fleet's recordings, in a stable order (sorted paths, or the FLEET.toml order)."""
    if source.is_file():
        if source.suffix.lower() != ".toml":
            raise UsageError("expected a directory of recordings or a FLEET.toml", file=str(source))
        return _from_list(source)
    if not source.is_dir():
        raise UsageError("no such file or directory", file=str(source))
    root = source.resolve()
    logs = list(_walk(root, [p.resolve() for p in exclude]))
    if not logs:
        raise UsageError("no recording found (.mcap files or bag directories)", file=str(source))
    entries = []
    for log, rid in zip(logs, unique_ids(root, logs)):
        config = cell_of(log)
        problem = None if config else f"{log}: no cell configuration ({_expected(log)})"
        entries.append(FleetEntry(rid, log, config, cell_label(root, config) if config else "-", problem))
    return entries


def _expected(log: Path) -> str:
    beside = log.with_suffix(".toml") if log.is_file() else log.parent / f"{log.name}.toml"
    return f"expected {beside.name} beside it or {CELL_FILE} in its folder"


def _walk(root: Path, exclude: Sequence[Path]) -> Iterable[Path]:
    for folder, dirs, files in os.walk(root):
        here = Path(folder)
        dirs.sort()
        keep = []
        for d in dirs:
            path = here / d
            if d.startswith(".") or path in exclude:
                continue
            if is_recording(path):
                yield path
            else:
                keep.append(d)
        dirs[:] = keep
        for f in sorted(files):
            if is_recording(here / f):
                yield here / f


def cell_label(root: Path, config: Path) -> str:
    """The cell's label: the config's path below root, without `.toml` and a final `/cell`."""
    try:
        rel = config.resolve().relative_to(root)
    except ValueError:
        rel = Path(config.name)
    parts = list(rel.with_suffix("").parts)
    if len(parts) > 1 and parts[-1] == "cell":
        parts = parts[:-1]
    return "/".join(parts) or "cell"


def unique_ids(root: Path, logs: Sequence[Path]) -> list[str]:
    """Safe, unique ids from the recordings' paths below root (`a/b.mcap` -> `a__b`)."""
    out: list[str] = []
    seen: set[str] = set()
    for log in logs:
        try:
            rel = log.resolve().relative_to(root)
        except ValueError:
            rel = Path(log.name)
        stem = rel.with_suffix("") if log.suffix.lower() in RECORDING_SUFFIXES else rel
        base = re.sub(r"[^A-Za-z0-9._-]+", "_", "__".join(stem.parts)).strip("._") or "recording"
        rid, n = base, 1
        while rid in seen:
            n += 1
            rid = f"{base}-{n}"
        seen.add(rid)
        out.append(rid)
    return out


def _from_list(path: Path) -> list[FleetEntry]:
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise UsageError(f"cannot read the fleet list: {exc}", file=str(path)) from None
    items = doc.get("recording")
    if not isinstance(items, list) or not items or not all(isinstance(i, dict) for i in items):
        raise UsageError(
            "expected one or more [[recording]] tables with log = ... config = ...", file=str(path)
        )
    root = path.resolve().parent
    logs, configs, labels = [], [], []
    for k, item in enumerate(items):
        log = item.get("log")
        if not isinstance(log, str) or not log:
            raise UsageError(f"[[recording]] #{k + 1}: `log` must be a path string", file=str(path))
        config = item.get("config")
        if config is not None and not isinstance(config, str):
            raise UsageError(f"[[recording]] #{k + 1}: `config` must be a path string", file=str(path))
        logs.append((root / log).resolve())
        configs.append((root / config).resolve() if config else None)
        labels.append(item.get("cell"))
    entries = []
    for log, config, label, rid in zip(logs, configs, labels, unique_ids(root, logs)):
        problem = None
        if config is None or not config.is_file():
            problem = f"{log}: no cell configuration" + (
                f" ({config} not found)" if config else " (no `config`)"
            )
        elif not log.exists():
            problem = f"{log}: no such file or directory"
        cell = str(label) if label else (cell_label(root, config) if config else "-")
        entries.append(FleetEntry(rid, log, config if problem is None else config, cell, problem))
    return entries
