"""The per-cycle table (`--cycles`): CSV or Parquet, CONTRACT §5 columns first.

Missing values are empty cells (CSV) or nulls (Parquet). Floats are written with Python's
shortest round-trip representation, so the text is deterministic and reads back exactly;
an infinite utilisation is written `inf`. A long log's table (spilled by the audit) is
written block by block (write_cycles_to), so writing it does not hold it (issue 17).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import BinaryIO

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
    """All recordings' cycles concatenated, with every contract column and stable dtypes.

    Holds the whole table: the --cycles writer streams it instead (write_cycles_to)."""
    frames = [r.cycles for r in _with_columns(results)]
    return _typed(pd.concat(frames, ignore_index=True) if frames else pd.DataFrame())


def _with_columns(results: list[RecordingResult]) -> list[RecordingResult]:
    return [r for r in results if r.cycle_column_names()]


def _typed(df: pd.DataFrame) -> pd.DataFrame:
    """The table's column order and dtypes (Int64, boolean, string, float) for `df`."""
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


def table_blocks(results: list[RecordingResult]) -> Iterator[pd.DataFrame]:
    """cycles_table(results) in consecutive pieces (each recording's blocks, in order), each
    with exactly the columns, dtypes and values of its rows in cycles_table.

    The whole table's dtypes follow from its recordings' dtypes alone (pandas' concat), so
    every block is concatenated with the recordings' empty heads before it is typed."""
    holding = _with_columns(results)
    heads = [next(iter(r.cycle_blocks())).head(0) for r in holding]
    for r in holding:
        for block in r.cycle_blocks():
            if len(block):
                yield _typed(pd.concat([*heads, block], ignore_index=True))


def _streamed(results: list[RecordingResult]) -> bool:
    """Whether the table is written block by block: some recording's table is spilled (a
    table held in memory is written whole, exactly as before)."""
    return any(r.spill is not None for r in _with_columns(results))


def cycles_bytes(results: list[RecordingResult], suffix: str) -> bytes:
    """The per-cycle table as the bytes of a `.csv` or `.parquet` file (the whole table)."""
    import io

    df = cycles_table(results)
    if suffix.lower() == ".csv":
        return df.to_csv(index=False, na_rep="", lineterminator="\n").encode("utf-8")
    buf = io.BytesIO()
    df.to_parquet(buf, index=False, engine="pyarrow")
    return buf.getvalue()


def write_cycles_to(fh: BinaryIO, results: list[RecordingResult], suffix: str) -> None:
    """Write the per-cycle table (`.csv` or `.parquet`) to a binary file object.

    A spilled table is streamed block by block (CSV: one header, the blocks' rows appended;
    Parquet: one row group per block), never held whole; the values, column order and dtypes
    are those of cycles_table, and a table held in memory gives exactly cycles_bytes."""
    if not _streamed(results):
        fh.write(cycles_bytes(results, suffix))
    elif suffix.lower() == ".csv":
        _stream_csv(fh, results)
    else:
        _stream_parquet(fh, results)


def _stream_csv(fh: BinaryIO, results: list[RecordingResult]) -> None:
    header = True
    for block in table_blocks(results):
        text = block.to_csv(index=False, header=header, na_rep="", lineterminator="\n")
        fh.write(text.encode("utf-8"))
        header = False


def _stream_parquet(fh: BinaryIO, results: list[RecordingResult]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    writer: pq.ParquetWriter | None = None
    try:
        for block in table_blocks(results):
            if writer is None:
                table = pa.Table.from_pandas(block, preserve_index=False)
                writer = pq.ParquetWriter(fh, table.schema, compression="snappy")
            else:
                table = pa.Table.from_pandas(block, schema=writer.schema, preserve_index=False)
            writer.write_table(table)
    finally:
        if writer is not None:
            writer.close()


def write_cycles(path: str | Path, results: list[RecordingResult]) -> None:
    """Write the per-cycle table to `path`: `.csv` or `.parquet` (other suffixes: UsageError)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise UsageError(
            f"the cycles table must end in .csv or .parquet, not {path.suffix or '(none)'!r}", file=str(path)
        )
    try:
        with open(path, "wb") as fh:
            write_cycles_to(fh, results, suffix)
    except OSError as exc:
        raise UsageError(f"cannot write the cycles table: {exc.strerror or exc}", file=str(path)) from None
