"""The per-cycle table (`--cycles`): CSV or Parquet, CONTRACT §5 columns first.

Missing values are empty cells (CSV) or nulls (Parquet). Floats are written with Python's
shortest round-trip representation, so the text is deterministic and reads back exactly;
an infinite utilisation is written `inf`.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import pandas as pd

from ..audit.result import CYCLE_COLUMNS, RecordingResult
from ..errors import UsageError

#: CONTRACT §5 columns, in the contract's order; they come first in every table.
CONTRACT_COLUMNS = (
    "log",
    "t",
    "stamp_ns",
    "status",
    "delta",
    "utilisation",
    "margin",
    "min_distance",
    "segment",
    "body_region",
    "delta_ssm",
    "delta_pfl",
    "utilisation_measured",
    "delta_applied",
    "r",
    "n_points",
    "n_dropped",
    "reason",
    "event",
    "cloud_stamp_ns",
    "cloud_age",
    "binding_distance",
    "d_eff",
    "S_h",
    "S_r",
    "S_s",
    "radius",
    "v_pfl",
)

INT_COLUMNS = ("cycle", "stamp_ns", "n_points", "n_dropped", "cloud_stamp_ns")
BOOL_COLUMNS = ("close_range",)
TEXT_COLUMNS = ("log", "status", "segment", "body_region", "checked_velocity", "reason", "event")
SUFFIXES = (".csv", ".parquet")


def column_order(columns: Iterable[str]) -> list[str]:
    """Contract columns, then the other CYCLE_COLUMNS, then any extra column (sorted)."""
    present = list(dict.fromkeys(columns))
    first = [c for c in CONTRACT_COLUMNS if c in present]
    evidence = [c for c in CYCLE_COLUMNS if c in present and c not in first]
    extra = sorted(c for c in present if c not in first and c not in evidence)
    return first + evidence + extra


def cycles_table(results: list[RecordingResult]) -> pd.DataFrame:
    """All recordings' cycles concatenated, with every contract column and stable dtypes."""
    frames = [r.cycles for r in results if r.cycles is not None and len(r.cycles.columns)]
    df = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    for col in CYCLE_COLUMNS:
        if col not in df:
            df[col] = pd.Series([None] * len(df), dtype=object)
    df = df[column_order(df.columns)].copy()
    for col in INT_COLUMNS:
        df[col] = pd.to_numeric(df[col], errors="coerce").astype("Int64")
    for col in BOOL_COLUMNS:
        df[col] = df[col].astype("boolean")
    for col in TEXT_COLUMNS:
        df[col] = df[col].astype("string")
    for col in df.columns:
        if col not in INT_COLUMNS + BOOL_COLUMNS + TEXT_COLUMNS and df[col].dtype == object:
            df[col] = pd.to_numeric(df[col], errors="coerce").astype(float)
    return df


def cycles_bytes(results: list[RecordingResult], suffix: str) -> bytes:
    """The per-cycle table as the bytes of a `.csv` or `.parquet` file (for atomic writing)."""
    import io

    df = cycles_table(results)
    if suffix.lower() == ".csv":
        return df.to_csv(index=False, na_rep="", lineterminator="\n").encode("utf-8")
    buf = io.BytesIO()
    df.to_parquet(buf, index=False, engine="pyarrow")
    return buf.getvalue()


def write_cycles(path: str | Path, results: list[RecordingResult]) -> None:
    """Write the per-cycle table to `path`: `.csv` or `.parquet` (other suffixes: UsageError)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise UsageError(
            f"the cycles table must end in .csv or .parquet, not {path.suffix or '(none)'!r}", file=str(path)
        )
    df = cycles_table(results)
    try:
        if suffix == ".csv":
            df.to_csv(path, index=False, na_rep="", lineterminator="\n")
        else:
            df.to_parquet(path, index=False, engine="pyarrow")
    except OSError as exc:
        raise UsageError(f"cannot write the cycles table: {exc.strerror or exc}", file=str(path)) from None
