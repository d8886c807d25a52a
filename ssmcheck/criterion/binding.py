"""Every term of the allowed speed at one (segment, point, s): the BindingPair (CONTRACT §4)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from .rules import RuleParams
from .terms import SegmentTerms
from .types import BindingPair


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
    r_s = seg.r_a[i] + s * seg.L[i]
    w = seg.w_a[i] + s * seg.dw[i]
    M = seg.M_aa[i] + s * (seg.M_s[i] + s * seg.M_dd[i])
    e = p - r_s
    d = float(np.linalg.norm(e))
    near = d <= rule.split_distance
    v_h = rule.human_speed_near if near else rule.human_speed_far
    d_eff = d - rule.budget(radius, cloud_age, near)
    C_rule = C if rule.has_pfl else 0.0
    if close_range:
        speed = float(np.linalg.norm(w))
        u = w / speed if speed > 0 else np.zeros(3)
        mr_inv = float(u @ M @ u)
        v, ssm = speed, 0.0
    else:
        n = e / d if d > 0 else _axis(seg.L[i])
        mr_inv = float(n @ M @ n)
        v = abs(float(n @ w)) if d == 0 else float(n @ w)
        ssm = max(d_eff, 0.0) / rule.ssm_time
    pfl = C_rule * math.sqrt(max(mr_inv + mh, 0.0))
    return BindingPair(
        segment=int(segment),
        point=int(point),
        s_star=float(s),
        kind="close-range" if close_range else "combined",
        distance=d,
        d_eff=d_eff,
        radius=float(radius),
        approach_speed=v,
        allowed_speed=ssm + pfl,
        ssm_term=ssm,
        pfl_term=pfl,
        region_constant=float(C),
        mr_inv=mr_inv,
        mh_inv=float(mh),
        human_speed=v_h,
        S_h=v_h * (rule.reaction_time + rule.stopping_time),
        S_r=v * rule.reaction_time,
        S_s=rule.k * v * rule.stopping_time,
    )


def _axis(L: NDArray[np.float64]) -> NDArray[np.float64]:
    norm = float(np.linalg.norm(L))
    return L / norm if norm > 0 else np.zeros(3)


def scaled(b: BindingPair, factor: float) -> BindingPair:
    """The pair's terms for the joint velocity multiplied by factor (a power of two: exact)."""
    return replace(b, approach_speed=b.approach_speed * factor, S_r=b.S_r * factor, S_s=b.S_s * factor)
