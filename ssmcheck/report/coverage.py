"""How much of a recording was actually verified (the verdict's `coverage`, the report's strip).

One function, `coverage(result)`, computes every number from the cycles table and the
unverifiable intervals, so that the JSON, the report and the strip cannot disagree.

The audited span runs from the first cloud to the last cycle. Each cycle stands for the time
from its stamp to the next cycle's stamp (the last cycle ends the span). A stretch is
unverifiable when its cycle is unverifiable or when it lies in an unverifiable interval (a
camera dropout, a salvaged tail); everything else in the span was verified (ok or violating).
So verified + unverifiable = audited exactly (in integer nanoseconds).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..audit.result import RecordingResult

#: The columns of the cycles table coverage reads.
COVERAGE_COLUMNS = ("stamp_ns", "status", "reason", "event")


@dataclass(frozen=True)
class Stretch:
    """A piece of the timeline: [start_ns, end_ns) and what it is ("verified"/"unverifiable")."""

    start_ns: int
    end_ns: int
    kind: str


@dataclass(frozen=True)
class Coverage:
    """Coverage of one recording; times [s], stamps [ns].

    first_ns: the recording's first message; first_cloud_ns / last_cycle_ns: the audited span
    (None without a cycle). by_reason: unverifiable seconds per reason inside the span (the
    reasons may overlap, so their sum can exceed unverifiable_s). stretches: the span cut into
    verified / unverifiable pieces, in time order (for the timeline strip).
    """

    first_ns: int
    first_cloud_ns: int | None
    last_cycle_ns: int | None
    audited_s: float
    verified_s: float
    unverifiable_s: float
    before_first_cloud_s: float
    by_reason: dict[str, float] = field(default_factory=dict)
    stretches: tuple[Stretch, ...] = ()

    def as_json(self) -> dict[str, float]:
        """The verdict's `coverage` object."""
        return {
            "audited_s": self.audited_s,
            "verified_s": self.verified_s,
            "unverifiable_s": self.unverifiable_s,
            "before_first_cloud_s": self.before_first_cloud_s,
        }

    @property
    def verified_share(self) -> float:
        """verified / audited (0 when nothing was audited)."""
        return self.verified_s / self.audited_s if self.audited_s > 0 else 0.0


def _first_cloud_index(df: pd.DataFrame) -> int:
    """Row of the first cycle that has a cloud (every row is a cloud unless `event` says so)."""
    if "event" in df:
        has_cloud = df["event"].astype(str).str.contains("cloud", regex=False).to_numpy()
        if has_cloud.any():
            return int(np.argmax(has_cloud))
        return len(df)
    return 0


def _union(pieces: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """Sorted, merged [start, end) pieces (empty ones dropped)."""
    out: list[tuple[int, int]] = []
    for a, b in sorted(p for p in pieces if p[1] > p[0]):
        if out and a <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], b))
        else:
            out.append((a, b))
    return out


def _clip(pieces: list[tuple[int, int]], lo: int, hi: int) -> list[tuple[int, int]]:
    return [(max(a, lo), min(b, hi)) for a, b in pieces if min(b, hi) > max(a, lo)]


def _measure(pieces: list[tuple[int, int]]) -> int:
    return sum(b - a for a, b in pieces)


def _unverifiable_pieces(result: RecordingResult, df: pd.DataFrame) -> dict[str, list[tuple[int, int]]]:
    """Per reason, the [start, end) pieces [ns] that could not be checked."""
    out: dict[str, list[tuple[int, int]]] = {}
    stamps = df["stamp_ns"].to_numpy(dtype=np.int64)
    status = df["status"].astype(str).to_numpy()
    reasons = df["reason"].fillna("").astype(str).to_numpy() if "reason" in df else [""] * len(df)
    for i in np.flatnonzero(status[:-1] == "unverifiable"):
        reason = reasons[i] or "not verifiable"
        out.setdefault(reason, []).append((int(stamps[i]), int(stamps[i + 1])))
    for u in result.unverifiable:
        out.setdefault(u.reason or "not verifiable", []).append((int(u.start_ns), int(u.end_ns)))
    return out


def coverage(result: RecordingResult) -> Coverage:
    """The coverage of one audited recording (see the module docstring)."""
    df = result.cycle_columns(COVERAGE_COLUMNS)  # not the whole table (issue 17)
    if len(df):
        df = df.sort_values("stamp_ns", kind="stable")
    first_ns = result.info.first_ns
    if first_ns is None:
        first_ns = int(df["stamp_ns"].iloc[0]) if len(df) else 0
    k = _first_cloud_index(df) if len(df) else 0
    if k >= len(df):
        last = result.info.last_ns if result.info.last_ns is not None else first_ns
        return Coverage(first_ns, None, None, 0.0, 0.0, 0.0, max(0, last - first_ns) / 1e9)
    span = df.iloc[k:]
    lo, hi = int(span["stamp_ns"].iloc[0]), int(span["stamp_ns"].iloc[-1])
    per_reason = {r: _union(_clip(p, lo, hi)) for r, p in _unverifiable_pieces(result, span).items()}
    per_reason = {r: p for r, p in per_reason.items() if p}
    bad = _union([piece for p in per_reason.values() for piece in p])
    unverifiable_ns = _measure(bad)
    audited_ns = hi - lo
    return Coverage(
        first_ns=first_ns,
        first_cloud_ns=lo,
        last_cycle_ns=hi,
        audited_s=audited_ns / 1e9,
        verified_s=(audited_ns - unverifiable_ns) / 1e9,
        unverifiable_s=unverifiable_ns / 1e9,
        before_first_cloud_s=max(0, lo - first_ns) / 1e9,
        by_reason={r: _measure(p) / 1e9 for r, p in sorted(per_reason.items())},
        stretches=_stretches(lo, hi, bad),
    )


def _stretches(lo: int, hi: int, bad: list[tuple[int, int]]) -> tuple[Stretch, ...]:
    out: list[Stretch] = []
    at = lo
    for a, b in bad:
        if a > at:
            out.append(Stretch(at, a, "verified"))
        out.append(Stretch(a, b, "unverifiable"))
        at = b
    if hi > at:
        out.append(Stretch(at, hi, "verified"))
    return tuple(out)
