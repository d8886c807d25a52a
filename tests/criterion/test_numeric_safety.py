"""Numerical safety (issue 14): no NaN from finite input, a violation stays a violation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ssmcheck.criterion import HumanPoints, NonFiniteError, RobotState, _kernel, evaluate_cycle
from ssmcheck.criterion.regions import ISO_TS_15066_TABLE, region_constant
from ssmcheck.criterion.rules import parse_rule

C_ARM = region_constant(ISO_TS_15066_TABLE["upper_arm"], "quasi-static", 1.0)
T_S = 0.25


def prismatic(mass: float = 14.0) -> RobotState:
    """A 0.5 m beam on a prismatic joint along x: w = qd e_x at every s, m_R = mass."""
    J = np.array([[[1.0], [0.0], [0.0]]])
    return RobotState(np.zeros((1, 3)), np.array([[0.5, 0.0, 0.0]]), J, J.copy(), np.array([[1.0 / mass]]))


def humans(points: np.ndarray) -> HumanPoints:
    P = points.shape[0]
    return HumanPoints(points, np.full(P, C_ARM), np.zeros(P), np.zeros(P, dtype=np.int64))


#: one violating point 0.1 m ahead of the beam's end: allowed = 0.1/T_s + C/sqrt(14) < 1 m/s
VIOLATING = np.array([[0.6, 0.0, 0.0]])
BASE_U = 1.0 / (0.1 / T_S + C_ARM / math.sqrt(14.0))

extreme = st.floats(allow_nan=False, allow_infinity=False, width=64) | st.sampled_from(
    [1.7976931348623157e308, -1.7976931348623157e308, 1e160, -1e160, 5e-324, 0.0, 1e6, 1e154]
)
coords = st.lists(st.tuples(extreme, extreme, extreme), min_size=1, max_size=5)


@pytest.fixture(params=["numpy", "numba"])
def kernel(request):
    before = _kernel.active_kernel()
    _kernel.set_kernel(request.param)
    yield request.param
    _kernel.set_kernel(before)


def _check(ev, base_u: float) -> None:
    for name in ("utilisation", "delta", "utilisation_ssm", "delta_ssm", "utilisation_pfl", "delta_pfl"):
        assert not math.isnan(getattr(ev, name)), name
    assert ev.utilisation >= base_u * (1 - 1e-12)
    assert ev.utilisation > 1 + 1e-9  # still a violation


@settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(extra=coords)
def test_violation_survives_any_finite_points(kernel, extra):
    pts = np.vstack([VIOLATING, np.array(extra, dtype=float)])
    with np.errstate(all="ignore"):
        ev = evaluate_cycle(prismatic(), np.array([1.0]), humans(pts), T_S, 0.05)
    _check(ev, BASE_U)


@settings(
    max_examples=30,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(extra=coords)
def test_violation_survives_under_a_budget(kernel, extra):
    rule = parse_rule({"rule": "iso15066-combined", "reaction_time": 0.05}, T_S)
    pts = np.vstack([VIOLATING, np.array(extra, dtype=float)])
    base = evaluate_cycle(prismatic(), np.array([1.0]), humans(VIOLATING), T_S, 0.05, rule=rule)
    with np.errstate(all="ignore"):
        ev = evaluate_cycle(prismatic(), np.array([1.0]), humans(pts), T_S, 0.05, rule=rule)
    _check(ev, base.utilisation)


def test_far_point_alone_is_bounded_not_nan(kernel):
    pts = np.array([[1e160, 1e160, 1e160]])
    ev = evaluate_cycle(prismatic(), np.array([1.0]), humans(pts), T_S, 0.05)
    assert 0 <= ev.utilisation < 1e-150 and ev.delta == 1.0


@pytest.mark.parametrize("qd", [1e308, -1e308, 1.7976931348623157e308])
def test_huge_commanded_velocity_is_a_violation(kernel, qd):
    """u = BASE_U |qd| exactly where it fits in float64, inf beyond; never 0 or NaN."""
    ahead = VIOLATING if qd > 0 else np.array([[-0.1, 0.0, 0.0]])  # 0.1 m ahead either way
    ev = evaluate_cycle(prismatic(), np.array([qd]), humans(ahead), T_S, 0.05)
    expected = BASE_U * abs(qd)
    if math.isinf(expected):
        assert ev.utilisation == math.inf and ev.delta == 0.0
    else:
        assert ev.utilisation == pytest.approx(expected, rel=1e-11)  # rounded up 4e-12
        assert ev.utilisation >= expected * (1 - 1e-15) and ev.delta < 1e-307


def test_velocity_scaling_is_exact(kernel):
    """A velocity above the scaling threshold gives exactly 2^k times the utilisation."""
    a = evaluate_cycle(prismatic(), np.array([1.0]), humans(VIOLATING), T_S, 0.05)
    b = evaluate_cycle(prismatic(), np.array([2.0**40]), humans(VIOLATING), T_S, 0.05)
    assert b.utilisation == a.utilisation * 2.0**40
    assert b.binding is not None and b.binding.approach_speed == 2.0**40


def test_overflowing_segment_velocity_is_unverifiable(kernel):
    J = np.array([[[1e305], [0.0], [0.0]]])
    state = RobotState(np.zeros((1, 3)), np.array([[0.5, 0.0, 0.0]]), J, J.copy(), np.array([[1.0]]))
    with pytest.raises(NonFiniteError, match="non-finite segment velocity"):
        evaluate_cycle(state, np.array([1e5]), humans(VIOLATING), T_S, 0.05)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_point_is_unverifiable(kernel, bad):
    pts = np.vstack([VIOLATING, [[bad, 0.0, 0.0]]])
    with pytest.raises(NonFiniteError):
        evaluate_cycle(prismatic(), np.array([1.0]), humans(pts), T_S, 0.05)


@settings(
    max_examples=25,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(seed=st.integers(0, 2**32 - 1), extra=coords)
def test_random_robots_keep_their_violation_beside_extreme_points(kernel, seed, extra):
    """Random multi-segment cycles: extreme finite points never lower the utilisation nor make NaN."""
    from .cases import random_cycle

    rng = np.random.default_rng(seed)
    c = random_cycle(rng, int(rng.integers(1, 4)), int(rng.integers(1, 6)), rng.random() < 0.5, "transient")
    base = evaluate_cycle(c.state, c.qd, c.humans, c.T, c.d_min)
    X = np.array(extra, dtype=float)
    k = X.shape[0]
    h = HumanPoints(
        np.vstack([c.humans.points, X]),
        np.concatenate([c.humans.C, np.full(k, C_ARM)]),
        np.concatenate([c.humans.mh_inv, np.zeros(k)]),
        np.concatenate([c.humans.region, np.zeros(k, dtype=np.int64)]),
    )
    with np.errstate(all="ignore"):
        ev = evaluate_cycle(c.state, c.qd, h, c.T, c.d_min)
    for name in ("utilisation", "delta", "utilisation_ssm", "utilisation_pfl", "min_distance"):
        assert not math.isnan(getattr(ev, name)), name
    assert ev.utilisation >= base.utilisation * (1 - 1e-12)
    assert ev.delta <= base.delta


@pytest.mark.parametrize("scale", [1e290, 1e150])
def test_overflowing_reflected_mass_is_unverifiable_not_compliant(kernel, scale):
    # J qd finite (6e293 m/s toward the point) but J B^-1 J^T overflows: the PFL term became
    # infinite and the ratio 0, utilisation 0 for a violation (found in review); now unverifiable,
    # through evaluate_cycle and through the two-velocity path the audit takes
    from ssmcheck.criterion.velocities import evaluate_velocities

    J = np.zeros((1, 3, 2))
    J[0, 1, 0] = scale
    state = RobotState(np.zeros((1, 3)), np.array([[0.3, 0.0, 0.0]]), J, J.copy(), np.eye(2))
    cloud = humans(np.array([[0.1, 0.5, 0.0]]))
    qd = np.array([6e3 * 1e290 / scale, 0.0])
    with pytest.raises(NonFiniteError, match="reflected inverse mass"):
        evaluate_cycle(state, qd, cloud, T_S, 0.05)
    with pytest.raises(NonFiniteError, match="reflected inverse mass"):
        evaluate_velocities(state, [qd, qd], cloud, T_S, 0.05)


def test_large_but_representable_mass_is_still_evaluated(kernel):
    # the bound rejects only what could overflow: a Jacobian of 1e100 is evaluated (10 m/s
    # toward the point: SSM alone violated; the reflected mass 1e-200 kg lets PFL allow it)
    J = np.zeros((1, 3, 2))
    J[0, 1, 0] = 1e100
    state = RobotState(np.zeros((1, 3)), np.array([[0.3, 0.0, 0.0]]), J, J.copy(), np.eye(2))
    ev = evaluate_cycle(state, np.array([1e-99, 0.0]), humans(np.array([[0.1, 0.5, 0.0]])), T_S, 0.05)
    assert ev.utilisation_ssm > 1.0 and math.isfinite(ev.utilisation)
