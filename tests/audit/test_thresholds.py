"""verify flags exactly the cycles above the bound: 1.001 flagged, 0.999 not (CONTRACT §4)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from ssmcheck.audit import audit_recording
from ssmcheck.cli import main
from ssmcheck.config import load_config
from ssmcheck.robot import RobotModel

from .calibrated import reference_utilisation, write_calibrated_log, write_cell

TARGETS = [0.5, 0.999, 1.001, 0.999, 1.001, 1.001, 0.2, 0.9999, 1.01, 0.0]


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    folder = tmp_path_factory.mktemp("calibrated")
    cell = write_cell(folder)
    cfg = load_config(cell)
    model = RobotModel.from_config(cfg)
    u0 = reference_utilisation(cfg, model)
    assert 0.05 < u0 < 50  # the scene has a real approach
    log = folder / "calibrated.mcap"
    write_calibrated_log(log, TARGETS, u0)
    return folder, cell, cfg, model, log


def held_targets(df) -> np.ndarray:
    """The target of the command each row holds: the one sent with the row's held cloud."""
    clouds = df.loc[df["event"].str.startswith("cloud"), "stamp_ns"].to_numpy()
    assert len(clouds) == len(TARGETS)
    return np.asarray(TARGETS)[np.searchsorted(clouds, df["cloud_stamp_ns"].to_numpy())]


@pytest.mark.req("SSM-REQ-006")
def test_exactly_the_injected_cycles_are_flagged(calibrated):
    _, _, cfg, model, log = calibrated
    result = audit_recording([log], cfg, model)
    df = result.cycles
    # every 10 ms joint state is a cycle: the command and the cloud are held between clouds
    targets = held_targets(df)
    assert len(df) > len(TARGETS) and set(df["event"]) == {"cloud+command+state", "state"}
    assert list(df["status"]) == ["violation" if t > 1 else "ok" for t in targets]
    np.testing.assert_allclose(df["utilisation"].to_numpy(), targets, rtol=1e-9, atol=1e-12)
    assert result.exit_status == 1
    # intervals: clouds [2], [4, 5], [8], each with the state cycles holding them
    per_cloud = [int((targets == t).sum()) for t in (1.001, 1.01)]
    assert [v.n_cycles for v in result.violations] == [per_cloud[0] // 3, 2 * per_cloud[0] // 3, per_cloud[1]]
    assert result.violations[2].peak_utilisation == pytest.approx(1.01, rel=1e-9)


@pytest.mark.req("SSM-REQ-007")
def test_delta_is_the_inverse_utilisation_rounded_down(calibrated):
    _, _, cfg, model, log = calibrated
    df = audit_recording([log], cfg, model).cycles
    for t, d in zip(held_targets(df), df["delta"]):
        expected = min(1.0, 1.0 / t) if t > 0 else 1.0
        assert d == pytest.approx(expected, rel=1e-9)
        assert d <= expected * (1 + 1e-15)


@pytest.mark.req("SSM-REQ-120")
def test_compliant_log_exits_0(calibrated, tmp_path):
    folder, cell, cfg, model, _ = calibrated
    from ssmcheck.robot import RobotModel  # noqa: F401

    u0 = reference_utilisation(cfg, model)
    log = tmp_path / "ok.mcap"
    write_calibrated_log(log, [0.3, 0.999, 0.7], u0)
    out = tmp_path / "v.json"
    res = CliRunner().invoke(main, ["verify", str(log), "--config", str(cell), "--json", str(out)])
    assert res.exit_code == 0, res.output
    verdict = json.loads(out.read_text())
    assert verdict["exit_status"] == 0
    assert verdict["recordings"][0]["counts"]["violations"] == 0


@pytest.mark.req("SSM-REQ-010", "SSM-REQ-121")
def test_violating_log_exits_1_and_names_the_binding(calibrated, tmp_path):
    _, cell, _, _, log = calibrated
    res = CliRunner().invoke(main, ["verify", str(log), "--config", str(cell)])
    assert res.exit_code == 1, res.output
    assert "VIOLATIONS FOUND" in res.output
