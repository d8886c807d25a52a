"""Violation and unverifiable intervals: maximal runs of cycles in the typed cycles table."""

from __future__ import annotations

import re
from collections.abc import Iterator

import numpy as np
import pandas as pd

from ..logs.types import RecordingInfo
from .result import UnverifiableInterval, ViolationInterval


def violation_intervals(df: pd.DataFrame) -> list[ViolationInterval]:
    """Consecutive violating cycles as intervals, with peak utilisation and its binding."""
    out: list[ViolationInterval] = []
    for block in _runs(df, df["status"] == "violation"):
        util = np.maximum(
            block["utilisation"].to_numpy(float),
            np.nan_to_num(block["utilisation_measured"].to_numpy(float), nan=-np.inf),
        )
        i = int(np.argmax(util))
        peak = block.iloc[i]
        out.append(
            ViolationInterval(
                start_t=float(block["t"].iloc[0]),
                end_t=float(block["t"].iloc[-1]),
                start_ns=int(block["stamp_ns"].iloc[0]),
                end_ns=int(block["stamp_ns"].iloc[-1]),
                n_cycles=len(block),
                peak_utilisation=float(util[i]),
                peak_t=float(peak["t"]),
                segment=str(peak["segment"]),
                body_region=str(peak["body_region"]),
            )
        )
    return out


def unverifiable_intervals(
    df: pd.DataFrame, info: RecordingInfo, first_ns: int
) -> list[UnverifiableInterval]:
    """Runs of unverifiable cycles (split by reason) and the reader's gaps, in time order."""
    out: list[UnverifiableInterval] = []
    mask = df["status"] == "unverifiable"
    gaps = list(info.gaps)
    inside = [0] * len(gaps)  # cycles in each gap held a cloud too old (counted there, not twice)
    for block in _runs(df, mask, by=df["reason"].map(_reason_kind) if len(df) else None):
        lo, hi = int(block["stamp_ns"].iloc[0]), int(block["stamp_ns"].iloc[-1])
        g = next((k for k, x in enumerate(gaps) if x.start_ns <= lo and hi <= x.end_ns), None)
        if g is not None and str(block["reason"].iloc[0]).startswith("cloud too old"):
            inside[g] += len(block)
            continue
        out.append(
            UnverifiableInterval(
                start_t=float(block["t"].iloc[0]),
                end_t=float(block["t"].iloc[-1]),
                start_ns=int(block["stamp_ns"].iloc[0]),
                end_ns=int(block["stamp_ns"].iloc[-1]),
                n_cycles=len(block),
                reason=str(block["reason"].iloc[0]),
            )
        )
    for gap, n_inside in zip(gaps, inside):
        out.append(
            UnverifiableInterval(
                start_t=(gap.start_ns - first_ns) / 1e9,
                end_t=(gap.end_ns - first_ns) / 1e9,
                start_ns=int(gap.start_ns),
                end_ns=int(gap.end_ns),
                n_cycles=n_inside,
                reason=gap.reason,
            )
        )
    return sorted(out, key=lambda u: (u.start_ns, u.end_ns, u.reason))


_NUMBER = re.compile(r"\d+(\.\d+)?")


def _reason_kind(reason: object) -> str:
    """The reason with its numbers masked: consecutive cycles differing only in an age make one run."""
    return _NUMBER.sub("#", str(reason))


def _runs(df: pd.DataFrame, mask: pd.Series, by: pd.Series | None = None) -> Iterator[pd.DataFrame]:
    """Maximal runs of consecutive rows where mask holds (and `by` is constant)."""
    if not len(df):
        return
    m = mask.to_numpy(bool)
    key = by.to_numpy(object) if by is not None else None
    start = None
    for i in range(len(m) + 1):
        boundary = i == len(m) or not m[i] or (start is not None and key is not None and key[i] != key[start])
        if start is not None and boundary:
            yield df.iloc[start:i]
            start = None
        if i < len(m) and m[i] and start is None:
            start = i
