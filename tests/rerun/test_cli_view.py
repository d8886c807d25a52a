"""`ssmcheck view` end to end: a real MCAP log through the audit into a .rrd, read back."""

from __future__ import annotations

import numpy as np
import pytest
from audit.calibrated import HUMAN, reference_utilisation, write_calibrated_log, write_cell
from click.testing import CliRunner
from rr_readback import read_rrd, stamps_ns

from ssmcheck.cli import main
from ssmcheck.config import load_config
from ssmcheck.robot import RobotModel

TARGETS = [0.4, 1.2, 1.3, 0.6, 0.3, 1.1, 0.5, 0.2]  # two violation intervals


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("view")
    cell = write_cell(folder)
    cfg = load_config(cell)
    u0 = reference_utilisation(cfg, RobotModel.from_config(cfg))
    bad, ok = folder / "bad.mcap", folder / "ok.mcap"
    stamps = write_calibrated_log(bad, TARGETS, u0)
    write_calibrated_log(ok, [0.3, 0.5, 0.4], u0)
    return {"cell": cell, "bad": bad, "ok": ok, "stamps": stamps, "cfg": cfg}


def run(*args: str):
    res = CliRunner().invoke(main, list(args))
    return res.exit_code, res.stdout, res.stderr


@pytest.mark.req("SSM-REQ-132")
def test_violating_log_recording(logs, tmp_path):
    out = tmp_path / "bad.rrd"
    code, stdout, stderr = run("view", str(logs["bad"]), "--config", str(logs["cell"]), "-o", str(out))
    assert code == 1, stderr
    assert f"wrote {out}" in stdout and "MB" in stdout and "2 intervals" in stdout
    ents = read_rrd(out)
    stamps = np.array(logs["stamps"], dtype=np.int64)
    clouds = ents["/world/human"].rows_with("Points3D:positions")
    # every 10 ms joint state is a cycle (CONTRACT §3): cloud k is cycle 10 k, held 10 cycles;
    # a cloud is logged at its own cycle only (the viewer keeps showing it)
    per_cloud = 10
    assert [r["cycle"] for r in clouds] == [per_cloud * k for k in range(len(TARGETS))]
    assert np.array_equal(stamps_ns([r["stamp"] for r in clouds]), stamps)
    upper_arm = logs["cfg"].region_names().index("upper_arm")
    skull = logs["cfg"].region_names().index("skull_forehead")
    assert clouds[0]["Points3D:class_ids"] == [upper_arm, upper_arm, skull, upper_arm]
    np.testing.assert_allclose(clouds[0]["Points3D:positions"], HUMAN, atol=1e-6)
    rows = ents["/metrics/utilisation/combined"].rows
    at_cloud = np.isin(stamps_ns([r["stamp"] for r in rows]), stamps)
    util = np.array([r["Scalars:scalars"][0] for r in rows])
    np.testing.assert_allclose(util[at_cloud], TARGETS, rtol=1e-3)
    held = np.array(TARGETS)[np.minimum(np.arange(len(rows)) // per_cloud, len(TARGETS) - 1)]
    np.testing.assert_allclose(util, held, rtol=1e-3)  # the state cycles hold the command
    warn = ents["/events/violations"].rows
    assert len(warn) == 6 and all(r["TextLog:level"] == ["WARN"] for r in warn)  # start, peak, end
    summary = [r for r in warn if ": t=" in r["TextLog:text"][0]]
    assert stamps_ns([r["stamp"] for r in summary]).tolist() == [stamps[1], stamps[5]]
    ends = [r for r in warn if r["TextLog:text"][0].endswith(": end")]
    # each interval ends at its last violating instant (the state cycles hold the command)
    row_stamps, viol = stamps_ns([r["stamp"] for r in rows]), held > 1
    last = [row_stamps[i] for i in range(len(viol)) if viol[i] and (i + 1 == len(viol) or not viol[i + 1])]
    assert stamps_ns([r["stamp"] for r in ends]).tolist() == last
    violating = [i for i in range(len(rows)) if held[i] > 1]
    assert [r["cycle"] for r in ents["/world/violation"].rows_with("Arrows3D:origins")] == violating
    assert any("Asset3D:blob" in e.static for p, e in ents.items() if "/visual_geometries/" in p)
    # the binding arrow ends on one of the logged human points
    tips = [
        np.add(r["Arrows3D:origins"][0], r["Arrows3D:vectors"][0])
        for r in ents["/world/binding"].rows_with("Arrows3D:origins")
    ]
    assert len(tips) == len(rows)
    for tip in tips:
        assert np.min(np.linalg.norm(HUMAN - tip, axis=1)) < 1e-5


def test_compliant_log_exits_0_and_spawn_without_display_says_why(logs, tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    out = tmp_path / "ok.rrd"
    code, stdout, stderr = run(
        "view", str(logs["ok"]), "--config", str(logs["cell"]), "-o", str(out), "--spawn"
    )
    assert code == 0, stderr
    assert out.stat().st_size > 0
    assert "could not start the Rerun viewer (no display" in stderr


def test_unwritable_output_is_exit_2_one_line(logs, tmp_path):
    code, _, stderr = run(
        "view", str(logs["ok"]), "--config", str(logs["cell"]), "-o", str(tmp_path / "missing" / "x.rrd")
    )
    assert code == 2
    assert stderr.count("\n") == 1 and "Traceback" not in stderr and "missing" in stderr


def test_decimation_options(logs, tmp_path):
    out = tmp_path / "dec.rrd"
    code, _, stderr = run(
        "view",
        str(logs["ok"]),
        "--config",
        str(logs["cell"]),
        "-o",
        str(out),
        "--cloud-every",
        "2",
        "--max-points",
        "2",
    )
    assert code == 0, stderr
    human = read_rrd(out)["/world/human"]
    sizes = {r["cycle"]: len(r["Points3D:positions"]) for r in human.rows_with("Points3D:positions")}
    assert sizes == {0: 2, 20: 2}  # clouds at cycles 0, 10, 20 (every 10 ms state is a cycle)
    assert [r["cycle"] for r in human.rows_with("Clear:is_recursive")] == [10]


def test_quiet_prints_nothing_and_keeps_the_status(logs, tmp_path):
    out = tmp_path / "bad.rrd"
    code, stdout, stderr = run("view", str(logs["bad"]), "--config", str(logs["cell"]), "-o", str(out), "-q")
    assert code == 1 and out.is_file()
    assert stdout == "" and stderr == ""
