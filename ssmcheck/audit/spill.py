"""The cycles table spilled to disk: typed blocks in one Arrow IPC file in a private folder.

A long log's table is never held whole by the audit (issue 17): RowStore types each block of
rows once (type_frame, the typing of the cycles DataFrame) and appends it here. Readers take
the blocks back one at a time (the --cycles writer), or only some columns (intervals, counts,
the verdict), and the whole table only when asked (RecordingResult.cycles). `t` is not read
from the file: it is recomputed from stamp_ns and the recording's first stamp (first_ns, set
when the recording is summarised), as cycles_frame does. The folder is removed when the spill
is garbage-collected, at exit, or by remove().
"""

from __future__ import annotations

import bisect
import shutil
import tempfile
import weakref
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc

#: Integer / boolean / text columns of the cycles DataFrame; every other column is a float.
FRAME_INT_COLUMNS = ("stamp_ns", "cycle", "n_points", "n_dropped", "binding_point", "cloud_stamp_ns")
FRAME_BOOL_COLUMNS = ("close_range",)
FRAME_TEXT_COLUMNS = (
    "status",
    "segment",
    "body_region",
    "reason",
    "checked_velocity",
    "binding_velocity",
    "log",
    "event",
)


def type_frame(df: pd.DataFrame) -> pd.DataFrame:
    """The cycles DataFrame's dtypes, in place: int64, bool, text as Python objects."""
    for col in FRAME_INT_COLUMNS:
        df[col] = df[col].astype("int64")
    for col in FRAME_BOOL_COLUMNS:
        df[col] = df[col].astype(bool)
    for col in FRAME_TEXT_COLUMNS:
        df[col] = df[col].astype(object)
    return df


def _arrow_type(column: str) -> pa.DataType:
    if column in FRAME_INT_COLUMNS:
        return pa.int64()
    if column in FRAME_BOOL_COLUMNS:
        return pa.bool_()
    return pa.string() if column in FRAME_TEXT_COLUMNS else pa.float64()


def _text_values(col: pa.Array) -> np.ndarray:
    """A text column as Python strings, one object per distinct value (a status is 'ok' a
    million times: one string, not a million); nulls as None."""
    encoded = pc.dictionary_encode(col)
    values = np.asarray(encoded.dictionary.to_pylist() + [None], dtype=object)
    index = encoded.indices.fill_null(len(encoded.dictionary)).to_numpy(zero_copy_only=False)
    return values[index]


def _column_values(col: pa.Array, column: str) -> np.ndarray:
    if column in FRAME_TEXT_COLUMNS:
        return _text_values(col)
    if column in FRAME_INT_COLUMNS or column in FRAME_BOOL_COLUMNS:
        return col.to_numpy(zero_copy_only=False)
    return col.to_numpy(zero_copy_only=False).astype(np.float64, copy=False)  # nulls come back as NaN


class CycleSpill:
    """Typed blocks of the cycles table appended to an Arrow IPC file (see the module doc).

    n_rows: rows appended; columns: the table's columns (from the first block); first_ns: the
    stamp [ns] `t` counts from (None until the recording is summarised).
    """

    def __init__(self) -> None:
        self.folder = Path(tempfile.mkdtemp(prefix="ssmcheck-cycles-"))
        self.path = self.folder / "cycles.arrow"
        self._finalizer = weakref.finalize(self, shutil.rmtree, str(self.folder), True)
        self._writer: pa.ipc.RecordBatchFileWriter | None = None
        self._schema: pa.Schema | None = None
        self.columns: tuple[str, ...] = ()
        self.n_rows = 0
        self._starts: list[int] = []  # each block's first row's position
        self.first_ns: int | None = None

    def append(self, block: pd.DataFrame) -> None:
        """Append one typed block (type_frame's dtypes; the first fixes the columns)."""
        if self._schema is None:
            self.columns = tuple(block.columns)
            self._schema = pa.schema([(c, _arrow_type(c)) for c in self.columns])
            self._writer = pa.ipc.new_file(str(self.path), self._schema)
        assert self._writer is not None
        self._writer.write_batch(pa.RecordBatch.from_pandas(block, schema=self._schema, preserve_index=False))
        self._starts.append(self.n_rows)
        self.n_rows += len(block)

    def close(self, first_ns: int) -> None:
        """No more blocks; `t` counts from first_ns [ns]."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None
        self.first_ns = int(first_ns)

    def remove(self) -> None:
        """Delete the spill folder now (also done when the spill is garbage-collected)."""
        self._finalizer()

    @property
    def n_blocks(self) -> int:
        return len(self._starts)

    @property
    def removed(self) -> bool:
        return not self._finalizer.alive

    def _batches(self, first: int = 0, stop: int | None = None) -> Iterator[pa.RecordBatch]:
        """The blocks [first, stop) as read from the file (read, not memory-mapped: a mapped
        file's touched pages would count in the resident memory until it is unmapped)."""
        assert self._writer is None and self.first_ns is not None, "read before the spill was closed"
        with pa.OSFile(str(self.path)) as source:
            reader = pa.ipc.open_file(source)
            for i in range(first, reader.num_record_batches if stop is None else stop):
                yield reader.get_batch(i)

    def frame(self, columns: Sequence[str] | None = None) -> pd.DataFrame:
        """The table (or only `columns`, in that order), typed as the cycles DataFrame.

        Read block by block, each block's columns copied out, so that only those columns of
        the table are held, never the whole file."""
        if self._schema is None:
            raise ValueError("an empty spill has no table")
        wanted = list(self.columns if columns is None else columns)
        parts: dict[str, list[np.ndarray]] = {c: [] for c in wanted}
        for batch in self._batches():
            for c, values in self._values(batch, wanted).items():
                parts[c].append(np.array(values, copy=True))  # no view into the block's buffer
        return _frame({c: np.concatenate(parts[c]) for c in wanted}, wanted)

    def blocks(self, columns: Sequence[str] | None = None) -> Iterator[pd.DataFrame]:
        """The table block by block (as appended), each typed as the cycles DataFrame."""
        if self._schema is None:
            return
        wanted = list(self.columns if columns is None else columns)
        for batch in self._batches():
            yield _frame(self._values(batch, wanted), wanted)

    def row(self, position: int) -> pd.Series:
        """One row by its position in the table (0-based), every column."""
        if not 0 <= position < self.n_rows:
            raise IndexError(position)
        k = bisect.bisect_right(self._starts, position) - 1
        block = next(
            _frame(self._values(b, list(self.columns)), list(self.columns)) for b in self._batches(k, k + 1)
        )
        return block.iloc[position - self._starts[k]].rename(position)

    def _values(self, batch: pa.RecordBatch, wanted: list[str]) -> dict[str, np.ndarray]:
        """The wanted columns of one block as numpy arrays; `t` from stamp_ns and first_ns."""
        data = {c: _column_values(batch.column(c), c) for c in wanted if c != "t"}
        if "t" in wanted:  # recomputed as cycles_frame does, from the recording's first stamp
            stamps = batch.column("stamp_ns").to_numpy().astype("int64")
            data["t"] = (stamps - int(self.first_ns or 0)) / 1e9
        return data


def _frame(data: dict[str, np.ndarray], columns: list[str]) -> pd.DataFrame:
    """A DataFrame of these arrays with their dtypes (text stays Python objects, not `str`)."""
    return pd.DataFrame({c: pd.Series(data[c], dtype=data[c].dtype) for c in columns}, columns=columns)
