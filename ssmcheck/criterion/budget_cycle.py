"""One cycle under a rule with a distance budget or an iso15066 rule (numpy, exact).

Same structure as engine.evaluate_paper: per-segment terms, every approaching pair maximised
exactly (budget.py; no culling), close-range pairs also checked by pure PFL on the full point
speed, SSM alone (the rule's SSM term with the budget) and PFL alone (C sqrt(m_R^-1(u) +
m_H^-1) on the full speed, whatever the rule). Utilisations are rounded up like the paper path.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .binding import binding_pair
from .budget import PairBudget, budget_ratio, clipped_approach, maximize_budget_pairs
from .cull import CULL_SLACK, q_lower_bound
from .engine import _nothing, _pfl_table, _pfl_values, delta_from_utilisation, round_up
from .pairs import PairGeometry, _on_segment_limits
from .rules import RuleParams
from .terms import SegmentTerms, closest_parameter, segment_terms
from .types import CycleEvaluation, HumanPoints, RobotState

Array = NDArray[np.float64]
Binding = tuple[int, int, float]


class CycleBudget:
    """The budget of every (segment, point) pair: near and far (S, P) [m], split [m] (inf: none)."""

    __slots__ = ("near", "far", "split")

    def __init__(self, rule: RuleParams, radius: Array, n_points: int, cloud_age: float) -> None:
        near = np.array([rule.budget(float(r), cloud_age, True) for r in radius])
        far = np.array([rule.budget(float(r), cloud_age, False) for r in radius])
        self.near = np.repeat(near[:, None], n_points, axis=1)
        self.far = np.repeat(far[:, None], n_points, axis=1)
        self.split = rule.split_distance if rule.piecewise else math.inf

    def pairs(self, si: NDArray[np.int64], pj: NDArray[np.int64]) -> PairBudget:
        """The budget of selected pairs."""
        return PairBudget(self.near[si, pj], self.far[si, pj], self.split)

    def d_eff(self, dist: Array) -> Array:
        """d - b at raw distances dist (S, P) [m], signed."""
        return dist - np.where(dist <= self.split, self.near, self.far)


def evaluate_budget(
    state: RobotState,
    qd: Array,
    humans: HumanPoints,
    rule: RuleParams,
    radius: Array,
    d_min: float,
    cloud_age: float,
    cull: bool = True,
) -> CycleEvaluation:
    """The cycle under `rule` with segment radii (S,) [m] and the cloud's age [s]; cull=False
    maximises every approaching pair (same result, slower)."""
    seg = segment_terms(state, qd)
    S, P = seg.L.shape[0], humans.n_points
    if P == 0 or S == 0:
        return _nothing(math.inf)
    pts = np.asarray(humans.points, dtype=float)
    C = np.asarray(humans.C, dtype=float)
    mh = np.asarray(humans.mh_inv, dtype=float)
    C_rule = C if rule.has_pfl else np.zeros_like(C)
    pairs = PairGeometry.build(seg, pts)
    close = (pairs.dist < d_min) | pairs.on_segment
    budget = CycleBudget(rule, radius, P, cloud_age)
    pfl_u, pfl_s, rows, n_fb = _pfl_table(seg, mh)
    u_pfl, _, _ = _pfl_values(pfl_u, pfl_s, rows, C, mh, close, pairs.dist)
    _, close_u, close_binding = _pfl_values(pfl_u, pfl_s, rows, C_rule, mh, close, pairs.dist)
    T = rule.ssm_time
    u, binding, fb1 = _budget_max(seg, pairs, C_rule, mh, T, budget, cull)
    zeros = np.zeros_like(C)
    u_ssm, _, fb2 = _budget_max(seg, pairs, zeros, zeros, T, budget, cull)
    close_range = False
    if close_u > u:
        u, binding, close_range = close_u, close_binding, True
    if math.isinf(u):  # the terms of the approaching pair with the smallest d_eff (CONTRACT §4)
        nearest = _smallest_d_eff(seg, pairs, budget)
        if nearest is not None:
            binding, close_range = nearest, bool(close[nearest[0], nearest[1]])
    u_r, u_ssm_r, u_pfl_r = round_up(u), round_up(u_ssm), round_up(u_pfl)
    n_fallback = n_fb + fb1 + fb2
    if binding is None or not u > 0:
        return CycleEvaluation(
            0.0,
            1.0,
            math.nan,
            -1,
            -1,
            math.nan,
            math.nan,
            math.nan,
            float(pairs.dist.min()),
            u_ssm_r,
            delta_from_utilisation(u_ssm_r),
            u_pfl_r,
            delta_from_utilisation(u_pfl_r),
            False,
            n_fallback,
            None,
            rule.definition.tag,
        )
    si, pj, s = binding
    bp = binding_pair(seg, si, pj, pts[pj], C[pj], mh[pj], s, close_range, rule, float(radius[si]), cloud_age)
    return CycleEvaluation(
        utilisation=u_r,
        delta=delta_from_utilisation(u_r),
        margin=bp.allowed_speed - bp.approach_speed,
        segment=si,
        point=pj,
        s_star=s,
        approach_speed=bp.approach_speed,
        allowed_speed=bp.allowed_speed,
        min_distance=float(pairs.dist.min()),
        utilisation_ssm=u_ssm_r,
        delta_ssm=delta_from_utilisation(u_ssm_r),
        utilisation_pfl=u_pfl_r,
        delta_pfl=delta_from_utilisation(u_pfl_r),
        close_range=close_range,
        n_fallback=n_fallback,
        binding=bp,
        rule=rule.definition.tag,
    )


def _budget_max(
    seg: SegmentTerms, pairs: PairGeometry, C: Array, mh: Array, T: float, budget: CycleBudget, cull: bool
) -> tuple[float, Binding | None, int]:
    """Max of the budgeted ratio over every pair: (u, (segment, point, s) or None, n_fallback).

    Where u = inf the binding is the approaching pair with the smallest d_eff (CONTRACT §4).
    """
    limit_u, limit_b = -math.inf, None
    if np.any(pairs.on_segment):
        limit_u, limit_b = _on_segment_limits(seg, pairs, C, mh, False)
    cand = (pairs.a_max > 0) & ~pairs.on_segment
    si, pj = np.nonzero(cand)
    best_u, binding, n_fb = 0.0, None, 0
    if si.size:
        pb = budget.pairs(si, pj)
        e0 = pairs.e0(si, pj)
        no_pfl = C[pj] == 0
        if np.any(no_pfl):  # an approach where d_eff <= 0 with no PFL term: inf, nothing to solve
            k = np.nonzero(no_pfl)[0]
            flag, _ = clipped_approach(seg, si[k], e0[k], PairBudget(pb.near[k], pb.far[k], pb.split))
            if np.any(flag):
                return math.inf, _smallest_d_eff(seg, pairs, budget), 0
        if cull:
            keep = _cull_budget(seg, pairs, si, pj, e0, C[pj], mh[pj], T, pb)
            si, pj, e0 = si[keep], pj[keep], e0[keep]
            pb = PairBudget(pb.near[keep], pb.far[keep], pb.split)
        u, s_star, n_fb = maximize_budget_pairs(seg, si, e0, C[pj], mh[pj], T, pb)
        i = int(np.argmax(u))
        if u[i] > 0:
            best_u, binding = float(u[i]), (int(si[i]), int(pj[i]), float(s_star[i]))
    if limit_u > best_u:
        best_u, binding = float(limit_u), limit_b
    if math.isinf(best_u):
        binding = _smallest_d_eff(seg, pairs, budget)
    return best_u, binding, n_fb


def _smallest_d_eff(seg: SegmentTerms, pairs: PairGeometry, budget: CycleBudget) -> Binding | None:
    """The approaching pair (alpha > 0 somewhere, or a moving point on it) with the smallest d_eff
    at its closest point."""
    moving = (pairs.a_max > 0) | pairs.on_segment
    if not np.any(moving):
        return None
    d_eff = np.where(moving, budget.d_eff(pairs.dist), np.inf)
    si, pj = np.unravel_index(int(np.argmin(d_eff)), d_eff.shape)
    e0 = pairs.e0(np.array([si]), np.array([pj]))[0]
    L = seg.L[si]
    LL = float(L @ L)
    s = min(max(float(e0 @ L) / LL, 0.0), 1.0) if LL > 0 else 0.0
    return int(si), int(pj), s


def _cull_budget(
    seg: SegmentTerms,
    pairs: PairGeometry,
    si: NDArray[np.int64],
    pj: NDArray[np.int64],
    e0: Array,
    C: Array,
    mh: Array,
    T: float,
    pb: PairBudget,
) -> NDArray[np.bool_]:
    """Pairs that can reach the cycle's maximum under the budget (docs/method.md §11).

    Upper bound per pair: alpha <= a_max, d >= d_min, b <= b_max, Q >= Q_min, so
    ratio <= a_max / (max(d_min - b_max, 0) d_min / T + C sqrt(Q_min)), rounded to the safe side;
    lower bound of the cycle maximum: the ratio itself at s = 0, 1/2, 1 and the closest point.
    """
    s_cl = closest_parameter(e0, seg.L[si])
    s_eval = np.stack([np.zeros_like(s_cl), np.ones_like(s_cl), s_cl, np.full_like(s_cl, 0.5)], axis=1)
    r, _, _ = budget_ratio(seg, si, e0, C, mh, s_eval, T, None, pb)
    lower = float(np.max(np.where(np.isnan(r), -np.inf, r)))
    if not lower > 0:
        return np.ones(si.shape[0], dtype=bool)
    d_min = pairs.dist[si, pj] * (1.0 - 1e-12)
    b_max = np.maximum(pb.near, pb.far) * (1.0 + 1e-12)
    q_min = q_lower_bound(seg, si, e0, mh)
    den = np.maximum(d_min - b_max, 0.0) * d_min * (1.0 - 1e-9) / T + C * np.sqrt(q_min)
    with np.errstate(divide="ignore", invalid="ignore"):
        ub = np.where(den > 0, pairs.a_max[si, pj] / np.where(den > 0, den, 1.0), np.inf)
    return np.asarray(ub >= lower * (1.0 - CULL_SLACK))
