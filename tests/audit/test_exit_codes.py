"""Exit statuses of verify exactly as CONTRACT §1, through click's CliRunner and a subprocess."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest
from click.testing import CliRunner

from ssmcheck.cli import main
from ssmcheck.config import load_config
from ssmcheck.robot import RobotModel

from .calibrated import reference_utilisation, write_calibrated_log, write_cell

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("exit")
    cell = write_cell(folder)
    cfg = load_config(cell)
    u0 = reference_utilisation(cfg, RobotModel.from_config(cfg))
    ok = folder / "ok.mcap"
    write_calibrated_log(ok, [0.4, 0.8, 0.6, 0.3] * 4, u0)
    bad = folder / "bad.mcap"
    write_calibrated_log(bad, [0.4, 1.2, 0.6, 0.3] * 4, u0)
    # unverifiable: a cloud gap longer than max_cloud_period (0.5 s) inside the log
    gap = folder / "gap.mcap"
    write_calibrated_log(gap, [0.4] * 12, u0, cloud_period=0.7)
    damaged = folder / "damaged.mcap"
    data = bad.read_bytes()
    damaged.write_bytes(data[: len(data) * 2 // 3])
    return {"cell": cell, "ok": ok, "bad": bad, "gap": gap, "damaged": damaged}


def run(*args: str) -> tuple[int, str, str]:
    res = CliRunner().invoke(main, list(args))
    return res.exit_code, res.stdout, res.stderr


@pytest.mark.req("SSM-REQ-120", "SSM-REQ-123")
@pytest.mark.parametrize("name, status", [("ok", 0), ("bad", 1), ("gap", 3), ("damaged", 2)])
def test_single_log_status(logs, name, status):
    code, out, err = run("verify", str(logs[name]), "--config", str(logs["cell"]))
    assert code == status, out + err
    assert "Traceback" not in out + err


@pytest.mark.parametrize(
    "names, status",
    [
        (("ok", "gap"), 3),
        (("gap", "bad"), 1),
        (("bad", "damaged", "ok"), 2),
        (("ok", "ok"), 0),
        (("gap", "ok", "bad"), 1),
    ],
)
@pytest.mark.req("SSM-REQ-103")
def test_several_logs_take_the_most_severe(logs, names, status, tmp_path):
    out = tmp_path / "v.json"
    code, stdout, err = run(
        "verify", *[str(logs[n]) for n in names], "--config", str(logs["cell"]), "--json", str(out)
    )
    assert code == status, stdout + err
    verdict = json.loads(out.read_text())
    assert verdict["exit_status"] == status
    assert [r["exit_status"] for r in verdict["recordings"]] == [
        {"ok": 0, "bad": 1, "gap": 3, "damaged": 2}[n] for n in names
    ]


@pytest.mark.req("SSM-REQ-124")
def test_damaged_log_still_writes_outputs_and_one_stderr_line(logs, tmp_path):
    out, cycles = tmp_path / "v.json", tmp_path / "c.csv"
    code, stdout, err = run(
        "verify",
        str(logs["damaged"]),
        "--config",
        str(logs["cell"]),
        "--json",
        str(out),
        "--cycles",
        str(cycles),
        "--report",
        str(tmp_path / "rep"),
    )
    assert code == 2
    assert "damaged" in err and str(logs["damaged"]) in err
    verdict = json.loads(out.read_text())
    rec = verdict["recordings"][0]
    assert rec["damage"]
    assert rec["counts"]["cycles"] > 0  # the cycles before the damage were verified
    assert cycles.read_text().count("\n") > 1
    assert (tmp_path / "rep" / "index.html").exists()


@pytest.mark.req("SSM-REQ-101")
def test_verdict_validates_and_carries_sha256(logs, tmp_path):
    out = tmp_path / "v.json"
    run("verify", str(logs["bad"]), "--config", str(logs["cell"]), "--json", str(out))
    verdict = json.loads(out.read_text())
    schema = json.loads((ROOT / "schemas" / "verdict.schema.json").read_text())
    jsonschema.validate(verdict, schema)
    files = verdict["recordings"][0]["files"]
    assert files and files[0]["sha256"] == hashlib.sha256(logs["bad"].read_bytes()).hexdigest()


@pytest.mark.req("SSM-REQ-054", "SSM-REQ-122")
def test_missing_topic_is_exit_2_with_one_line(logs, tmp_path):
    cell = tmp_path / "cell.toml"
    cell.write_text(logs["cell"].read_text().replace('"/human/points"', '"/no/such/topic"'))
    code, out, err = run("verify", str(logs["ok"]), "--config", str(cell))
    assert code == 2
    assert "/no/such/topic" in err and "Traceback" not in err


@pytest.mark.req("SSM-REQ-012")
def test_bad_config_is_exit_2(logs, tmp_path):
    cell = tmp_path / "cell.toml"
    cell.write_text(logs["cell"].read_text().replace("stopping_time = 0.25", "stopping_time = -1"))
    code, out, err = run("verify", str(logs["ok"]), "--config", str(cell))
    assert code == 2
    assert "stopping_time" in err and len(err.strip().splitlines()) == 1


@pytest.mark.req("SSM-REQ-122")
def test_subprocess_exit_status_and_no_traceback(logs):
    for name, status in (("ok", 0), ("bad", 1), ("damaged", 2)):
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "ssmcheck",
                "verify",
                str(logs[name]),
                "--config",
                str(logs["cell"]),
                "--quiet",
            ],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert proc.returncode == status, proc.stderr
        assert "Traceback" not in proc.stderr


@pytest.mark.req("SSM-REQ-124")
def test_input_error_mid_log_keeps_the_cycles_before_it(logs, tmp_path):
    cfg = load_config(logs["cell"])
    u0 = reference_utilisation(cfg, RobotModel.from_config(cfg))
    log = tmp_path / "badlabel.mcap"
    write_calibrated_log(log, [0.4, 1.3, 0.6, 0.3, 0.5, 0.5], u0, bad_label_from=4)
    out = tmp_path / "v.json"
    code, stdout, err = run("verify", str(log), "--config", str(logs["cell"]), "--json", str(out))
    assert code == 2
    assert "99" in err and "label" in err and err.count("ssmcheck: error:") == 1
    rec = json.loads(out.read_text())["recordings"][0]
    # the cycles read before the bad cloud (stamped 0.45 s): every 10 ms state stamp from the
    # first cloud (0.05 s) to 0.45 s, 4 of them clouds; cloud 1's command (x1.3) is held for
    # the 10 cycles from 0.15 s to 0.24 s
    assert rec["events"] == {"cloud": 4, "command": 5, "state": 41}
    assert rec["counts"]["cycles"] == 41 and rec["counts"]["violations"] == 10
