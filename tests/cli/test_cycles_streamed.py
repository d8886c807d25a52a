"""`verify --cycles` of a spilled table (issue 17) through the real CLI: the file (CSV, Parquet,
stdout) is the in-memory table's, and a failed streamed write keeps the output safety."""

from __future__ import annotations

import io
import os

import pyarrow.parquet as pq
import pytest
from audit.calibrated import reference_utilisation, write_calibrated_log, write_cell
from click.testing import CliRunner

from ssmcheck.audit import audit_recording
from ssmcheck.audit.rows import RowStore
from ssmcheck.cli import main
from ssmcheck.cli.outputs import Output, write_output_stream
from ssmcheck.config import load_config
from ssmcheck.errors import OutputError
from ssmcheck.report.tables import cycles_bytes
from ssmcheck.robot import RobotModel

BLOCK = 50


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    """A calibrated log (clouds 0.7 s apart: unverifiable runs, violations), its cell and the
    cycles table of its result held in memory (CSV and Parquet bytes: the reference)."""
    folder = tmp_path_factory.mktemp("streamed")
    cell = write_cell(folder)
    cfg = load_config(cell)
    model = RobotModel.from_config(cfg)
    path = folder / "gaps.mcap"
    write_calibrated_log(path, [0.4, 1.2, 0.6] * 5, reference_utilisation(cfg, model), cloud_period=0.7)
    held = audit_recording(path, cfg, model)
    assert held.spill is None and len(held.cycles) > 10 * BLOCK
    return {
        "log": path,
        "cell": cell,
        "csv": cycles_bytes([held], ".csv"),
        "parquet": cycles_bytes([held], ".parquet"),
    }


def _verify(log, monkeypatch, *extra):
    monkeypatch.setattr(RowStore, "ROW_BLOCK", BLOCK)
    res = CliRunner().invoke(main, ["verify", str(log["log"]), "--config", str(log["cell"]), "-q", *extra])
    return res.exit_code, res.stdout_bytes, res.stderr


def test_cycles_csv_and_parquet_of_a_spilled_table(log, monkeypatch, tmp_path):
    csv, parquet = tmp_path / "c.csv", tmp_path / "c.parquet"
    assert _verify(log, monkeypatch, "--cycles", str(csv))[0] == 1
    assert _verify(log, monkeypatch, "--cycles", str(parquet))[0] == 1
    assert csv.read_bytes() == log["csv"]
    streamed = pq.ParquetFile(parquet)
    assert streamed.num_row_groups > 10  # one per block: it was streamed
    assert streamed.read().equals(pq.read_table(io.BytesIO(log["parquet"])))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.csv", "c.parquet"]  # no temporary left


def test_cycles_to_stdout_of_a_spilled_table(log, monkeypatch):
    code, out, _ = _verify(log, monkeypatch, "--cycles", "-")
    assert code == 1 and out == log["csv"]


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_a_full_disk_while_streaming_exits_2_naming_the_path(log, monkeypatch, tmp_path, suffix):
    target = tmp_path / f"c{suffix}"
    target.write_bytes(b"old table")
    import ssmcheck.cli.outputs as outputs

    def no_space(fd: int) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(outputs.os, "fsync", no_space)
    code, _, err = _verify(log, monkeypatch, "--cycles", str(target))
    monkeypatch.undo()
    assert code == 2 and f"{target}: No space left on device" in err
    assert target.read_bytes() == b"old table" and [p.name for p in tmp_path.iterdir()] == [target.name]


def test_a_failing_stream_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "c.csv"
    target.write_text("old")

    def half_then_fail(fh) -> None:
        fh.write(b"log,t\n")
        raise OSError(5, "Input/output error")

    with pytest.raises(OutputError) as err:
        write_output_stream(Output("--cycles", target), half_then_fail)
    assert f"{target}: Input/output error" in str(err.value)
    assert target.read_text() == "old" and os.listdir(tmp_path) == ["c.csv"]
    write_output_stream(Output("--cycles", target), lambda fh: fh.write(b"new"))
    assert target.read_text() == "new" and os.listdir(tmp_path) == ["c.csv"]
