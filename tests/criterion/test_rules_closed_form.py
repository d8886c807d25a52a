"""Closed-form checks of every rule, stopping model and both sides of 0.5 m (CONTRACT §4).

One prismatic joint along x (mass m): a beam [0, L] on the x axis, the human point d0 ahead of
its end on the axis, so n = e_x, v = qd and m_R^-1 = 1/m at every s, and the binding pair is
the beam's end (smallest d). Two prismatic joints (x, y; B = M I): a point d0 beside the
beam's middle, approached along y. By hand:

    b = radius + Z_d + Z_r + C_int + v_h (cloud_age + T_r + T_s),  v_h = 2.0 (d0 <= 0.5) or 1.6
    allowed = max(d0 - b, 0) / T_ssm + C sqrt(1/m)  (no PFL term for iso15066-ssm)
    T_ssm = T_s (lucci2020) or T_r + k T_s (k = 1 constant-speed, 1/2 linear)
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ssmcheck.criterion import HumanPoints, RobotState, evaluate_cycle
from ssmcheck.criterion.regions import ISO_TS_15066_TABLE, region_constant
from ssmcheck.criterion.rules import RULES, parse_rule
from ssmcheck.errors import ConfigError

C_ARM = region_constant(ISO_TS_15066_TABLE["upper_arm"], "quasi-static", 1.0)  # 0.866 sqrt(N m)
MASS = 14.0
L = 0.4
T_S, T_R, AGE, RADIUS = 0.1, 0.05, 0.01, 0.05  # budget < 0.45 m: d_eff > 0 at the end
Z = {"intrusion_distance": 0.01, "sensor_uncertainty": 0.02, "robot_uncertainty": 0.005}


def one_joint(radius: float) -> RobotState:
    J = np.array([[[1.0], [0.0], [0.0]]])
    return RobotState(
        np.zeros((1, 3)), np.array([[L, 0, 0]]), J, J.copy(), np.array([[1 / MASS]]), np.array([radius])
    )


def two_joint(radius: float) -> RobotState:
    J = np.array([[[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]])
    return RobotState(
        np.zeros((1, 3)), np.array([[L, 0, 0]]), J, J.copy(), np.eye(2) / MASS, np.array([radius])
    )


def point(x: float, y: float = 0.0) -> HumanPoints:
    return HumanPoints(np.array([[x, y, 0.0]]), np.array([C_ARM]), np.zeros(1), np.zeros(1, dtype=np.int64))


def table(rule: str, stopping: str) -> dict[str, object]:
    t: dict[str, object] = {"rule": rule, "human_speed": "iso13855", **Z}
    if rule != "lucci2020":
        t.update(reaction_time=T_R, stopping=stopping)
    return t


def by_hand(rule: str, stopping: str, d0: float, v: float) -> dict[str, float]:
    k = 0.5 if stopping == "linear" else 1.0
    t_r = 0.0 if rule == "lucci2020" else T_R
    k = 1.0 if rule == "lucci2020" else k
    v_h = 2.0 if d0 <= 0.5 else 1.6
    b = RADIUS + 0.01 + 0.02 + 0.005 + v_h * (AGE + t_r + T_S)
    t_ssm = T_S if rule == "lucci2020" else t_r + k * T_S
    ssm = max(d0 - b, 0.0) / t_ssm
    pfl = 0.0 if rule == "iso15066-ssm" else C_ARM * math.sqrt(1 / MASS)
    return dict(
        u=v / (ssm + pfl) if ssm + pfl > 0 else math.inf,
        d_eff=d0 - b,
        ssm=ssm,
        pfl=pfl,
        S_h=v_h * (t_r + T_S),
        S_r=v * t_r,
        S_s=k * v * T_S,
        v_h=v_h,
    )


CASES = [
    (rule, stopping, d0)
    for rule in RULES
    for stopping in (("constant-speed",) if rule == "lucci2020" else ("constant-speed", "linear"))
    for d0 in (0.45, 0.5, 0.9)  # both sides of 0.5 m, and exactly on it (the near side)
]


@pytest.mark.req("SSM-REQ-016", "SSM-REQ-017", "SSM-REQ-018")
@pytest.mark.parametrize("rule,stopping,d0", CASES)
def test_one_joint_closed_form(rule, stopping, d0):
    params = parse_rule(table(rule, stopping), T_S)
    ev = evaluate_cycle(
        one_joint(RADIUS), np.array([0.7]), point(L + d0), T_S, 0.05, rule=params, cloud_age=AGE
    )
    want = by_hand(rule, stopping, d0, 0.7)
    assert ev.rule == f"{rule}@1"
    assert ev.utilisation == pytest.approx(want["u"], rel=1e-10)
    b = ev.binding
    assert b is not None and b.kind == "combined" and b.s_star == pytest.approx(1.0)
    assert b.distance == pytest.approx(d0, rel=1e-12)
    for name, key in (
        ("d_eff", "d_eff"),
        ("ssm_term", "ssm"),
        ("pfl_term", "pfl"),
        ("S_h", "S_h"),
        ("S_r", "S_r"),
        ("S_s", "S_s"),
        ("human_speed", "v_h"),
    ):
        assert getattr(b, name) == pytest.approx(want[key], rel=1e-10, abs=1e-15), name
    assert b.radius == RADIUS and b.approach_speed == pytest.approx(0.7)
    assert b.mr_inv == pytest.approx(1 / MASS) and b.region_constant == C_ARM


@pytest.mark.req("SSM-REQ-016", "SSM-REQ-017")
@pytest.mark.parametrize("rule,stopping,d0", CASES)
def test_two_joint_closed_form(rule, stopping, d0):
    """A point beside the middle of the beam, approached along y: binding at s = 1/2."""
    params = parse_rule(table(rule, stopping), T_S)
    ev = evaluate_cycle(
        two_joint(RADIUS), np.array([0.0, 0.6]), point(L / 2, d0), T_S, 0.05, rule=params, cloud_age=AGE
    )
    want = by_hand(rule, stopping, d0, 0.6)
    assert ev.utilisation == pytest.approx(want["u"], rel=1e-10)
    assert ev.binding is not None and ev.binding.s_star == pytest.approx(0.5, abs=1e-7)
    assert ev.binding.d_eff == pytest.approx(want["d_eff"], rel=1e-10)


@pytest.mark.req("SSM-REQ-018")
def test_just_beyond_half_a_metre_uses_the_far_human_speed():
    params = parse_rule(table("iso15066-combined", "constant-speed"), T_S)
    near = evaluate_cycle(
        one_joint(RADIUS), np.array([0.7]), point(L + 0.5), T_S, 0.05, rule=params, cloud_age=AGE
    )
    far = evaluate_cycle(
        one_joint(RADIUS), np.array([0.7]), point(L + 0.5 + 1e-9), T_S, 0.05, rule=params, cloud_age=AGE
    )
    assert near.binding.human_speed == 2.0 and far.binding.human_speed == 1.6
    assert far.utilisation < near.utilisation


@pytest.mark.req("SSM-REQ-016", "SSM-REQ-020")
def test_iso_ssm_inside_the_budget_is_inf_with_the_terms_of_the_nearest_pair():
    params = parse_rule(table("iso15066-ssm", "constant-speed"), T_S)
    ev = evaluate_cycle(
        one_joint(RADIUS), np.array([0.7]), point(L + 0.3), T_S, 0.05, rule=params, cloud_age=AGE
    )
    assert ev.utilisation == math.inf and ev.delta == 0.0
    assert ev.binding is not None and ev.binding.d_eff == pytest.approx(
        by_hand("iso15066-ssm", "constant-speed", 0.3, 0.7)["d_eff"]
    )
    assert ev.binding.d_eff < 0 and ev.binding.pfl_term == 0.0


@pytest.mark.req("SSM-REQ-017")
def test_combined_inside_the_budget_keeps_the_pfl_term():
    params = parse_rule(table("iso15066-combined", "linear"), T_S)
    ev = evaluate_cycle(
        one_joint(RADIUS), np.array([0.7]), point(L + 0.3), T_S, 0.05, rule=params, cloud_age=AGE
    )
    assert ev.utilisation == pytest.approx(0.7 / (C_ARM / math.sqrt(MASS)), rel=1e-10)


@pytest.mark.parametrize("rule", list(RULES))
def test_close_range_applies_to_every_rule(rule):
    """Raw d < d_min: pure PFL on the full speed too; under iso15066-ssm its allowance is 0."""
    t = table(rule, "constant-speed")
    params = parse_rule({**t, **{k: 0.0 for k in Z}, "human_speed": 0.0}, T_S)
    state = one_joint(0.0)
    ev = evaluate_cycle(state, np.array([0.7]), point(L / 2, 0.02), T_S, 0.05, rule=params)
    # moving along the beam's axis: no approach speed toward the point, but the point moves
    if rule == "iso15066-ssm":
        assert ev.utilisation == math.inf
    else:
        assert ev.close_range and ev.binding is not None and ev.binding.kind == "close-range"
        assert ev.utilisation == pytest.approx(0.7 / (C_ARM / math.sqrt(MASS)), rel=1e-10)


def test_delta_ssm_and_pfl_use_the_terms_alone():
    params = parse_rule(table("iso15066-combined", "constant-speed"), T_S)
    ev = evaluate_cycle(
        one_joint(RADIUS), np.array([0.7]), point(L + 0.9), T_S, 0.05, rule=params, cloud_age=AGE
    )
    want = by_hand("iso15066-combined", "constant-speed", 0.9, 0.7)
    assert ev.utilisation_ssm == pytest.approx(0.7 / want["ssm"], rel=1e-10)
    assert ev.utilisation_pfl == pytest.approx(0.7 / want["pfl"], rel=1e-10)


@pytest.mark.req("SSM-REQ-019")
@pytest.mark.parametrize(
    "bad,fragment",
    [
        ({"rule": "iso15066-ssm"}, "reaction_time"),
        ({"rule": "lucci2020", "reaction_time": 0.1}, "not allowed"),
        ({"stopping": "linear"}, "not allowed"),
        ({"rule": "iso15066-ssm", "reaction_time": 0.1, "stopping": "abrupt"}, "stopping"),
        ({"rule": "iso-13855"}, "unknown rule"),
        ({"human_speed": "fast"}, "human_speed"),
        ({"human_speed": -1}, "human_speed"),
        ({"sensor_uncertainty": -0.01}, ">= 0"),
        ({"intrusion_distance": True}, "finite number"),
    ],
)
def test_rule_configuration_errors(bad, fragment):
    with pytest.raises(ConfigError, match=fragment) as info:
        parse_rule(bad, T_S, file="cell.toml")
    assert str(info.value).startswith("configuration error: cell.toml: safety.")  # category, file, key


def test_defaults_are_stated():
    lucci = parse_rule({}, T_S)
    assert lucci.human_speed_near == 0 and any("static" in a for a in lucci.assumptions)
    iso = parse_rule({"rule": "iso15066-ssm", "reaction_time": 0.1}, T_S)
    assert (iso.human_speed_near, iso.human_speed_far, iso.k) == (2.0, 1.6, 1.0)
    slow = parse_rule({"rule": "iso15066-ssm", "reaction_time": 0.1, "human_speed": 1.0}, T_S)
    assert any("not conservative" in a for a in slow.assumptions)
    assert iso.resolved()["rule"] == "iso15066-ssm@1" and iso.resolved()["human_speed"] == "iso13855"


@pytest.mark.req("SSM-REQ-020")
def test_paper_path_returns_its_terms():
    """lucci2020 defaults (the compiled/paper engine): the binding pair's terms by hand."""
    d0 = 0.3
    ev = evaluate_cycle(one_joint(0.0), np.array([0.7]), point(L + d0), T_S, 0.05)
    b = ev.binding
    assert ev.rule == "lucci2020@1" and b is not None and b.kind == "combined"
    assert (b.approach_speed, b.allowed_speed) == (ev.approach_speed, ev.allowed_speed)
    assert b.distance == pytest.approx(d0) and b.d_eff == b.distance and b.radius == 0.0
    assert b.ssm_term == pytest.approx(d0 / T_S) and b.pfl_term == pytest.approx(C_ARM / math.sqrt(MASS))
    assert (b.S_h, b.S_r) == (0.0, 0.0) and b.S_s == pytest.approx(0.7 * T_S)
    assert b.allowed_speed == pytest.approx(b.ssm_term + b.pfl_term, rel=1e-12)


def test_nothing_approaching_has_no_binding():
    ev = evaluate_cycle(one_joint(0.0), np.array([-0.7]), point(L + 0.3), T_S, 0.05)
    assert ev.utilisation == 0.0 and ev.binding is None and ev.segment == -1
