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
    assert [r["cycle"] for r in clouds] == list(range(len(TARGETS)))
    assert np.array_equal(stamps_ns([r["stamp"] for r in clouds]), stamps)
    upper_arm = logs["cfg"].region_names().index("upper_arm")
    skull = logs["cfg"].region_names().index("skull_forehead")
    assert clouds[0]["Points3D:class_ids"] == [upper_arm, upper_arm, skull, upper_arm]
    np.testing.assert_allclose(clouds[0]["Points3D:positions"], HUMAN, atol=1e-6)
    util = [r["Scalars:scalars"][0] for r in ents["/metrics/utilisation/combined"].rows]
    np.testing.assert_allclose(util, TARGETS, rtol=1e-3)
    assert np.array_equal(stamps_ns([r["stamp"] for r in ents["/metrics/utilisation/combined"].rows]), stamps)
    warn = ents["/events/violations"].rows
    assert len(warn) == 2 and all(r["TextLog:level"] == ["WARN"] for r in warn)
    assert stamps_ns([r["stamp"] for r in warn]).tolist() == [stamps[1], stamps[5]]
    assert [r["cycle"] for r in ents["/world/violation"].rows_with("Arrows3D:origins")] == [1, 2, 5]
    assert any("Asset3D:blob" in e.static for p, e in ents.items() if "/visual_geometries/" in p)
    # the binding arrow ends on one of the logged human points
    tips = [
        np.add(r["Arrows3D:origins"][0], r["Arrows3D:vectors"][0])
        for r in ents["/world/binding"].rows_with("Arrows3D:origins")
    ]
    assert len(tips) == len(TARGETS)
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
    assert sizes == {0: 2, 2: 2}
    assert [r["cycle"] for r in human.rows_with("Clear:is_recursive")] == [1]
