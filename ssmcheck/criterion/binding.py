"""Every term of the allowed speed at one (segment, point, s): the BindingPair (CONTRACT §4)."""

from __future__ import annotations

import math
from dataclasses import replace
from types import ModuleType
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from .rules import RuleParams
from .terms import SegmentTerms
from .types import BindingPair


class SegmentRow(NamedTuple):
    """One segment's rows of SegmentTerms: r_a, L, w_a, dw (3,) [m, m, m/s, m/s]; M_aa, M_s,
    M_dd (3, 3) [1/kg], M(s) = M_aa + s (M_s + s M_dd)."""

    r_a: NDArray[np.float64]
    L: NDArray[np.float64]
    w_a: NDArray[np.float64]
    dw: NDArray[np.float64]
    M_aa: NDArray[np.float64]
    M_s: NDArray[np.float64]
    M_dd: NDArray[np.float64]


class PairKey(NamedTuple):
    """Which pair, where, and its region: segment and point indices, s* in [0, 1], whether it is
    checked at close range, C [sqrt(N m)] and m_H^-1 [1/kg] of the point's region."""

    segment: int
    point: int
    s: float
    close_range: bool
    C: float
    mh: float


class PairAt(NamedTuple):
    """The pair at s*: e = p - r(s*) (3,) [m], w(s*) (3,) [m/s], M(s*) (3, 3) [1/kg], and the
    segment's L (3,) [m] (its axis stands in for n where d = 0)."""

    e: NDArray[np.float64]
    w: NDArray[np.float64]
    M: NDArray[np.float64]
    L: NDArray[np.float64]


def binding_pair(
    seg: SegmentTerms,
    segment: int,
    point: int,
    p: NDArray[np.float64],
    C: float,
    mh: float,
    s: float,
    close_range: bool,
    rule: RuleParams,
    radius: float,
    cloud_age: float,
    row: int | None = None,
) -> BindingPair:
    """The terms at s of pair (segment, point p): combined bound, or pure PFL at close range.

    C [sqrt(N m)] and mh [1/kg] of the point's region; radius [m] of the segment; cloud_age [s];
    row: the segment's index in seg when seg holds a subset (default: segment).
    """
    i = segment if row is None else row
    terms = SegmentRow(seg.r_a[i], seg.L[i], seg.w_a[i], seg.dw[i], seg.M_aa[i], seg.M_s[i], seg.M_dd[i])
    key = PairKey(segment, point, s, close_range, C, mh)
    return pair_terms(pair_at(terms, p, s), key, rule, radius, cloud_age)


def pair_at(seg: SegmentRow, p: NDArray[np.float64], s: float) -> PairAt:
    """e, w and M of a segment's rows at s for the point p (3,) [m]."""
    r_s = seg.r_a + s * seg.L
    return PairAt(p - r_s, seg.w_a + s * seg.dw, seg.M_aa + s * (seg.M_s + s * seg.M_dd), seg.L)


def pair_terms(
    at: PairAt,
    key: PairKey,
    rule: RuleParams,
    radius: float,
    cloud_age: float,
    reported: tuple[float, float] | None = None,
) -> BindingPair:
    """The BindingPair of a pair at s* (radius [m] of the segment, cloud_age [s]). reported: the
    (approach, allowed) speeds [m/s] the pair states instead of its own (the engine's, so that
    the cycle's flat fields and its pair agree bit for bit); S_r and S_s stay those of the pair's
    own approach speed."""
    e, w, M = at.e, at.w, at.M
    d = math.sqrt(e.dot(e))  # np.linalg.norm of a vector, without its checks
    near = d <= rule.split_distance
    v_h = rule.human_speed_near if near else rule.human_speed_far
    d_eff = d - rule.budget(radius, cloud_age, near)
    C_rule = key.C if rule.has_pfl else 0.0
    if key.close_range:
        speed = math.sqrt(w.dot(w))
        u = w / speed if speed > 0 else np.zeros(3)
        mr_inv = float(u @ M @ u)
        v, ssm = speed, 0.0
    else:
        n = e / d if d > 0 else _axis(at.L)
        mr_inv = float(n @ M @ n)
        v = abs(float(n @ w)) if d == 0 else float(n @ w)
        ssm = max(d_eff, 0.0) / rule.ssm_time
    pfl = C_rule * math.sqrt(max(mr_inv + key.mh, 0.0))
    approach, allowed = (v, ssm + pfl) if reported is None else reported
    stopping_time = rule.stopping_time
    return BindingPair(
        segment=int(key.segment),
        point=int(key.point),
        s_star=float(key.s),
        kind="close-range" if key.close_range else "combined",
        distance=d,
        d_eff=d_eff,
        radius=float(radius),
        approach_speed=approach,
        allowed_speed=allowed,
        ssm_term=ssm,
        pfl_term=pfl,
        region_constant=float(key.C),
        mr_inv=mr_inv,
        mh_inv=float(key.mh),
        human_speed=v_h,
        S_h=v_h * (rule.reaction_time + stopping_time),
        S_r=v * rule.reaction_time,
        S_s=rule.k * v * stopping_time,
    )


