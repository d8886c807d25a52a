"""The rule and the distance-budget terms traced into the verdict and the report (issue 16).

An iso15066-combined cell on a tiny calibrated log (the budgeted path is numpy-only and slow):
the verdict names the rule and its defaults, its worst-cycle and violation terms are the cycles
table's rows, S_h and d_eff agree with the budget computed by hand, and the report shows the
stacked budget bar and the rule tag.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from audit.calibrated import write_calibrated_log, write_cell
from click.testing import CliRunner

from ssmcheck.cli import main
from ssmcheck.criterion.rules import RULES
from ssmcheck.report import verdict as V
from ssmcheck.report.budget_bar import budget_bar
from ssmcheck.report.rule_terms import TERM_COLUMNS

T_S, T_R, Z_D, C_INT = 0.25, 0.1, 0.02, 0.03
RULE_KEYS = f"""rule = "iso15066-combined"
reaction_time = {T_R}
sensor_uncertainty = {Z_D}
intrusion_distance = {C_INT}
"""


@pytest.fixture(scope="module")
def iso_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("iso")
    cell = write_cell(folder, T_S)
    text = cell.read_text().replace("d_min = 0.05\n", "d_min = 0.05\n" + RULE_KEYS)
    cell.write_text(text)
    log = folder / "iso.mcap"
    # u0 = 1: the targets only scale the command; large ones violate under the budget
    write_calibrated_log(log, [0.05, 3.0, 4.0, 0.05, 0.05], 1.0)
    out = folder / "rep"
    res = CliRunner().invoke(
        main,
        [
            "verify",
            str(log),
            "--config",
            str(cell),
            "--json",
            str(folder / "v.json"),
            "--cycles",
            str(folder / "c.parquet"),
            "--report",
            str(out),
            "-q",
        ],
    )
    assert res.exit_code in (0, 1), res.output
    verdict = json.loads((folder / "v.json").read_text(encoding="utf-8"))
    cycles = pd.read_parquet(folder / "c.parquet")
    return verdict, cycles, (out / "index.html").read_text(encoding="utf-8")


def _row(cycles: pd.DataFrame, stamp_ns: int) -> pd.Series:
    rows = cycles[cycles["stamp_ns"] == stamp_ns]
    assert len(rows) == 1
    return rows.iloc[0]


def _same(value, expected) -> bool:
    if expected is None or (isinstance(expected, float) and math.isnan(expected)):
        return value is None
    return value == pytest.approx(float(expected), rel=1e-12, abs=1e-15)


@pytest.mark.req("SSM-REQ-019", "SSM-REQ-101")
def test_verdict_validates_and_names_the_rule_and_its_defaults(iso_run):
    verdict, _, _ = iso_run
    V.validate_verdict(verdict)
    rule = verdict["recordings"][0]["rule"]
    spec = RULES["iso15066-combined"]
    assert rule["tag"] == "iso15066-combined@1" == spec.tag
    assert rule["clauses"] == list(spec.clauses) and rule["formula"] == spec.formula
    p = rule["parameters"]
    assert (p["T_s"], p["T_r"], p["Z_d"], p["C_int"], p["Z_r"]) == (T_S, T_R, Z_D, C_INT, 0.0)
    assert (p["v_h"], p["v_h_near"], p["v_h_far"], p["k"]) == ("iso13855", 2.0, 1.6, 1.0)
    # not in the file: human_speed, stopping, robot_uncertainty -> listed as defaults used
    assert {d["key"] for d in rule["defaults"]} == {"human_speed", "stopping", "robot_uncertainty"}
    assert "max(d_eff, 0) / (T_r + T_s) + C sqrt(m_R^-1(n))" in rule["formula_computed"]
    assert "rule iso15066-combined@1" in verdict["criterion"]


@pytest.mark.req("SSM-REQ-018", "SSM-REQ-020", "SSM-REQ-101")
def test_worst_cycle_terms_are_the_table_row_and_the_budget_by_hand(iso_run):
    verdict, cycles, _ = iso_run
    worst = verdict["recordings"][0]["worst_cycle"]
    row = _row(cycles, worst["stamp_ns"])
    terms = worst["terms"]
    for key, col in TERM_COLUMNS.items():
        assert _same(terms[key], row[col]), key
    d = float(row["binding_distance"])
    v_h = 2.0 if d <= 0.5 else 1.6  # ISO 13855 on the raw distance
    assert terms["S_h"] == pytest.approx(v_h * (T_R + T_S), rel=1e-12)
    assert terms["S_r"] == pytest.approx(terms["approach_speed"] * T_R, rel=1e-12)
    assert terms["S_s"] == pytest.approx(terms["approach_speed"] * T_S, rel=1e-12)
    age = float(row["cloud_age"])
    by_hand = d - 0.0 - Z_D - 0.0 - C_INT - v_h * (age + T_R + T_S)
    assert terms["d_eff"] == pytest.approx(by_hand, rel=1e-9, abs=1e-12)
    assert terms["radius"] == 0.0


@pytest.mark.req("SSM-REQ-020", "SSM-REQ-101")
def test_each_violation_carries_the_terms_at_its_peak(iso_run):
    verdict, cycles, _ = iso_run
    rec = verdict["recordings"][0]
    assert rec["violations"], "the calibrated log must violate under the ISO budget"
    for v in rec["violations"]:
        inside = cycles[
            (cycles["stamp_ns"] >= v["start_ns"])
            & (cycles["stamp_ns"] <= v["end_ns"])
            & (cycles["status"] == "violation")
        ]
        peak = inside.iloc[int(np.argmax(inside["utilisation"].to_numpy(float)))]
        assert float(peak["utilisation"]) == pytest.approx(float(v["peak_utilisation"]), rel=1e-12)
        for key, col in TERM_COLUMNS.items():
            assert _same(v["peak_terms"][key], peak[col]), key


def test_assumptions_are_true_to_the_configuration(iso_run):
    verdict, _, _ = iso_run
    text = "\n".join(verdict["recordings"][0]["assumptions"])
    assert "human speed v_h per ISO 13855" in text
    assert "human points are taken as static" not in text
    assert "T_r = 0.1 s" in text and "includes every latency" not in text
    assert "robot uncertainty Z_r: 0 m (not configured)" in text
    assert "link thickness is not modelled" in text  # derived segments: lines, radius 0


@pytest.mark.req("SSM-REQ-131")
def test_report_shows_rule_formula_and_the_budget_bar(iso_run):
    verdict, _, html = iso_run
    assert "iso15066-combined@1" in html
    assert 'class="budget"' in html and "b-sh" in html and "b-zd" in html and "b-cint" in html
    assert "max(d_eff, 0) / (T_r + T_s)" in html
    assert "<script" not in html.lower()
    rec = verdict["recordings"][0]
    if rec["violations"]:
        assert "d_eff (distance after the budget)" in html and "Z_d (sensor uncertainty)" in html


def test_lucci_default_states_the_static_human(result_factory):
    r = result_factory(violate=[(40, 46)])
    v = V.build_verdict([r])
    V.validate_verdict(v)
    rule = v["recordings"][0]["rule"]
    assert rule["tag"] == "lucci2020@1" and rule["parameters"]["v_h"] == 0.0
    assert {d["key"] for d in rule["defaults"]} >= {"human_speed", "sensor_uncertainty"}
    assert "stopping" not in {d["key"] for d in rule["defaults"]}
    w = v["recordings"][0]["worst_cycle"]
    assert w["terms"]["d"] == w["terms"]["d_eff"]  # lucci2020 at its defaults: d_eff = d


PARAMS = {"Z_d": 0.02, "Z_r": 0.01, "C_int": 0.03}


def test_budget_bar_stacks_to_d_and_marks_an_exceeded_budget():
    worst = {"terms": {"d": 0.8, "d_eff": 0.8 - 0.05 - 0.06 - 0.56 - 0.016, "radius": 0.05, "S_h": 0.56}}
    bar = budget_bar(worst, PARAMS)
    assert bar is not None and not bar["exceeded"]
    values = {p["key"]: p["value"] for p in bar["pieces"]}
    assert values["S_age"] == pytest.approx(0.016) and values["radius"] == 0.05
    assert sum(values.values()) == pytest.approx(0.8)
    assert sum(p["pct"] for p in bar["pieces"]) == pytest.approx(100.0)
    short = budget_bar({"terms": {"d": 0.3, "d_eff": -0.36, "radius": 0.05, "S_h": 0.55}}, PARAMS)
    assert short is not None and short["exceeded"] and "d_eff" not in {p["key"] for p in short["pieces"]}
    assert short["d_pct"] == pytest.approx(100 * 0.3 / 0.66)
    assert budget_bar({"terms": {"d": None, "d_eff": None}}, PARAMS) is None
    assert budget_bar(None, PARAMS) is None


@pytest.mark.parametrize(
    ("rule", "d_eff", "close", "ssm"),
    [
        ("iso15066-combined", 0.3, False, 0.3 / (T_R + T_S)),
        ("iso15066-combined", -0.2, False, 0.0),  # max(d_eff, 0): only the PFL term is left
        ("iso15066-combined", 0.3, True, 0.0),  # the close-range check binds: no SSM part
        ("lucci2020", -0.2, False, -0.2 / T_S),  # lucci2020 keeps the signed d_eff
    ],
)
def test_card_splits_the_allowed_speed_by_the_rule(rule, d_eff, close, ssm):
    from ssmcheck.criterion.rules import parse_rule
    from ssmcheck.report.cards import _speeds

    table = {"rule": rule, "reaction_time": T_R} if rule != "lucci2020" else {}
    params = parse_rule(table, T_S)
    peak = pd.Series(
        {"allowed_speed": 1.2, "d_eff": d_eff, "binding_distance": 0.9, "close_range": close, "v_pfl": 0.4}
    )
    got = _speeds(peak, params)
    assert got["ssm"] == pytest.approx(ssm, rel=1e-12, abs=1e-15) and got["pfl"] == 0.4
