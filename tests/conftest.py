"""Shared test set-up: the repository root and tests/ on sys.path."""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for p in (ROOT, ROOT / "tests"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

# Reports carry their generation time; a fixed one keeps outputs byte-identical between runs
# (fleet executors, golden digests). Subprocesses and dask workers inherit it.
os.environ.setdefault("SOURCE_DATE_EPOCH", "1765929600")
