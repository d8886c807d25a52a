"""`ssmcheck rules` and `ssmcheck limits --rule`: listed rule sets, curves equal to the engine."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from ssmcheck.cli import main
from ssmcheck.criterion import HumanPoints, RobotState, evaluate_cycle
from ssmcheck.criterion.limits import rule_curve
from ssmcheck.criterion.regions import ISO_TS_15066_TABLE, region_constant
from ssmcheck.criterion.rules import RULES, parse_rule

ARM = ISO_TS_15066_TABLE["upper_arm"]


def test_rules_lists_every_rule_with_version_formula_and_clauses():
    res = CliRunner().invoke(main, ["rules", "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    assert [r["rule"] for r in doc["rules"]] == ["lucci2020@1", "iso15066-ssm@1", "iso15066-combined@1"]
    for r in doc["rules"]:
        assert "d_eff" in r["formula"] and r["clauses"] and r["defaults"]
    text = CliRunner().invoke(main, ["rules"]).output
    assert all(tag in text for tag in ("lucci2020@1", "iso15066-ssm@1", "5.5.4"))


@pytest.mark.parametrize("name", list(RULES))
@pytest.mark.parametrize("d", [0.05, 0.3, 0.5, 0.7, 1.2])
def test_rule_curve_is_the_engine_on_a_one_joint_robot(name, d):
    """allowed(d) of the curve = v / utilisation of a 14 kg prismatic robot moving at the point."""
    table: dict[str, object] = {"rule": name, "human_speed": "iso13855", "sensor_uncertainty": 0.02}
    if name != "lucci2020":
        table["reaction_time"] = 0.05
    rule = parse_rule(table, 0.1)
    curve = rule_curve(ARM, 14.0, rule, np.array([d]), radius=0.03, cloud_age=0.01)
    J = np.array([[[1.0], [0.0], [0.0]]])
    state = RobotState(
        np.zeros((1, 3)), np.zeros((1, 3)), J, J.copy(), np.array([[1 / 14.0]]), np.array([0.03])
    )
    C = region_constant(ARM, "quasi-static")
    humans = HumanPoints(np.array([[d, 0.0, 0.0]]), np.array([C]), np.zeros(1), np.zeros(1, dtype=np.int64))
    ev = evaluate_cycle(state, np.array([0.5]), humans, 0.1, 0.0, rule=rule, cloud_age=0.01)
    allowed = float(curve.allowed[0])
    if allowed == 0:
        assert ev.utilisation == math.inf
    else:
        assert 0.5 / ev.utilisation == pytest.approx(allowed, rel=1e-10)


def test_limits_rule_json_and_plot(tmp_path):
    png = tmp_path / "rules.png"
    args = [
        "limits",
        "--rule",
        "all",
        "--reaction-time",
        "0.1",
        "--json",
        "--plot",
        str(png),
        "--max-distance",
        "1",
    ]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    assert [r["rule"] for r in doc["rules"]] == ["lucci2020@1", "iso15066-ssm@1", "iso15066-combined@1"]
    lucci, ssm, _ = doc["rules"]
    assert lucci["budget_near"] == 0.0 and lucci["rows"][0]["allowed"] == pytest.approx(
        lucci["rows"][0]["pfl"]
    )
    assert ssm["budget_near"] == pytest.approx(2.0 * (0.1 + 0.5)) and ssm["split"] == 0.5
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_limits_without_rule_is_unchanged_and_iso_needs_reaction_time():
    res = CliRunner().invoke(main, ["limits", "--json"])
    assert res.exit_code == 0 and "combined" in json.loads(res.output)["rows"][0]
    res = CliRunner().invoke(main, ["limits", "--rule", "iso15066-ssm"])
    assert res.exit_code == 2 and "--reaction-time" in res.output
