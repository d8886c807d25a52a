"""The crash file of an internal error: traceback, command line and versions (CONTRACT §1, exit 4).

Written under the user's cache directory ($XDG_CACHE_HOME/ssmcheck/crashes, else
~/.cache/ssmcheck/crashes), falling back to the system temporary directory; never raises.
"""

from __future__ import annotations

import os
import platform
import sys
import tempfile
import time
import traceback
from importlib import metadata
from pathlib import Path

#: Distributions whose versions a crash file records.
_VERSIONS = ("ssmcheck", "numpy", "pin", "mcap", "mcap-ros2-support", "numba", "click")


def _versions() -> list[str]:
    out = [f"python {sys.version.split()[0]} on {platform.platform()}"]
    for name in _VERSIONS:
        try:
            out.append(f"{name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            out.append(f"{name} (not installed)")
    return out


def _candidate_dirs() -> list[Path]:
    cache = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return [Path(cache) / "ssmcheck" / "crashes", Path(tempfile.gettempdir())]


def write_crash_report(argv: list[str]) -> str:
    """Write the active exception's traceback and the versions; the file's path (or a note)."""
    text = "\n".join(
        [
            "ssmcheck internal error",
            "command: " + " ".join(argv),
            *_versions(),
            "",
            traceback.format_exc(),
        ]
    )
    stamp = time.strftime("%Y%m%dT%H%M%S", time.gmtime())
    for folder in _candidate_dirs():
        try:
            folder.mkdir(parents=True, exist_ok=True)
            fd, name = tempfile.mkstemp(prefix=f"ssmcheck-crash-{stamp}-", suffix=".txt", dir=folder)
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(text)
            return name
        except OSError:
            continue
    return "(no crash file could be written; traceback follows)\n" + text
