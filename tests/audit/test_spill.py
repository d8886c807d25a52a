"""The cycles table spilled to disk (issue 17): a RowStore holds at most one block, a spilled
result equals the table held in memory (the path before the spill), pickles with its table and
removes its spill folder.

The reference is the same log audited with the default block size (its table is one block,
never spilled: the in-memory path as before); the spilled run sets RowStore.ROW_BLOCK small.
"""

from __future__ import annotations

import gc
import math
import pickle
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ssmcheck.audit import audit_recording
from ssmcheck.audit.result import worst_cycle
from ssmcheck.audit.rows import RowStore, cycles_frame, drop_sink_only, empty_row
from ssmcheck.audit.spill import FRAME_TEXT_COLUMNS
from ssmcheck.config import load_config
from ssmcheck.logs.types import Cycle
from ssmcheck.report.verdict import build_verdict, dumps
from ssmcheck.robot import RobotModel

from .calibrated import reference_utilisation, write_calibrated_log, write_cell

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "sample_logs" / "handover_mixed_fault_sign"  # 3 violation intervals
BLOCK = 64


def _cycle(k: int) -> Cycle:
    return Cycle(
        k, 1_000_000_000 + k * 5_000_000, None, None, None, np.zeros((k % 3, 3)), np.zeros(k % 3, int)
    )


def test_store_holds_at_most_one_block_in_memory():
    store = RowStore(block_rows=50)
    for k in range(1234):
        store.add(empty_row("x.mcap", _cycle(k), 1_000_000_000))
        assert len(store.pending) < 50  # the pending block only; the rest is on disk
    assert len(store) == 1234 and store.spill is not None and store.spill.n_blocks == 24
    spill = store.finish(1_000_000_000)
    assert spill is store.spill and spill.n_blocks == 25 and spill.n_rows == 1234 and not store.pending
    # the independent reference: all rows typed at once by cycles_frame
    rows = [drop_sink_only(empty_row("x.mcap", _cycle(k), 1_000_000_000)) for k in range(1234)]
    pd.testing.assert_frame_equal(spill.frame(), cycles_frame(rows, 1_000_000_000), check_exact=True)
    assert spill.frame(["t"])["t"].iloc[-1] == pytest.approx(1233 * 0.005, abs=1e-12)


def test_a_short_table_is_not_spilled():
    store = RowStore(block_rows=50)
    for k in range(50 - 1):
        store.add(empty_row("x.mcap", _cycle(k), 0))
    table = store.finish(0)
    assert store.spill is None and isinstance(table, pd.DataFrame) and len(table) == 49


def _audit(log: Path, cell: Path, block: int | None, monkeypatch: pytest.MonkeyPatch):
    if block is not None:
        monkeypatch.setattr(RowStore, "ROW_BLOCK", block)
    cfg = load_config(cell)
    result = audit_recording(log, cfg, RobotModel.from_config(cfg))
    monkeypatch.undo()
    return result


def _calibrated(folder: Path, targets: list[float], cloud_period: float) -> tuple[Path, Path]:
    cell = write_cell(folder)
    cfg = load_config(cell)
    u0 = reference_utilisation(cfg, RobotModel.from_config(cfg))
    log = folder / "long.mcap"
    write_calibrated_log(log, targets, u0, cloud_period=cloud_period)
    return log, cell


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    """Violations (utilisation 1.2 and 1.05), 360 cycles."""
    return _calibrated(tmp_path_factory.mktemp("spill"), [0.3, 0.9, 1.2, 0.5, 1.05, 0.7] * 60, 0.1)


@pytest.fixture(scope="module")
def gaps(tmp_path_factory):
    """Clouds 0.7 s apart: the state cycles between them hold a cloud too old (unverifiable,
    reasons that differ in their numbers), some clouds violate; about 1,700 cycles."""
    return _calibrated(tmp_path_factory.mktemp("gaps"), [0.4, 1.2, 0.6] * 8, 0.7)


