"""Degenerate inputs: zero-length segments, d = 0, segments that do not move, points moved away
from, C = 0, very large T_s, transient contact; and culling on/off giving identical results."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ssmcheck.criterion import HumanPoints, RobotState, evaluate_cycle
from ssmcheck.criterion.regions import ISO_TS_15066_TABLE, BodyRegion, region_constant, region_inverse_mass

from .cases import random_cycle
from .reference import (
    pair_ratio,
    pfl_ratio,
    random_inverse_inertia,
    random_rigid_segment,
    sampled_max,
    ssm_ratio,
)

T_S = 0.3


def one_pair(rng, n=4, length=None, p=None, C=0.5, mh=0.0, qd=None):
    r_a, r_b, J_a, J_b = random_rigid_segment(rng, n, length=length)
    B_inv = random_inverse_inertia(rng, n)
    qd = rng.normal(size=n) if qd is None else qd
    if p is None:
        p = r_a + 0.5 * (r_b - r_a) + np.array([0.1, -0.2, 0.15])
    state = RobotState(r_a[None], r_b[None], J_a[None], J_b[None], B_inv)
    humans = HumanPoints(np.asarray(p, float)[None], np.array([C]), np.array([mh]), np.array([0]))
    return state, qd, humans, (r_a, r_b, J_a, J_b, B_inv, qd, np.asarray(p, float))


def ref_u(args, C, mh, T):
    return sampled_max(lambda s: pair_ratio(s, *args, C, mh, T))[0]


def assert_nothing_approaches(ev):
    assert ev.utilisation == 0.0 and ev.delta == 1.0
    assert math.isnan(ev.margin) and ev.segment == -1 and ev.point == -1 and math.isnan(ev.s_star)
    assert ev.utilisation_ssm == 0.0 and ev.delta_ssm == 1.0


def test_zero_length_segment():
    """r_a = r_b (the Panda's joint-5/6 origins): alpha2 = 0, the ratio is constant in s."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        state, qd, humans, args = one_pair(rng, length=0.0, p=rng.normal(size=3) * 0.4)
        ev = evaluate_cycle(state, qd, humans, T_S, 0.0)
        u = max(float(pair_ratio(np.array([0.0]), *args, 0.5, 0.0, T_S)[0]), 0.0)
        assert ev.utilisation == pytest.approx(u, rel=1e-9, abs=1e-15)
        assert ev.delta <= (1.0 if u <= 1 else 1.0 / u)


def on_segment_pair(seed: int, s0: float, mh: float = 0.0, C: float = 0.5):
    """A rigid segment with dyadic ends and a point exactly on it at s0 (d = 0 in floating point)."""
    rng = np.random.default_rng(seed)
    n = 4
    r_a, L = np.array([0.25, -0.5, 0.125]), np.array([0.5, 0.25, -0.25])
    J_a, J_w = rng.normal(scale=0.4, size=(3, n)), rng.normal(size=(3, n))
    skew = np.array([[0, -L[2], L[1]], [L[2], 0, -L[0]], [-L[1], L[0], 0]])
    J_b = J_a - skew @ J_w
    B_inv = random_inverse_inertia(rng, n)
    qd = rng.normal(size=n)
    p = r_a + s0 * L
    state = RobotState(r_a[None], (r_a + L)[None], J_a[None], J_b[None], B_inv)
    humans = HumanPoints(p[None], np.array([C]), np.array([mh]), np.array([0]))
    return state, qd, humans, (r_a, r_a + L, J_a, J_b, B_inv, qd, p)


@pytest.mark.req("SSM-REQ-008")
@pytest.mark.parametrize("s0", [0.0, 0.375, 1.0])
@pytest.mark.parametrize("mh", [0.0, 0.5])
def test_point_on_segment(s0, mh):
    """d = 0: the ratio takes its one-sided limits at s0, and the pair is checked by pure PFL."""
    state, qd, humans, args = on_segment_pair(int(8 * s0 + 10 * mh), s0, mh)
    ev = evaluate_cycle(state, qd, humans, T_S, 0.0)
    assert ev.min_distance == 0.0
    eps = 1e-7
    sides = [s for s in (s0 - eps, s0 + eps) if 0 <= s <= 1]
    limit = max(float(pair_ratio(np.array([s]), *args, 0.5, mh, T_S)[0]) for s in sides)
    comb = ref_u(args, 0.5, mh, T_S)
    pfl = sampled_max(lambda s: pfl_ratio(s, *args[:6], 0.5, mh))[0]
    expected = max(limit, comb, pfl, 0.0)
    assert ev.utilisation == pytest.approx(expected, rel=1e-6)
    assert ev.utilisation >= expected * (1 - 1e-6)
    assert math.isinf(ev.utilisation_ssm) and ev.delta_ssm == 0.0  # SSM alone: nothing allowed at d = 0


@pytest.mark.req("SSM-REQ-008")
@pytest.mark.parametrize("how", ["qd_zero", "jacobian_zero"])
def test_segment_that_does_not_move(how):
    rng = np.random.default_rng(11)
    state, qd, humans, _ = one_pair(rng)
    if how == "qd_zero":
        qd = np.zeros_like(qd)
    else:
        Z = np.zeros_like(state.J_a)
        state = RobotState(state.r_a, state.r_b, Z, Z.copy(), state.B_inv)
    for d_min in (0.0, 10.0):  # also as a close-range pair: a point that does not move imposes nothing
        ev = evaluate_cycle(state, qd, humans, T_S, d_min)
        assert_nothing_approaches(ev)
        assert ev.utilisation_pfl == 0.0 and ev.delta_pfl == 1.0


@pytest.mark.req("SSM-REQ-005")
def test_point_moved_away_from_everywhere():
    """A translating segment moving away from the point: utilisation 0, delta 1, margin NaN."""
    J = np.array([[[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]])
    state = RobotState(np.zeros((1, 3)), np.array([[0.0, 0.0, 0.4]]), J, J.copy(), np.eye(2) * 0.2)
    humans = HumanPoints(np.array([[0.5, 0.1, 0.2]]), np.array([0.4]), np.array([0.0]), np.array([0]))
    ev = evaluate_cycle(state, np.array([-1.0, -0.2]), humans, T_S, 0.0)
    assert_nothing_approaches(ev)
    assert ev.min_distance == pytest.approx(math.hypot(0.5, 0.1))
    assert 0 < ev.utilisation_pfl and ev.delta_pfl <= 1.0  # PFL alone applies at any distance


@pytest.mark.req("SSM-REQ-009")
def test_c_zero_combined_is_ssm():
    """C = 0 (a region override max_force = 0): the combined bound is SSM alone."""
    region = BodyRegion("no_contact", 0.0, 30.0, 3.0)
    C = region_constant(region)
    assert C == 0.0
    rng = np.random.default_rng(5)
    state, qd, humans, args = one_pair(rng, C=C, qd=-np.array([1.0, -2.0, 0.5, 1.5]))
    ev = evaluate_cycle(state, qd, humans, T_S, 0.0)
    u_ssm = sampled_max(lambda s: ssm_ratio(s, *args, T_S))[0]
    assert u_ssm > 0
    assert ev.utilisation == pytest.approx(u_ssm, rel=1e-9) and ev.delta == ev.delta_ssm
    assert math.isinf(ev.utilisation_pfl) and ev.delta_pfl == 0.0  # allowed = 0 with v > 0
    close = evaluate_cycle(state, qd, humans, T_S, d_min=10.0)
    assert math.isinf(close.utilisation) and close.delta == 0.0 and close.close_range


def test_tiny_force_scale_tends_to_ssm():
    rng = np.random.default_rng(5)
    C = region_constant(ISO_TS_15066_TABLE["hand"], force_scale=1e-12)
    state, qd, humans, args = one_pair(rng, C=C, qd=-np.array([1.0, -2.0, 0.5, 1.5]))
    ev = evaluate_cycle(state, qd, humans, T_S, 0.0)
    assert ev.utilisation == pytest.approx(ref_u(args, C, 0.0, T_S), rel=1e-9)
    assert ev.utilisation == pytest.approx(ev.utilisation_ssm, rel=1e-9)


def test_very_large_stopping_time():
    """T_s = 1e6 s: d/T_s vanishes, the bound is PFL on the approach speed."""
    rng = np.random.default_rng(9)
    for _ in range(10):
        state, qd, humans, args = one_pair(rng, C=0.3, mh=0.25)
        ev = evaluate_cycle(state, qd, humans, 1e6, 0.0)
        u = max(ref_u(args, 0.3, 0.25, 1e6), 0.0)
        assert ev.utilisation == pytest.approx(u, rel=1e-9, abs=1e-15)
        assert ev.delta <= (1.0 if u <= 1 else 1.0 / u)


@pytest.mark.req("SSM-REQ-004")
@pytest.mark.parametrize("name", sorted(ISO_TS_15066_TABLE))
def test_transient_contact_constants(name):
    """F_max doubles and m_H^-1 enters, except skull/forehead and face (quasi-static values)."""
    r = ISO_TS_15066_TABLE[name]
    qs, tr = region_constant(r), region_constant(r, "transient")
    assert qs == pytest.approx(r.max_force / math.sqrt(1000 * r.spring_constant))
    if name in ("skull_forehead", "face"):
        assert tr == qs and region_inverse_mass(r, "transient") == 0.0
    else:
        assert tr == 2 * qs and region_inverse_mass(r, "transient") == pytest.approx(1 / r.effective_mass)
    assert region_inverse_mass(r) == 0.0


@pytest.mark.req("SSM-REQ-004")
def test_transient_pair_against_reference():
    rng = np.random.default_rng(21)
    region = ISO_TS_15066_TABLE["lower_arm"]
    C, mh = region_constant(region, "transient"), region_inverse_mass(region, "transient")
    for _ in range(10):
        state, qd, humans, args = one_pair(rng, C=C, mh=mh)
        ev = evaluate_cycle(state, qd, humans, T_S, 0.0)
        assert ev.utilisation == pytest.approx(max(ref_u(args, C, mh, T_S), 0.0), rel=1e-9, abs=1e-15)


def _fields(ev):
    d = dataclasses.asdict(ev)
    d.pop("n_fallback")
    return d


def _same(a, b) -> bool:
    return all(
        (x == y) or (isinstance(x, float) and math.isnan(x) and math.isnan(y))
        for x, y in zip(_fields(a).values(), _fields(b).values())
    )


@settings(max_examples=15, deadline=None, derandomize=True, database=None)
@given(seed=st.integers(0, 2**32 - 1), close=st.booleans(), transient=st.booleans())
def test_culling_on_and_off_identical(seed, close, transient):
    """cull=True/False: the same utilisation, deltas, binding and margin, to the bit."""
    rng = np.random.default_rng(seed)
    c = random_cycle(
        rng,
        int(rng.integers(1, 7)),
        int(rng.integers(50, 400)),
        close,
        "transient" if transient else "quasi-static",
    )
    a = evaluate_cycle(c.state, c.qd, c.humans, c.T, c.d_min, cull=True)
    b = evaluate_cycle(c.state, c.qd, c.humans, c.T, c.d_min, cull=False)
    assert _same(a, b), (_fields(a), _fields(b))
