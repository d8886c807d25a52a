"""Output safety and exit 4 (CONTRACT §1) through the real CLI: checked before the audit, atomic."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from audit.calibrated import reference_utilisation, write_calibrated_log, write_cell
from click.testing import CliRunner

from ssmcheck.cli import main
from ssmcheck.config import load_config
from ssmcheck.robot import RobotModel

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("outputs")
    cell = write_cell(folder)
    cfg = load_config(cell)
    u0 = reference_utilisation(cfg, RobotModel.from_config(cfg))
    bad = folder / "bad.mcap"
    write_calibrated_log(bad, [0.4, 1.2, 0.6, 0.3] * 2, u0)
    return {"cell": cell, "bad": bad, "folder": folder}


def run(*args: str) -> tuple[int, str, str]:
    res = CliRunner().invoke(main, list(args))
    return res.exit_code, res.stdout, res.stderr


def verify(logs, *extra):
    return run("verify", str(logs["bad"]), "--config", str(logs["cell"]), *extra)


@pytest.mark.req("SSM-REQ-086")
def test_json_naming_the_input_log_is_refused_and_the_log_is_untouched(logs):
    before = logs["bad"].read_bytes()
    code, out, err = verify(logs, "--json", str(logs["bad"]))
    assert (
        code == 2
        and "--json would overwrite the input" in err
        and err.startswith("ssmcheck: error: usage error")
    )
    assert logs["bad"].read_bytes() == before


def test_json_naming_the_config_through_a_hard_link_is_refused(logs, tmp_path):
    link = tmp_path / "alias.toml"
    os.link(logs["cell"], link)
    code, _, err = verify(logs, "--json", str(link))
    assert code == 2 and "would overwrite the input" in err


@pytest.mark.req("SSM-REQ-086")
def test_two_outputs_on_one_file_are_refused_before_the_audit(logs, tmp_path):
    target = tmp_path / "x.csv"
    code, out, err = verify(logs, "--json", str(target), "--cycles", str(target))
    assert code == 2 and "--json and --cycles name the same file" in err
    assert not target.exists() and "cycles" not in out  # no audit summary: nothing ran


@pytest.mark.req("SSM-REQ-086")
def test_a_directory_where_a_file_is_meant_and_a_missing_folder(logs, tmp_path):
    code, _, err = verify(logs, "--json", str(tmp_path))
    assert code == 2 and "--json needs a file, this is a directory" in err
    code, _, err = verify(logs, "--json", str(tmp_path / "no" / "v.json"))
    assert code == 2 and "does not exist" in err
    (tmp_path / "f").write_text("x")
    code, _, err = verify(logs, "--report", str(tmp_path / "f"))
    assert code == 2 and "--report needs a directory, this is a file" in err


@pytest.mark.req("SSM-REQ-104")
def test_json_to_stdout_carries_only_the_document(logs):
    code, out, err = verify(logs, "--json", "-")
    assert code == 1
    verdict = json.loads(out)
    assert verdict["exit_status"] == 1 and "cycles" in err  # the summary went to stderr


@pytest.mark.req("SSM-REQ-104")
def test_cycles_to_stdout_is_csv_and_both_on_stdout_is_a_usage_error(logs):
    code, out, _ = verify(logs, "--cycles", "-")
    assert code == 1 and out.splitlines()[0].startswith("log,t,stamp_ns,status")
    code, out, err = verify(logs, "--json", "-", "--cycles", "-")
    assert code == 2 and "--json and --cycles cannot both write to stdout" in err and out == ""


def test_a_full_disk_exits_2_naming_the_path_and_errno(logs):
    code, _, err = verify(logs, "--json", "/dev/full")
    assert code == 2
    assert err.strip().splitlines()[-1] == "ssmcheck: error: output error: /dev/full: No space left on device"


@pytest.mark.req("SSM-REQ-086")
def test_a_failed_write_leaves_the_old_file_and_no_temporary(logs, tmp_path, monkeypatch):
    target = tmp_path / "v.json"
    target.write_text("old verdict")
    import ssmcheck.cli.outputs as outputs

    real_replace = os.replace

    def failing_replace(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(outputs.os, "replace", failing_replace)
    code, _, err = verify(logs, "--json", str(target))
    monkeypatch.setattr(outputs.os, "replace", real_replace)
    assert code == 2 and f"{target}: No space left on device" in err
    assert target.read_text() == "old verdict" and sorted(p.name for p in tmp_path.iterdir()) == ["v.json"]


def test_a_successful_write_is_complete_and_atomic(logs, tmp_path):
    target = tmp_path / "v.json"
    target.write_text("old")
    code, _, _ = verify(logs, "--json", str(target), "--cycles", str(tmp_path / "c.parquet"))
    assert code == 1 and json.loads(target.read_text())["exit_status"] == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.parquet", "v.json"]


@pytest.mark.req("SSM-REQ-125")
@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyError("q")])
def test_a_fault_in_the_engine_is_exit_4_with_a_crash_file(logs, monkeypatch, tmp_path, exc):
    import ssmcheck.audit.evaluate as audit

    def broken(*args, **kwargs):
        raise exc

    monkeypatch.setattr(audit, "evaluate_velocities", broken)  # the engine as the audit calls it
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    code, out, err = verify(logs)
    assert code == 4, out + err
    (line,) = err.strip().splitlines()
    assert line.startswith("ssmcheck: internal error, please report: ")
    crash = Path(line.split(": ", 2)[2])
    assert crash.parent == tmp_path / "ssmcheck" / "crashes"
    text = crash.read_text()
    assert "Traceback" in text and type(exc).__name__ in text and "numpy " in text


@pytest.mark.req("SSM-REQ-087")
def test_config_from_dev_zero_is_exit_2_quickly(logs):
    proc = subprocess.run(
        [sys.executable, "-m", "ssmcheck", "verify", str(logs["bad"]), "--config", "/dev/zero"],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert proc.returncode == 2
    assert "configuration error: /dev/zero: configuration is not a regular file" in proc.stderr


@pytest.mark.parametrize("command", ["verify", "inspect"])
def test_max_chunk_mib_reaches_the_reader(logs, monkeypatch, command):
    from ssmcheck.logs.chunks import MAX_CHUNK_ENV, max_chunk_bytes

    monkeypatch.setenv(MAX_CHUNK_ENV, "1024")  # restored after the test
    args = [command, str(logs["bad"]), "--config", str(logs["cell"]), "--max-chunk-mib", "3"]
    code, out, err = run(*args)
    assert code in (0, 1), out + err
    assert max_chunk_bytes() == 3 * 1024 * 1024
