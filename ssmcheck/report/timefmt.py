"""Times in the report: UTC (ISO 8601, from stamp_ns) beside seconds since the first message."""

from __future__ import annotations

import datetime as _dt
import math
import os
from typing import Any


def utc(stamp_ns: Any, digits: int = 3) -> str:
    """A stamp [ns since the Unix epoch] as ISO 8601 UTC with `digits` decimals, e.g.
    2024-05-31T16:08:38.214Z ("—" when unknown)."""
    if stamp_ns is None or (isinstance(stamp_ns, float) and not math.isfinite(stamp_ns)):
        return "—"
    ns = int(stamp_ns)
    seconds, frac = divmod(ns, 1_000_000_000)
    base = _dt.datetime.fromtimestamp(seconds, _dt.UTC).strftime("%Y-%m-%dT%H:%M:%S")
    if digits <= 0:
        return base + "Z"
    return f"{base}.{frac:09d}"[: len(base) + 1 + digits] + "Z"


def now_utc() -> str:
    """The current time, ISO 8601 UTC to the second; SOURCE_DATE_EPOCH [s] when set (the
    reproducible-builds convention: a report regenerated from the same inputs is byte-identical)."""
    epoch = os.environ.get("SOURCE_DATE_EPOCH", "").strip()
    now = _dt.datetime.fromtimestamp(int(epoch), _dt.UTC) if epoch.isdigit() else _dt.datetime.now(_dt.UTC)
    return now.replace(microsecond=0).isoformat().replace("+00:00", "Z")


def seconds(value: Any) -> str:
    """A duration [s] with a unit that reads well (ms below 1 s)."""
    if value is None or not math.isfinite(float(value)):
        return "—"
    v = float(value)
    if abs(v) < 1.0:
        return f"{v * 1000:.0f} ms"
    if abs(v) < 120:
        return f"{v:.3f} s"
    return f"{v:.1f} s ({v / 60:.1f} min)"