class PairRule(NamedTuple):
    """What pair_terms takes from a rule, for the compiled pair (compiled_pair): split distance
    [m], SSM time [s], v_h [m/s] and S_h = v_h (T_r + T_s) [m] on each side of the split, T_r
    [s], the stopping factor k, T_s [s], whether the rule has a PFL part."""

    split: float
    ssm_time: float
    v_near: float
    v_far: float
    S_h_near: float
    S_h_far: float
    reaction_time: float
    k: float
    stopping_time: float
    has_pfl: bool


def pair_rule(rule: RuleParams) -> PairRule | None:
    """The rule's PairRule, computed as pair_terms computes each term; None when one is not a
    plain float (pair_terms then keeps the types it makes, e.g. numpy floats of a numpy T_s)."""
    T, T_r = rule.stopping_time, rule.reaction_time
    out = PairRule(
        rule.split_distance,
        rule.ssm_time,
        rule.human_speed_near,
        rule.human_speed_far,
        rule.human_speed_near * (T_r + T),
        rule.human_speed_far * (T_r + T),
        T_r,
        rule.k,
        T,
        rule.has_pfl,
    )
    return out if all(type(x) is float for x in out[:-1]) else None


def budgets(rule: RuleParams, cloud_age: float) -> tuple[float, float] | None:
    """rule.budget(0, cloud_age, near) [m] for near and far pairs (radius 0), or None when one
    is not a plain float (pair_terms then keeps the type it makes)."""
    near, far = rule.budget(0.0, cloud_age, True), rule.budget(0.0, cloud_age, False)
    return (near, far) if type(near) is float and type(far) is float else None


def compiled_pair(
    kernel: ModuleType,
    seg: SegmentRow,
    p: NDArray[np.float64],
    key: PairKey,
    rule: PairRule,
    budget: tuple[float, float],
    reported: tuple[float, float],
) -> BindingPair:
    """pair_terms(pair_at(seg, p, key.s), key, rule, 0.0, cloud_age, reported) bit for bit, its
    floats computed by the compiled _kernel_binding.pair_floats (kernel) in one call; budget:
    budgets(rule, cloud_age) [m]; radius 0 [m]."""
    C_rule = key.C if rule.has_pfl else 0.0
    d, near, d_eff, v, mr_inv, ssm, pfl = kernel.pair_floats(
        *seg, p, key.s, key.close_range, C_rule, key.mh, rule.split, budget[0], budget[1], rule.ssm_time
    )
    v_h, S_h = (rule.v_near, rule.S_h_near) if near else (rule.v_far, rule.S_h_far)
    return BindingPair(
        int(key.segment),
        int(key.point),
        float(key.s),
        "close-range" if key.close_range else "combined",
        d,
        d_eff,
        0.0,
        reported[0],
        reported[1],
        ssm,
        pfl,
        float(key.C),
        mr_inv,
        float(key.mh),
        v_h,
        S_h,
        v * rule.reaction_time,
        rule.k * v * rule.stopping_time,
    )


def _axis(L: NDArray[np.float64]) -> NDArray[np.float64]:
    norm = float(np.linalg.norm(L))
    return L / norm if norm > 0 else np.zeros(3)


def scaled(b: BindingPair, factor: float) -> BindingPair:
    """The pair's terms for the joint velocity multiplied by factor (a power of two: exact)."""
    return replace(b, approach_speed=b.approach_speed * factor, S_r=b.S_r * factor, S_s=b.S_s * factor)
