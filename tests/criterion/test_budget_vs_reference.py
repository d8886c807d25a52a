"""The budgeted engine (every rule) against the brute-force reference, and its invariants."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ssmcheck.criterion import HumanPoints, RobotState, evaluate_cycle
from ssmcheck.criterion.budget_cycle import evaluate_budget
from ssmcheck.criterion.engine import evaluate_paper
from ssmcheck.criterion.rules import RuleParams, parse_rule

from .cases import random_cycle, random_points, random_regions
from .reference import budget_sampled_max, random_inverse_inertia, random_rigid_segment

REL = 1e-9
SEEDS = st.integers(0, 2**32 - 1)


def random_rule(rng: np.random.Generator, T: float) -> tuple[RuleParams, float, float]:
    """A random rule with random budget terms; returns (rule, radius [m], cloud_age [s])."""
    name = str(rng.choice(["lucci2020", "iso15066-ssm", "iso15066-combined"]))
    table: dict[str, object] = {"rule": name}
    if name != "lucci2020":
        table["reaction_time"] = float(rng.uniform(0.0, 0.3))
        table["stopping"] = str(rng.choice(["constant-speed", "linear"]))
    table["human_speed"] = "iso13855" if rng.random() < 0.5 else float(rng.uniform(0.0, 2.0))
    for key in ("intrusion_distance", "sensor_uncertainty", "robot_uncertainty"):
        if rng.random() < 0.5:
            table[key] = float(rng.uniform(0.0, 0.05))
    radius = float(rng.uniform(0.0, 0.08)) if rng.random() < 0.7 else 0.0
    age = float(rng.uniform(0.0, 0.05)) if rng.random() < 0.5 else 0.0
    return parse_rule(table, T), radius, age


def reference_u(state: RobotState, qd, p, C, mh, rule: RuleParams, radius: float, age: float) -> float:
    split = rule.split_distance if rule.piecewise else math.inf
    C_rule = C if rule.has_pfl else 0.0
    return budget_sampled_max(
        state.r_a[0],
        state.r_b[0],
        state.J_a[0],
        state.J_b[0],
        state.B_inv,
        qd,
        p,
        C_rule,
        mh,
        rule.ssm_time,
        rule.budget(radius, age, True),
        rule.budget(radius, age, False),
        split,
    )


def one_pair(rng: np.random.Generator):
    n = int(rng.integers(2, 7))
    r_a, r_b, J_a, J_b = random_rigid_segment(rng, n)
    B_inv = random_inverse_inertia(rng, n) * rng.uniform(0.05, 2.0)
    qd = rng.normal(size=n) * rng.uniform(0.1, 3.0)
    p = random_points(rng, r_a, r_b, 1, 0.02, 1.2)
    contact = str(rng.choice(["quasi-static", "transient"]))
    C, mh, idx = random_regions(rng, 1, contact, float(rng.uniform(0.05, 1.0)))
    T = float(np.exp(rng.uniform(np.log(0.05), np.log(2.0))))
    rule, radius, age = random_rule(rng, T)
    state = RobotState(r_a[None], r_b[None], J_a[None], J_b[None], B_inv, np.array([radius]))
    return state, qd, HumanPoints(p, C, mh, idx), T, rule, radius, age


@pytest.mark.req("SSM-REQ-018")
@settings(max_examples=12, deadline=None, derandomize=True)
@given(seed=SEEDS)
def test_budget_pairs_match_the_reference(seed):
    """utilisation to 1e-9 relative of the sampled reference, never below it (30 pairs each)."""
    rng = np.random.default_rng(seed)
    for _ in range(30):
        state, qd, h, T, rule, radius, age = one_pair(rng)
        ev = evaluate_cycle(state, qd, h, T, 0.0, rule=rule, cloud_age=age)
        ref = max(reference_u(state, qd, h.points[0], h.C[0], h.mh_inv[0], rule, radius, age), 0.0)
        assert ev.utilisation >= ref * (1 - 1e-12), (ev.utilisation, ref, rule)
        if math.isinf(ev.utilisation):
            assert ref > 1e6, (ref, rule)  # the reference samples near the kink d = b
        else:
            assert ev.utilisation <= ref * (1 + REL) + 1e-13, (ev.utilisation, ref, rule)
        if ev.binding is not None and math.isfinite(ev.utilisation):
            b = ev.binding
            assert b.d_eff == pytest.approx(
                b.distance - rule.budget(radius, age, b.distance <= 0.5), abs=1e-15
            )
            assert b.allowed_speed == pytest.approx(b.ssm_term + b.pfl_term, rel=1e-12)
            assert ev.utilisation == pytest.approx(b.approach_speed / b.allowed_speed, rel=1e-9)


@settings(max_examples=6, deadline=None, derandomize=True)
@given(seed=SEEDS)
def test_budget_path_with_no_budget_is_the_paper_engine(seed):
    """The budget path (forced, every term 0) agrees with the paper engine to 1e-9 relative."""
    rng = np.random.default_rng(seed)
    for _ in range(10):
        c = random_cycle(
            rng, int(rng.integers(1, 4)), int(rng.integers(1, 8)), rng.random() < 0.5, "quasi-static"
        )
        a = evaluate_paper(c.state, c.qd, c.humans, c.T, c.d_min)
        radius = np.zeros(c.state.n_segments)
        b = evaluate_budget(c.state, c.qd, c.humans, RuleParams(stopping_time=c.T), radius, c.d_min, 0.0)
        for name in ("utilisation", "utilisation_ssm", "utilisation_pfl", "min_distance"):
            x, y = getattr(a, name), getattr(b, name)
            assert (x == y) if math.isinf(x) else abs(x - y) <= REL * max(abs(x), abs(y)) + 1e-13, name


@pytest.mark.req("SSM-REQ-018")
@settings(max_examples=8, deadline=None, derandomize=True)
@given(seed=SEEDS)
def test_paper_defaults_are_bit_for_bit(seed):
    """lucci2020 with every budget term at its default: the same object as today's engine."""
    rng = np.random.default_rng(seed)
    c = random_cycle(rng, int(rng.integers(1, 5)), int(rng.integers(1, 10)), rng.random() < 0.5, "transient")
    old = evaluate_paper(c.state, c.qd, c.humans, c.T, c.d_min)
    for rule in (None, parse_rule({}, c.T), parse_rule({"rule": "lucci2020", "human_speed": 0}, c.T)):
        new = evaluate_cycle(c.state, c.qd, c.humans, c.T, c.d_min, rule=rule)
        assert replace(new, binding=None) == old