@pytest.fixture(scope="module", params=["calibrated", "gaps", "sample"])
def pair(request, calibrated, gaps):
    """(held, spilled): one log audited with its table in memory, and spilled in blocks."""
    logs = {
        "calibrated": calibrated,
        "gaps": gaps,
        "sample": (SAMPLE.with_suffix(".mcap"), SAMPLE.with_suffix(".toml")),
    }
    log, cell = logs[request.param]
    with pytest.MonkeyPatch.context() as mp:
        held = _audit(log, cell, None, mp)
        spilled = _audit(log, cell, BLOCK, mp)
    assert held.spill is None and spilled.spill is not None
    assert spilled.spill.n_blocks == math.ceil(len(held.cycles) / BLOCK) > 3
    return held, spilled


def test_the_summary_of_a_spilled_table_equals_the_held_one(pair):
    held, spilled = pair
    assert spilled.violations == held.violations and spilled.unverifiable == held.unverifiable
    assert spilled.exit_status == held.exit_status
    assert spilled.counts() == held.counts() and spilled.event_counts() == held.event_counts()
    # and both as counted from the table itself, row by row
    df = held.cycles
    events = df["event"].astype(str).str.split("+")
    assert held.event_counts() == {
        e: int(events.map(lambda p, e=e: e in p).sum()) for e in ("cloud", "command", "state")
    }
    assert held.counts()["violations"] == int((df["status"] == "violation").sum())
    assert held.counts()["cycles"] == len(df) and spilled.n_cycles == len(df)
    _assert_same_row(spilled.worst_row(), worst_cycle(held.cycles))
    # the verdict reads columns and rows, never the whole table (it stays on disk)
    assert dumps(build_verdict([spilled])) == dumps(build_verdict([held]))
    assert spilled.__dict__["_cycles"] is None

    assert len(held.cycles) > 4 * BLOCK


def test_the_logs_cover_violations_and_unverifiable_runs(calibrated, gaps):
    # the comparisons above cover both kinds of interval (and a run split by its reason)
    with pytest.MonkeyPatch.context() as mp:
        viol, unv = _audit(*calibrated, None, mp), _audit(*gaps, None, mp)
    assert len(viol.violations) >= 100 and len(unv.unverifiable) >= 10 and unv.violations


def _assert_same_row(a: dict | None, b: dict | None) -> None:
    """Equal rows: the same keys, values of the same type, equal or both NaN."""
    assert a is not None and b is not None and list(a) == list(b)
    for key in a:
        assert type(a[key]) is type(b[key]), key
        assert a[key] == b[key] or (a[key] != a[key] and b[key] != b[key]), key


def test_columns_and_rows_read_from_the_spill_equal_the_table(pair):
    held, spilled = pair
    df = held.cycles
    for cols in (["status", "t"], ["event", "n_points", "utilisation"], ["no_such_column", "stamp_ns"]):
        pd.testing.assert_frame_equal(
            spilled.cycle_columns(cols), df[[c for c in cols if c in df]], check_exact=True
        )
    for i in (0, BLOCK - 1, BLOCK, len(df) - 1):
        pd.testing.assert_series_equal(spilled.cycle_row(i), df.iloc[i], check_exact=True)
    pd.testing.assert_frame_equal(pd.concat(spilled.cycle_blocks(), ignore_index=True), df, check_exact=True)
    assert spilled.n_cycles == len(df) and spilled.__dict__["_cycles"] is None


def test_lazily_loaded_cycles_equal_the_held_table(pair):
    held, spilled = pair
    pd.testing.assert_frame_equal(spilled.cycles, held.cycles, check_exact=True)
    assert list(spilled.cycles.dtypes) == list(held.cycles.dtypes)
    for col in FRAME_TEXT_COLUMNS:  # the same Python values (str, no None for NaN)
        assert [type(v) for v in spilled.cycles[col]] == [type(v) for v in held.cycles[col]], col
    assert spilled.cycles is spilled.cycles  # loaded once, then held


