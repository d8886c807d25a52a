"""The cycles table written block by block from a spilled result (issue 17) is the table the
in-memory path writes: CSV bytes identical, Parquet tables and dtypes equal.

The reference is cycles_bytes / cycles_table of the same logs audited with their tables held
in memory (the default block size: one block, never spilled); the streamed run sets
RowStore.ROW_BLOCK small so that each table is spilled in many blocks.
"""

from __future__ import annotations

import dataclasses
import io
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
import pytest
from audit.calibrated import reference_utilisation, write_calibrated_log, write_cell

from ssmcheck.audit import audit_recording, failed_result
from ssmcheck.audit.rows import RowStore
from ssmcheck.config import load_config
from ssmcheck.report.tables import cycles_bytes, cycles_table, table_blocks, write_cycles, write_cycles_to
from ssmcheck.robot import RobotModel

SAMPLES = Path(__file__).resolve().parents[2] / "sample_logs"
NAMES = ("violations", "gaps")
BLOCK = 64


def _audit(log: Path, cell: Path):
    cfg = load_config(cell)
    return audit_recording(log, cfg, RobotModel.from_config(cfg))


@pytest.fixture(scope="module")
def audited(tmp_path_factory):
    """{name: (held, spilled)}: calibrated logs with violations (360 cycles), and with clouds
    0.7 s apart (unverifiable runs, some violations; about 1,700 cycles)."""
    folder = tmp_path_factory.mktemp("stream")
    cell = write_cell(folder)
    cfg = load_config(cell)
    u0 = reference_utilisation(cfg, RobotModel.from_config(cfg))
    logs = {"violations": folder / "v.mcap", "gaps": folder / "g.mcap"}
    write_calibrated_log(logs["violations"], [0.3, 0.9, 1.2, 0.5, 1.05, 0.7] * 60, u0)
    write_calibrated_log(logs["gaps"], [0.4, 1.2, 0.6] * 8, u0, cloud_period=0.7)
    out = {}
    for name in NAMES:
        held = _audit(logs[name], cell)
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(RowStore, "ROW_BLOCK", BLOCK)
            spilled = _audit(logs[name], cell)
        assert held.spill is None and spilled.spill is not None and spilled.spill.n_blocks > 5
        out[name] = (held, spilled)
    return out


def _failed():
    cfg = load_config(SAMPLES / "handover_iso.toml")
    return failed_result([SAMPLES / "handover_iso.mcap"], cfg, None, "unreadable")


def _cases(audited):
    """(held results, the same with spilled tables): one recording, two, two with a failed
    recording (an empty table) before, between and after them, and one with an extra column."""
    held = [audited[n][0] for n in NAMES]
    spilled = [audited[n][1] for n in NAMES]
    bad = _failed()
    extra = dataclasses.replace(held[0], cycles=held[0].cycles.assign(extra_evidence=7))  # int64
    return {
        "one": ([held[0]], [spilled[0]]),
        "two": (held, spilled),
        "mixed": ([bad, held[0], bad, held[1], bad], [bad, spilled[0], bad, held[1], bad]),
        # a column only one recording has: NaN elsewhere, its dtype that of the whole table
        "extra": ([held[1], extra], [spilled[1], extra]),
    }


def _assert_parquet_equal(streamed: bytes, reference: bytes) -> None:
    a, b = pq.read_table(io.BytesIO(streamed)), pq.read_table(io.BytesIO(reference))
    assert a.equals(b)
    da, db = a.to_pandas(), b.to_pandas()
    assert list(da.dtypes.items()) == list(db.dtypes.items())
    pd.testing.assert_frame_equal(da, db, check_exact=True)
    assert pq.ParquetFile(io.BytesIO(streamed)).num_row_groups > 5  # written block by block


@pytest.mark.parametrize("case", ["one", "two", "mixed", "extra"])
def test_streamed_csv_is_byte_identical_to_the_in_memory_table(audited, case, tmp_path):
    held, spilled = _cases(audited)[case]
    path = tmp_path / "cycles.csv"
    write_cycles(path, spilled)
    reference = cycles_bytes(held, ".csv")
    assert path.read_bytes() == reference
    assert reference.count(b"\n") == 1 + sum(len(r.cycles) for r in held)


@pytest.mark.parametrize("case", ["one", "two", "mixed", "extra"])
def test_streamed_parquet_equals_the_in_memory_table(audited, case, tmp_path):
    held, spilled = _cases(audited)[case]
    path = tmp_path / "cycles.parquet"
    write_cycles(path, spilled)
    _assert_parquet_equal(path.read_bytes(), cycles_bytes(held, ".parquet"))
    pd.testing.assert_frame_equal(pd.read_parquet(path), cycles_table(held), check_exact=True)


@pytest.mark.parametrize("case", ["one", "two", "mixed", "extra"])
def test_table_blocks_are_the_table_in_pieces(audited, case):
    held, spilled = _cases(audited)[case]
    pieces = list(table_blocks(spilled))
    assert len(pieces) > 5 and max(len(p) for p in pieces) <= max(
        [BLOCK, *(r.n_cycles for r in spilled if not r.spill)]
    )
    pd.testing.assert_frame_equal(pd.concat(pieces, ignore_index=True), cycles_table(held), check_exact=True)
    assert all(spilled_r.__dict__.get("_cycles") is None for spilled_r in spilled if spilled_r.spill)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_a_held_table_is_written_exactly_as_before(audited, suffix):
    held = [audited[n][0] for n in NAMES]
    buf = io.BytesIO()
    write_cycles_to(buf, held, suffix)
    # byte for byte what pandas writes for the whole table (the path before the spill)
    df = cycles_table(held)
    if suffix == ".csv":
        expected = df.to_csv(index=False, na_rep="", lineterminator="\n").encode("utf-8")
    else:
        out = io.BytesIO()
        df.to_parquet(out, index=False, engine="pyarrow")
        expected = out.getvalue()
    assert buf.getvalue() == expected
