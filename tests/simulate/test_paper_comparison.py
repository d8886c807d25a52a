"""The paper's claim on the handover scenario (its setting): mean r orders Mixed > SSM > PFL,
one-sided Mann-Whitney p < 0.01 on samples taken every 120 ms, from a fixed seed."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from ssmcheck.audit import audit_recording
from ssmcheck.audit.evaluate import tool_metric
from ssmcheck.audit.rows import fill_tool
from ssmcheck.cli import main
from ssmcheck.config import load_config
from ssmcheck.report.compare import compare_results
from ssmcheck.robot import RobotModel
from ssmcheck.simulate import SimSpec, simulate


@pytest.fixture(scope="module")
def runs(sim_dir):
    out = {}
    for policy, name in (("ssm", "SSM"), ("pfl", "PFL"), ("mixed", "Mixed")):
        spec = SimSpec(
            scenario="handover", policy=policy, seed=1, duration=30.0, cloud_rate=25.0, decimation=3
        )
        out[name] = simulate(spec, sim_dir / f"cmp_{policy}.mcap")
    return out


def test_mixed_beats_ssm_beats_pfl(runs):
    cfg = load_config(runs["Mixed"].toml)
    model = RobotModel.from_config(cfg)
    result = compare_results({k: audit_recording(v.mcap, cfg, model) for k, v in runs.items()})
    mean = result.table_r["mean"]
    assert mean["Mixed"] > mean["SSM"] > mean["PFL"]
    tests = result.tests.set_index(["metric", "hypothesis"])
    for hyp in ("Mixed > SSM", "SSM > PFL", "Mixed > PFL"):
        assert tests.loc[("r", hyp), "p"] < 0.01, hyp
    assert (result.table_r["n"] >= 20).all()
    # samples are >= 120 ms apart
    for s in result.samples.values():
        assert np.all(np.diff(s["t"].to_numpy()) >= 0.12 - 1e-9)


def test_compare_cli(runs, tmp_path):
    args = [
        "compare",
        str(runs["SSM"].mcap),
        str(runs["PFL"].mcap),
        str(runs["Mixed"].mcap),
        "--config",
        str(runs["Mixed"].toml),
        "--json",
        str(tmp_path / "c.json"),
    ]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    assert "Mixed > SSM" in res.output and (tmp_path / "c.json").exists()


def _r(pos, jac, qd, pts):
    """(r, n . v_tool, d_tool) as the audit writes them into a cycle's row."""
    row = {"r": np.nan, "tool_speed": np.nan, "tool_distance": np.nan}
    fill_tool(row, tool_metric(pts, pos, jac @ qd))
    return row["r"], row["tool_speed"], row["tool_distance"]


@pytest.mark.req("SSM-REQ-013")
def test_tool_metric_filter():
    pos, jac = np.zeros(3), np.eye(3)
    pts = np.array([[0.2, 0.0, 0.0], [1.0, 1.0, 1.0]])
    r, v, d = _r(pos, jac, np.array([0.5, 0.3, 0.0]), pts)
    # independent: the nearest point is 0.2 m along x; n = x, n . v = 0.5 m/s, r = 0.5/0.2
    assert d == pytest.approx(0.2) and v == pytest.approx(0.5) and r == pytest.approx(2.5)
    assert np.isnan(_r(pos, jac, np.array([-0.5, 0, 0]), pts)[0])  # receding
    assert np.isnan(_r(pos, jac, np.array([0.5, 0, 0]), pts + [0.3, 0, 0])[0])  # d > 0.4 m