@pytest.mark.req("SSM-REQ-018")
@settings(max_examples=8, deadline=None, derandomize=True)
@given(seed=SEEDS)
def test_growing_a_budget_term_never_increases_delta(seed):
    rng = np.random.default_rng(seed)
    for _ in range(6):
        state, qd, h, T, rule, radius, age = one_pair(rng)
        base = evaluate_cycle(state, qd, h, T, 0.0, rule=rule, cloud_age=age)
        grow = float(rng.uniform(0.001, 0.1))
        variants = [
            (replace(rule, intrusion_distance=rule.intrusion_distance + grow), state, age),
            (replace(rule, sensor_uncertainty=rule.sensor_uncertainty + grow), state, age),
            (replace(rule, robot_uncertainty=rule.robot_uncertainty + grow), state, age),
            (
                replace(
                    rule,
                    human_speed_near=rule.human_speed_near + grow,
                    human_speed_far=rule.human_speed_far + grow,
                ),
                state,
                age,
            ),
            (
                replace(rule, reaction_time=rule.reaction_time + grow) if rule.rule != "lucci2020" else rule,
                state,
                age,
            ),
            (rule, replace(state, radius=np.array([radius + grow])), age),
            (rule, state, age + grow),
        ]
        for r2, s2, a2 in variants:
            ev = evaluate_cycle(s2, qd, h, T, 0.0, rule=r2, cloud_age=a2)
            assert ev.delta <= base.delta * (1 + 1e-12) + 1e-15
            assert ev.delta_ssm <= base.delta_ssm * (1 + 1e-12) + 1e-15