def test_pickling_a_spilled_result_ships_its_table(pair):
    held, spilled = pair
    data = pickle.dumps(spilled)
    assert str(spilled.spill.folder).encode() not in data  # no reference to this process's file
    back = pickle.loads(data)
    assert back.spill is None
    pd.testing.assert_frame_equal(back.cycles, held.cycles, check_exact=True)
    assert back.violations == held.violations and back.counts() == held.counts()


def test_the_spill_folder_is_removed_with_the_result(calibrated):
    with pytest.MonkeyPatch.context() as mp:
        result = _audit(*calibrated, BLOCK, mp)
    folder = result.spill.folder
    assert (folder / "cycles.arrow").is_file()
    del result
    gc.collect()
    assert not folder.exists()


def test_remove_deletes_the_spill_now():
    store = RowStore(block_rows=10)
    for k in range(25):
        store.add(empty_row("x.mcap", _cycle(k), 0))
    spill = store.finish(0)
    assert spill.folder.is_dir() and not spill.removed
    spill.remove()
    assert not spill.folder.exists() and spill.removed


def test_a_spill_that_cannot_be_written_is_one_clear_error(tmp_path, monkeypatch):
    # no room or no right in the temporary folder: exit 2 with one line naming the folder and
    # the OS error, not an internal error (exit 4) nor a verdict without its table
    from click.testing import CliRunner

    from ssmcheck.cli import main

    missing = tmp_path / "no-such-folder"
    monkeypatch.setattr(RowStore, "ROW_BLOCK", BLOCK)
    monkeypatch.setattr("tempfile.tempdir", str(missing))  # as TMPDIR=missing, without fallback
    res = CliRunner().invoke(main, ["verify", f"{SAMPLE}.mcap", "--config", f"{SAMPLE}.toml", "-q"])
    assert res.exit_code == 2, res.output
    lines = [line for line in res.stderr.splitlines() if line.strip()]
    assert len(lines) == 1
    assert "cycles table's temporary file" in lines[0] and str(missing) in lines[0]


# ----------------------------------------------------------------------------- spill_block

_NUMBER = st.one_of(
    st.none(),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(2**40), 2**40),
    st.just(-0.0),
)


@st.composite
def _rows(draw):
    """Rows as the auditor makes them and worse: None, NaN, ints in number columns, bools."""
    from ssmcheck.audit.result import CYCLE_COLUMNS
    from ssmcheck.audit.rows import EXTRA_COLUMNS
    from ssmcheck.audit.spill import FRAME_BOOL_COLUMNS, FRAME_INT_COLUMNS

    n = draw(st.integers(1, 12))
    # a column is all None in some blocks, all ints in others: untyped inference differs there
    style = {c: draw(st.sampled_from(["mixed", "none", "ints"])) for c in CYCLE_COLUMNS + EXTRA_COLUMNS}
    rows = []
    for k in range(n):
        row = {}
        for c in CYCLE_COLUMNS + EXTRA_COLUMNS:
            if c in FRAME_INT_COLUMNS:
                row[c] = draw(st.integers(-(2**62), 2**62))
            elif c in FRAME_BOOL_COLUMNS:
                row[c] = draw(st.one_of(st.booleans(), st.none()))
            elif c in FRAME_TEXT_COLUMNS:
                row[c] = draw(st.one_of(st.none(), st.sampled_from(["ok", "violation", "x"])))
            elif style[c] == "none":
                row[c] = None
            elif style[c] == "ints":
                row[c] = draw(st.integers(-1000, 1000))
            else:
                row[c] = draw(_NUMBER)
        rows.append(row)
    return rows


def _stored(block: pd.DataFrame):
    """What CycleSpill writes of a block."""
    import pyarrow as pa

    from ssmcheck.audit.spill import _arrow_type

    schema = pa.schema([(c, _arrow_type(c)) for c in block.columns])
    return pa.RecordBatch.from_pandas(block, schema=schema, preserve_index=False)


