"""The paper's Fig. 1 through evaluate_cycle: m_R = 14 kg, T_s = 0.5 s, upper arm (150 N, 30 N/mm).

A 1-DoF prismatic "robot" with B = 14 kg moves straight at the point, so m_R^-1(n) = 1/14 and
the allowed speeds are PFL C sqrt(1/14) = 0.2315 m/s, SSM d / T_s = 2 d, combined 2 d + 0.2315.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ssmcheck.criterion import HumanPoints, RobotState, evaluate_cycle
from ssmcheck.criterion.regions import ISO_TS_15066_TABLE, region_constant, region_inverse_mass

UPPER_ARM = ISO_TS_15066_TABLE["upper_arm"]
T_S = 0.5
M_R = 14.0
V_PFL = 150.0 / math.sqrt(30_000.0) * math.sqrt(1.0 / M_R)


def prismatic(length: float = 0.0) -> RobotState:
    """One prismatic joint along x carrying a segment along y of the given length [m]."""
    J = np.array([[[1.0], [0.0], [0.0]]])
    return RobotState(np.zeros((1, 3)), np.array([[0.0, length, 0.0]]), J, J.copy(), np.array([[1.0 / M_R]]))


def at(d: float, length: float = 0.0, contact: str = "quasi-static") -> HumanPoints:
    C = region_constant(UPPER_ARM, contact)
    mh = region_inverse_mass(UPPER_ARM, contact)
    return HumanPoints(np.array([[d, length / 2.0, 0.0]]), np.array([C]), np.array([mh]), np.array([0]))


@pytest.mark.req("SSM-REQ-003")
def test_pfl_speed_is_0_23():
    assert V_PFL == pytest.approx(0.2315, abs=5e-5)
    assert round(V_PFL, 2) == 0.23


@pytest.mark.req("SSM-REQ-001", "SSM-REQ-003")
@pytest.mark.parametrize("length", [0.0, 0.3])
@pytest.mark.parametrize("d", [0.05, 0.2, 0.5, 1.0])
def test_fig1_allowed_speeds(d, length):
    v = 3.0  # [m/s] commanded, straight at the point (faster than every allowed speed)
    ev = evaluate_cycle(prismatic(length), np.array([v]), at(d, length), T_S, d_min=0.0)
    assert ev.delta * v == pytest.approx(2.0 * d + V_PFL, rel=1e-9)  # combined: 2 d + 0.23
    assert ev.delta_ssm * v == pytest.approx(2.0 * d, rel=1e-9)  # SSM: 2 d
    assert ev.delta_pfl * v == pytest.approx(V_PFL, rel=1e-9)  # PFL: 0.23
    assert ev.allowed_speed == pytest.approx(2.0 * d + V_PFL, rel=1e-12)
    assert ev.approach_speed == pytest.approx(v, rel=1e-12)
    assert ev.margin == pytest.approx(2.0 * d + V_PFL - v, rel=1e-9)
    assert ev.min_distance == pytest.approx(d, rel=1e-12)
    assert (ev.segment, ev.point) == (0, 0)
    if length > 0:
        assert ev.s_star == pytest.approx(0.5, abs=1e-9)


def test_fig1_slow_motion_is_compliant():
    d = 0.3
    v = 0.99 * (2.0 * d + V_PFL)
    ev = evaluate_cycle(prismatic(), np.array([v]), at(d), T_S, d_min=0.0)
    assert ev.delta == 1.0 and ev.utilisation == pytest.approx(0.99, rel=1e-9)
    assert ev.utilisation <= 1 + 1e-9


@pytest.mark.req("SSM-REQ-004")
def test_fig1_transient_contact():
    """Transient: F_max doubles and m_H^-1 = 1/3 kg^-1 enters the square root."""
    d, v = 0.2, 2.0
    ev = evaluate_cycle(prismatic(), np.array([v]), at(d, contact="transient"), T_S, d_min=0.0)
    pfl = 300.0 / math.sqrt(30_000.0) * math.sqrt(1.0 / M_R + 1.0 / 3.0)
    assert ev.delta * v == pytest.approx(2.0 * d + pfl, rel=1e-9)
    assert ev.delta_pfl * v == pytest.approx(pfl, rel=1e-9)


@pytest.mark.req("SSM-REQ-008")
def test_fig1_close_range_is_pure_pfl():
    """Below d_min the pair also gets pure PFL on the full speed: the stricter, 0.23 m/s."""
    d, v = 0.04, 1.0
    ev = evaluate_cycle(prismatic(), np.array([v]), at(d), T_S, d_min=0.05)
    assert ev.close_range
    assert ev.delta * v == pytest.approx(V_PFL, rel=1e-9)
    ev_far = evaluate_cycle(prismatic(), np.array([v]), at(d), T_S, d_min=0.03)
    assert not ev_far.close_range and ev_far.delta * v == pytest.approx(2 * d + V_PFL, rel=1e-9)