@pytest.mark.req("SSM-REQ-021")
@settings(max_examples=10, deadline=None, derandomize=True)
@given(seed=SEEDS, r=st.floats(0.001, 0.2))
def test_radius_is_moving_the_point_closer_along_n(seed, r):
    """A capsule of radius r = a point robot (zero-length segment, n constant) with the human
    point moved r closer along n."""
    rng = np.random.default_rng(seed)
    n = 3
    r_a, _, J_a, _ = random_rigid_segment(rng, n)
    B_inv = random_inverse_inertia(rng, n)
    qd = rng.normal(size=n)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    d = float(rng.uniform(r + 0.01, 1.0))
    p = r_a + d * direction
    C, mh, idx = random_regions(rng, 1, "quasi-static", 1.0)
    for name in ("lucci2020", "iso15066-ssm", "iso15066-combined"):
        table: dict[str, object] = {"rule": name, "human_speed": 0.0}
        if name != "lucci2020":
            table["reaction_time"] = 0.1
        rule = parse_rule(table, 0.3)
        capsule = RobotState(r_a[None], r_a[None], J_a[None], J_a[None], B_inv, np.array([r]))
        beam = RobotState(r_a[None], r_a[None], J_a[None], J_a[None], B_inv)
        moved = HumanPoints((p - r * direction)[None], C, mh, idx)
        a = evaluate_cycle(capsule, qd, HumanPoints(p[None], C, mh, idx), 0.3, 0.0, rule=rule)
        b = evaluate_cycle(beam, qd, moved, 0.3, 0.0, rule=rule)
        assert a.utilisation == pytest.approx(b.utilisation, rel=1e-12, abs=1e-15), name


@settings(max_examples=6, deadline=None, derandomize=True)
@given(seed=SEEDS)
def test_budget_culling_changes_nothing(seed):
    """Whole cycles under random rules: culled and unculled results are identical."""
    rng = np.random.default_rng(seed)
    for _ in range(5):
        c = random_cycle(
            rng, int(rng.integers(1, 5)), int(rng.integers(1, 25)), rng.random() < 0.5, "transient"
        )
        rule, radius, age = random_rule(rng, c.T)
        state = replace(c.state, radius=np.full(c.state.n_segments, radius))
        a = evaluate_cycle(state, c.qd, c.humans, c.T, c.d_min, rule=rule, cloud_age=age)
        b = evaluate_cycle(state, c.qd, c.humans, c.T, c.d_min, rule=rule, cloud_age=age, cull=False)
        assert a == b


@settings(max_examples=8, deadline=None, derandomize=True)
@given(seed=SEEDS)
def test_budget_cycles_match_the_reference(seed):
    """Whole cycles (close range, SSM alone, PFL alone) under random rules vs brute force."""
    from .reference import min_distance, pfl_ratio, sampled_max

    rng = np.random.default_rng(seed)
    for _ in range(4):
        c = random_cycle(rng, int(rng.integers(1, 4)), int(rng.integers(1, 5)), True, "quasi-static")
        rule, radius, age = random_rule(rng, c.T)
        state = replace(c.state, radius=np.full(c.state.n_segments, radius))
        ev = evaluate_cycle(state, c.qd, c.humans, c.T, c.d_min, rule=rule, cloud_age=age)
        split = rule.split_distance if rule.piecewise else math.inf
        bn, bf = rule.budget(radius, age, True), rule.budget(radius, age, False)
        u = u_ssm = u_pfl = 0.0
        for si in range(state.n_segments):
            seg = (state.r_a[si], state.r_b[si], state.J_a[si], state.J_b[si])
            for pj in range(c.humans.n_points):
                p, C, mh = c.humans.points[pj], float(c.humans.C[pj]), float(c.humans.mh_inv[pj])
                C_rule = C if rule.has_pfl else 0.0
                args = (*seg, state.B_inv, c.qd, p)
                comb = budget_sampled_max(*args, C_rule, mh, rule.ssm_time, bn, bf, split)
                pure, _ = sampled_max(lambda x: pfl_ratio(x, *seg, state.B_inv, c.qd, C, mh))  # noqa: B023
                if min_distance(seg[0], seg[1], p) < c.d_min:
                    if C_rule > 0:
                        comb = max(comb, pure)
                    elif pure > 0:
                        comb = math.inf  # no PFL allowance at close range
                u = max(u, comb)
                u_ssm = max(u_ssm, budget_sampled_max(*args, 0.0, 0.0, rule.ssm_time, bn, bf, split))
                u_pfl = max(u_pfl, pure)
        for got, want in ((ev.utilisation, u), (ev.utilisation_ssm, u_ssm), (ev.utilisation_pfl, u_pfl)):
            assert got >= want * (1 - 1e-12), (got, want, rule)
            if math.isinf(got):
                assert want > 1e6, (got, want, rule)
            else:
                assert got <= want * (1 + REL) + 1e-13, (got, want, rule)
