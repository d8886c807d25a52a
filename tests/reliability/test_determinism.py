"""A certification result is reproducible: same inputs, byte-identical verdict and cycles tables.

Two runs of the same command, and --jobs 2 against --jobs 1 over two logs, give byte-identical
verdict JSON (apart from the recorded command line, which names --jobs and the output paths)
and byte-identical cycles tables (CSV and Parquet).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner
from logs.logwriter import Spec

from ssmcheck.cli import main

from .make_corpus import CELL, write_spec


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("determinism")
    cell = folder / "cell.toml"
    cell.write_text(CELL)
    a = write_spec(folder / "a.mcap", Spec(duration=1.5, nan_points=3))
    b = write_spec(folder / "b.mcap", Spec(duration=1.5, cloud_gap=(0.4, 1.1)))  # unverifiable stretch
    return cell, [a, b]


def run(cell: Path, logs: list[Path], out: Path, *extra: str) -> dict[str, bytes]:
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir()
    res = CliRunner().invoke(
        main,
        [
            "verify",
            *map(str, logs),
            "--config",
            str(cell),
            "--quiet",
            "--json",
            str(out / "v.json"),
            "--cycles",
            str(out / "c.csv"),
            *extra,
        ],
    )
    assert res.exit_code in (0, 3), res.stderr
    res2 = CliRunner().invoke(
        main,
        [
            "verify",
            *map(str, logs),
            "--config",
            str(cell),
            "--quiet",
            "--cycles",
            str(out / "c.parquet"),
            *extra,
        ],
    )
    assert res2.exit_code == res.exit_code
    return {name: (out / name).read_bytes() for name in ("v.json", "c.csv", "c.parquet")}


def without_command(data: bytes) -> bytes:
    v = json.loads(data)
    v.pop("command")
    return json.dumps(v, sort_keys=True).encode()


@pytest.mark.req("SSM-REQ-102")
def test_two_runs_are_byte_identical(inputs, tmp_path):
    cell, logs = inputs
    first = run(cell, logs[:1], tmp_path / "out")
    second = run(cell, logs[:1], tmp_path / "out")  # the same command line again
    assert first["v.json"] == second["v.json"]
    assert first["c.csv"] == second["c.csv"]
    assert first["c.parquet"] == second["c.parquet"]
    verdict = json.loads(first["v.json"])
    assert "generated_at" not in verdict  # no wall-clock field unless asked for
    assert verdict["recordings"][0]["counts"]["cycles"] > 10


@pytest.mark.req("SSM-REQ-102")
def test_jobs_2_equals_jobs_1(inputs, tmp_path):
    cell, logs = inputs
    serial = run(cell, logs, tmp_path / "serial", "--jobs", "1")
    parallel = run(cell, logs, tmp_path / "parallel", "--jobs", "2")
    assert without_command(serial["v.json"]) == without_command(parallel["v.json"])
    assert serial["c.csv"] == parallel["c.csv"]
    assert serial["c.parquet"] == parallel["c.parquet"]
    verdict = json.loads(serial["v.json"])
    assert [r["name"] for r in verdict["recordings"]] == ["a.mcap", "b.mcap"]
    assert verdict["exit_status"] == 3
