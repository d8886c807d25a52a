"""Culling of the pairs that cannot bind (docs/method.md §5): two exact upper bounds of the ratio
against a proven lower bound of the cycle maximum; culling on and off give identical results."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .pairs import PairGeometry
from .terms import SegmentTerms, closest_parameter, ratio_at

#: Culling keeps every pair whose upper bound is within this fraction of the lower bound.
CULL_SLACK = 1e-6


def _lower_bound(
    seg: SegmentTerms,
    pairs: PairGeometry,
    C: NDArray[np.float64],
    mh: NDArray[np.float64],
    T: float,
    score: NDArray[np.float64],
) -> float:
    """A true lower bound of the maximum: the ratio evaluated at a few s for a few likely pairs
    (largest bound, nearest approaching pair, fastest approach)."""
    finite = np.isfinite(score)
    if not np.any(finite):
        return 0.0
    picks = {
        int(np.argmax(np.where(finite, score, -np.inf))),
        int(np.argmin(np.where(finite, pairs.D_min, np.inf))),
        int(np.argmax(np.where(finite, pairs.a_max, -np.inf))),
    }
    si, pj = np.unravel_index(np.array(sorted(picks)), score.shape)
    e0 = pairs.e0(si, pj)
    s_cl = closest_parameter(e0, seg.L[si])
    s_eval = np.stack([np.zeros_like(s_cl), np.ones_like(s_cl), s_cl, np.full_like(s_cl, 0.5)], 1)
    r, *_ = ratio_at(seg, si, e0, C[pj], mh[pj], s_eval, T)
    r = np.where(np.isnan(r), -np.inf, r)
    return float(np.max(r))


def _cull(
    seg: SegmentTerms,
    pairs: PairGeometry,
    C: NDArray[np.float64],
    mh: NDArray[np.float64],
    T: float,
    cand: NDArray[np.bool_],
    ub1: NDArray[np.float64],
    ssm: bool,
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Pairs that can reach the cycle's maximum: two bounds, the cheap one on every pair.

    Stage 1: ratio <= ub1 = T a_max / D_min (the combined denominator is at least D/T). Stage 2,
    on the survivors: ratio <= a_max / (D_min/T + C sqrt(Q_min)), Q_min a lower bound of Q.
    """
    lower = _lower_bound(seg, pairs, C, mh, T, ub1)
    if not lower > 0:
        ci, cj = np.nonzero(cand)
        return ci, cj
    threshold = lower * (1.0 - CULL_SLACK)
    si, pj = np.nonzero(ub1 >= threshold)
    if ssm or si.size == 0:
        return si, pj
    ub2 = _q_upper_bound(
        seg, si, pairs.e0(si, pj), C[pj], mh[pj], T, pairs.a_max[si, pj], pairs.D_min[si, pj]
    )
    keep = ub2 >= threshold
    return si[keep], pj[keep]


def _q_upper_bound(
    seg: SegmentTerms,
    si: NDArray[np.int64],
    e0: NDArray[np.float64],
    C: NDArray[np.float64],
    mh: NDArray[np.float64],
    T: float,
    a_max: NDArray[np.float64],
    D_min: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Upper bound a_max / (D_min/T + C sqrt(Q_min)) for K pairs, Q_min rounded down."""
    q_min = q_lower_bound(seg, si, e0, mh)
    den = D_min * (1.0 - 1e-9) / T + C * np.sqrt(q_min)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0, a_max / np.where(den > 0, den, 1.0), np.inf)


def _quadratic_min(
    c0: NDArray[np.float64], c1: NDArray[np.float64], c2: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Minimum over s in [0, 1] of c0 + c1 s + c2 s^2 (elementwise)."""
    end = np.minimum(c0, c0 + c1 + c2)
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.where(c2 > 0, -c1 / (2.0 * np.where(c2 > 0, c2, 1.0)), -1.0)
    inside = (v > 0) & (v < 1)
    vertex = np.where(inside, c0 - c1 * c1 / (4.0 * np.where(c2 > 0, c2, 1.0)), np.inf)
    return np.minimum(end, vertex)


def q_lower_bound(
    seg: SegmentTerms, si: NDArray[np.int64], e0: NDArray[np.float64], mh: NDArray[np.float64]
) -> NDArray[np.float64]:
    """A lower bound (rounded down, >= 0) of Q(s) = e^T M(s) e + m_H^-1 D over s in [0, 1] for K
    pairs (Q is quadratic in s for a rigid segment, docs/method.md §2)."""
    L = seg.L[si]
    d0 = np.sum(e0 * e0, axis=1)
    d1 = -2.0 * np.sum(e0 * L, axis=1)
    d2 = np.sum(L * L, axis=1)
    Maa, Ms, Mdd = seg.M_aa[si], seg.M_s[si], seg.M_dd[si]
    Me = np.einsum("kij,kj->ki", Maa, e0)
    MaaL = np.einsum("kij,kj->ki", Maa, L)
    MdaL = np.einsum("kji,kj->ki", seg.M_ad[si], L)
    q0 = np.sum(e0 * Me, axis=1) + mh * d0
    q1 = np.einsum("ki,kij,kj->k", e0, Ms, e0) - 2.0 * np.sum(e0 * MaaL, axis=1) + mh * d1
    q2 = (
        np.einsum("ki,kij,kj->k", e0, Mdd, e0)
        - 2.0 * np.sum(e0 * MdaL, axis=1)
        + np.sum(L * MaaL, axis=1)
        + mh * d2
    )
    q_min = _quadratic_min(q0, q1, q2)
    return np.maximum(q_min - 1e-9 * (np.abs(q0) + np.abs(q1) + np.abs(q2)), 0.0)