@settings(max_examples=300, deadline=None)
@given(rows=_rows(), renumber=st.booleans())
def test_spill_block_stores_what_the_untyped_block_stored(rows, renumber):
    # the reference is the block's former typing, type_frame(rows_frame(rows)); the spill must
    # write the same Arrow columns (nulls, NaN, signed zeros, ints as floats) bit for bit
    from ssmcheck.audit.rows import rows_frame, spill_block
    from ssmcheck.audit.spill import type_frame

    cycles = [7 + k for k in range(len(rows))] if renumber else None
    reference = [{**r, "cycle": c} for r, c in zip(rows, cycles)] if renumber else rows
    expected = _stored(type_frame(rows_frame(reference)))
    got = _stored(spill_block(rows, cycles))
    assert got.schema == expected.schema
    for a, b in zip(got.columns, expected.columns):
        assert a.equals(b), (a, b)
        assert a.cast(a.type).to_pylist().__repr__() == b.to_pylist().__repr__()  # -0.0, NaN


def test_rows_added_with_their_number_are_not_changed():
    # the merged table renumbers a window's rows beside them: an outcome merged twice (the
    # fleet's in-process executor) must find its rows as they were
    rows = [drop_sink_only(empty_row("x.mcap", _cycle(k), 0)) for k in range(120)]
    before = [dict(r) for r in rows]
    for block in (50, 1000):  # spilled, and held in memory
        store = RowStore(block_rows=block)
        for k, row in enumerate(rows):
            store.add(row, cycle=1000 + k)
        table = store.finish(0)
        frame = table.frame() if not isinstance(table, pd.DataFrame) else table
        assert list(frame["cycle"]) == list(range(1000, 1120))
        assert rows == before


@settings(max_examples=60, deadline=None)
@given(
    sizes=st.lists(st.integers(0, 130), min_size=1, max_size=5),
    typed=st.lists(st.booleans(), min_size=5, max_size=5),
)
def test_windows_added_as_columns_make_the_blocks_of_rows_added_one_by_one(sizes, typed):
    # a worker sends a window of more than one block typed (spill_columns); the merged spill
    # must hold the same blocks, at the same row boundaries, as the rows added one by one
    import pyarrow as pa

    from ssmcheck.audit.rows import spill_columns

    block = 50
    windows = [[drop_sink_only(empty_row("x.mcap", _cycle(k), 0)) for k in range(n)] for n in sizes]
    one_by_one, mixed = RowStore(block_rows=block), RowStore(block_rows=block)
    for rows, as_columns in zip(windows, typed):
        for row in rows:
            one_by_one.add(row, cycle=len(one_by_one))
        if as_columns and len(rows) > block:
            columns = spill_columns(rows)
            kept = {c: v.copy() for c, v in columns.items()}
            mixed.add_columns(columns)
            for c in kept:  # the window's own columns are not changed (merged twice: fleet)
                nan = kept[c].dtype.kind == "f"
                assert np.array_equal(kept[c], columns[c], equal_nan=nan), c
        else:
            for row in rows:
                mixed.add(row, cycle=len(mixed))
    a, b = one_by_one.finish(0), mixed.finish(0)
    if isinstance(a, pd.DataFrame):
        pd.testing.assert_frame_equal(a, b, check_exact=True)
        return
    assert a.n_blocks == b.n_blocks and a._starts == b._starts
    for x, y in zip(a._batches(), b._batches()):
        assert pa.Table.from_batches([x]).equals(pa.Table.from_batches([y]))


def test_add_columns_takes_more_than_one_block_only():
    from ssmcheck.audit.rows import spill_columns

    rows = [drop_sink_only(empty_row("x.mcap", _cycle(k), 0)) for k in range(50)]
    with pytest.raises(ValueError):
        RowStore(block_rows=50).add_columns(spill_columns(rows))
