"""The content-addressed result cache of the fleet (one entry per audited recording).

An entry's key is the SHA-256 of everything its outputs depend on: the log's files and their
SHA-256, the resolved configuration's hash, the robot model's hash, the ssmcheck and dependency
versions, the rule identity (verdict format, criterion, rule version), and the paths the
verdict records (so a moved log is re-audited rather than reported under its old path).

Layout: CACHE/<key[:2]>/<key>/ holds the recording's outputs (verdict.json, cycles.parquet,
summary.json, report/...) plus MANIFEST.json (the SHA-256 of every file) and MANIFEST.sha256
(the SHA-256 of MANIFEST.json). An entry is used only when both check out; a corrupt or
partial entry is treated as absent (recomputed and replaced). Entries are written in a
temporary folder and renamed into place, so a reader never sees half an entry.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import Any

#: Bump when the layout of an entry changes.
CACHE_FORMAT = 1
MANIFEST = "MANIFEST.json"
MANIFEST_HASH = "MANIFEST.sha256"


def default_cache_dir() -> Path:
    """$XDG_CACHE_HOME/ssmcheck, else ~/.cache/ssmcheck."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "ssmcheck"


def canonical(data: Any) -> bytes:
    """Canonical JSON bytes (sorted keys, no whitespace) of plain data."""
    return json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=False).encode("utf-8")


def cache_key(ingredients: Mapping[str, Any]) -> str:
    """The entry key: SHA-256 of the canonical JSON of what the outputs depend on."""
    return hashlib.sha256(canonical({"cache_format": CACHE_FORMAT, **ingredients})).hexdigest()


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _files(folder: Path) -> list[str]:
    """Every regular file below folder, as sorted POSIX paths relative to it."""
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())


def entry_dir(cache_dir: Path, key: str) -> Path:
    return cache_dir / key[:2] / key


def lookup(cache_dir: Path, key: str) -> Path | None:
    """The entry's folder when it exists and every hash checks out, else None."""
    folder = entry_dir(cache_dir, key)
    try:
        text = (folder / MANIFEST).read_bytes()
        if hashlib.sha256(text).hexdigest() != (folder / MANIFEST_HASH).read_text(encoding="ascii").strip():
            return None
        manifest = json.loads(text)
        files: dict[str, str] = manifest["files"]
        if manifest.get("key") != key or not files:
            return None
        present = set(_files(folder)) - {MANIFEST, MANIFEST_HASH}
        if present != set(files):
            return None
        if any(_sha256(folder / rel) != digest for rel, digest in files.items()):
            return None
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return folder


def store(cache_dir: Path, key: str, staged: Path) -> Path | None:
    """Copy the staged outputs into a new entry (replacing a corrupt one); None when it fails.

    A cache that cannot be written only costs the re-use; it never fails the audit.
    """
    final = entry_dir(cache_dir, key)
    tmp = final.parent / f".tmp-{key[:16]}-{uuid.uuid4().hex}"
    try:
        shutil.copytree(staged, tmp)
        manifest = canonical({"key": key, "files": {rel: _sha256(tmp / rel) for rel in _files(tmp)}})
        (tmp / MANIFEST).write_bytes(manifest)
        (tmp / MANIFEST_HASH).write_text(hashlib.sha256(manifest).hexdigest() + "\n", encoding="ascii")
        if final.exists():
            shutil.rmtree(final)
        os.replace(tmp, final)
    except OSError:
        shutil.rmtree(tmp, ignore_errors=True)
        return None
    return final


def restore(entry: Path, staged: Path) -> None:
    """Copy an entry's outputs (without its manifest) into the empty staging folder."""
    for rel in _files(entry):
        if rel in (MANIFEST, MANIFEST_HASH):
            continue
        target = staged / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(entry / rel, target)
