"""One cycle through the combined SSM+PFL criterion (CONTRACT §4): exact, vectorised, culled.

Steps: per-segment terms; for every (segment, point) pair cheap exact quantities (distance,
approach at both ends) and an upper bound of the ratio; pairs whose bound is below a proven
lower bound of the cycle's maximum are culled; the rest are maximised exactly (ratio.py).
Close-range pairs (d < d_min) also get pure PFL on the full point speed (pfl.py), the
stricter counting. SSM alone and PFL alone are computed the same way. The utilisation is
rounded up (delta down) by SAFETY_ROUNDING relative.

Two kernels compute this (_kernel.py selects; SSMCHECK_KERNEL=auto|numba|numpy): the compiled
one (_kernel_numba.py, same mathematics fused into loops, docs/performance.md) and the numpy
path below, which also serves the rare cycles the compiled kernel hands back (a point exactly
on a segment, non-finite inputs).
"""

from __future__ import annotations

import math

import numpy as np

from . import _kernel
from .pfl import maximize_pfl
from .ratio import maximize_pairs
from .terms import (
    RIGIDITY_TOLERANCE,
    NonRigidSegmentError,
    SegmentTerms,
    closest_parameter,
    ratio_at,
    segment_terms,
)
from .types import CycleEvaluation, HumanPoints, RobotState

#: Relative round-up of every utilisation (so delta errs to the safe side).
SAFETY_ROUNDING = 4e-12
#: Culling keeps every pair whose upper bound is within this fraction of the lower bound.
CULL_SLACK = 1e-6


def delta_from_utilisation(u: float) -> float:
    """delta = min(1, 1/u), computed from the rounded-up utilisation, never rounded up."""
    if not u > 1.0:
        return 1.0
    if math.isinf(u):
        return 0.0
    return math.nextafter(1.0 / u, 0.0)


def round_up(u: float) -> float:
    """Utilisation rounded up by SAFETY_ROUNDING relative (0 and inf unchanged)."""
    if u > 0 and math.isfinite(u):
        return u * (1.0 + SAFETY_ROUNDING)
    return u


def evaluate_paper(
    state: RobotState,
    qd: np.ndarray,
    humans: HumanPoints,
    stopping_time: float,
    d_min: float,
    *,
    cull: bool = True,
) -> CycleEvaluation:
    """The paper's criterion (lucci2020, no budget) on one cycle: utilisation, exact delta,
    binding pair, SSM-alone and PFL-alone deltas. evaluate.evaluate_cycle is the public entry.

    stopping_time T_s [s] > 0; d_min [m] >= 0; qd (n,) the checked joint velocity [rad/s].
    With cull=False every approaching pair is maximised exactly (same result, slower).
    """
    if not stopping_time > 0:
        raise ValueError("stopping_time must be > 0")
    compiled = _kernel.numba_kernel()
    fast = _compiled_segment_terms(compiled, state, qd) if compiled is not None else None
    seg = fast[0] if fast is not None else segment_terms(state, qd)
    S, P = seg.L.shape[0], humans.n_points
    if P == 0 or S == 0:
        return _nothing(math.inf)
    pts = np.asarray(humans.points, dtype=float)
    C = np.asarray(humans.C, dtype=float)
    mh = np.asarray(humans.mh_inv, dtype=float)
    if compiled is not None and pts.shape == (P, 3) and C.shape == mh.shape == (P,):
        M_s = fast[1] if fast is not None else np.ascontiguousarray(seg.M_s)
        result = _evaluate_compiled(compiled, seg, M_s, pts, C, mh, float(stopping_time), float(d_min), cull)
        if result is not None:
            return result
    pairs = PairGeometry.build(seg, pts)
    close = (pairs.dist < d_min) | pairs.on_segment

    pfl_u, pfl_s, pfl_rows, fallbacks = _pfl_table(seg, mh)
    u_pfl, close_u, close_binding = _pfl_values(pfl_u, pfl_s, pfl_rows, C, mh, close, pairs.dist)

    comb, ssm, nfb = _pairs_max(seg, pairs, C, mh, stopping_time, cull)
    u_comb, kind, binding = comb
    if close_u > u_comb:
        u_comb, kind, binding = close_u, "pfl", close_binding
    return _assemble(
        seg,
        pts,
        C,
        mh,
        stopping_time,
        float(pairs.dist.min()),
        u_comb,
        kind,
        binding,
        ssm[0],
        u_pfl,
        fallbacks + nfb,
    )


_EMPTY_VALUES = np.zeros(0)
_EMPTY_INDEX = np.zeros(0, dtype=np.int64)


def _compiled_segment_terms(kernel, state: RobotState, qd):
    """(SegmentTerms, M_s) through the compiled kernel, or None when the shapes do not fit (the
    numpy path then reports the problem). Raises NonRigidSegmentError like segment_terms."""
    c = np.ascontiguousarray
    r_a, r_b = c(state.r_a, dtype=float), c(state.r_b, dtype=float)
    J_a, J_b = c(state.J_a, dtype=float), c(state.J_b, dtype=float)
    B_inv, qd = c(state.B_inv, dtype=float), c(qd, dtype=float)
    if (
        r_a.ndim != 2
        or r_a.shape[1:] != (3,)
        or r_b.shape != r_a.shape
        or qd.ndim != 1
        or J_a.shape != (r_a.shape[0], 3, qd.shape[0])
        or J_b.shape != J_a.shape
        or B_inv.shape != (qd.shape[0], qd.shape[0])
    ):
        return None
    L, w_a, dw, M_aa, M_ad, M_s, M_dd, bad = kernel.segment_arrays(
        r_a, r_b, J_a, J_b, B_inv, qd, RIGIDITY_TOLERANCE
    )
    if bad >= 0:
        raise NonRigidSegmentError(f"segment {int(bad)} is not rigid: (J_b - J_a)^T (r_b - r_a) != 0")
    return SegmentTerms(r_a=r_a, L=L, w_a=w_a, dw=dw, M_aa=M_aa, M_ad=M_ad, M_dd=M_dd), M_s


def _evaluate_compiled(kernel, seg: SegmentTerms, M_s, pts, C, mh, T: float, d_min: float, cull: bool):
    """The cycle through the compiled kernel (_kernel_numba.cycle); None: use the numpy path
    (a point exactly on a segment)."""
    c = np.ascontiguousarray
    args = (
        c(seg.r_a),
        c(seg.L),
        c(seg.w_a),
        c(seg.dw),
        c(seg.M_aa),
        M_s,
        c(seg.M_dd),
        c(pts),
        c(C),
        c(mh),
        T,
        d_min,
        bool(cull),
    )
    out = kernel.cycle(*args, _EMPTY_VALUES, _EMPTY_INDEX)
    if out[0] == 2:  # many distinct m_H^-1: group them here
        values, index = np.unique(mh, return_inverse=True)
        out = kernel.cycle(*args, c(values), c(index.reshape(-1).astype(np.int64)))
    status, min_d, u_c, ck, cp, cs, u_s, u_p, close_u, lk, lp, ls, n_fb, _n_exact = out
    if status != 0:
        return None
    u_comb, kind = float(u_c), "combined"
    binding = (int(ck), int(cp), float(cs)) if ck >= 0 else None
    if close_u > u_comb:
        u_comb, kind, binding = float(close_u), "pfl", (int(lk), int(lp), float(ls))

    def speeds(si, pj, s, kind):
        return kernel.binding_speeds(
            args[0],
            args[1],
            args[2],
            args[3],
            args[4],
            M_s,
            args[6],
            si,
            pts[pj, 0],
            pts[pj, 1],
            pts[pj, 2],
            C[pj],
            mh[pj],
            T,
            s,
            kind == "pfl",
        )

    return _assemble(
        seg, pts, C, mh, T, float(min_d), u_comb, kind, binding, float(u_s), float(u_p), int(n_fb), speeds
    )


class PairGeometry:
    """Exact per-pair quantities for all (segment, point) pairs, as (S, P) arrays.

    e0 = p - r_a (three coordinate arrays), D_min the squared distance to the segment [m^2],
    dist [m], a_max = max(alpha(0), alpha(1)) [m^2/s] (alpha is linear: its max over [0, 1]).
    """

    __slots__ = ("ex", "ey", "ez", "D_min", "dist", "a_max", "on_segment")

    @classmethod
    def build(cls, seg: SegmentTerms, pts: np.ndarray) -> PairGeometry:
        self = cls()
        ra, L = seg.r_a, seg.L
        self.ex = pts[None, :, 0] - ra[:, 0:1]
        self.ey = pts[None, :, 1] - ra[:, 1:2]
        self.ez = pts[None, :, 2] - ra[:, 2:3]
        LL = np.sum(L * L, axis=1)
        inv_LL = np.where(LL > 0, 1.0 / np.where(LL > 0, LL, 1.0), 0.0)[:, None]
        eL = self.dot(L)
        s_cl = np.clip(eL * inv_LL, 0.0, 1.0)
        cx = self.ex - s_cl * L[:, 0:1]
        cy = self.ey - s_cl * L[:, 1:2]
        cz = self.ez - s_cl * L[:, 2:3]
        self.D_min = cx * cx + cy * cy + cz * cz
        self.dist = np.sqrt(self.D_min)
        w_b = seg.w_a + seg.dw
        alpha0 = self.dot(seg.w_a)
        alpha1 = self.dot(w_b) - np.sum(L * w_b, axis=1)[:, None]
        self.a_max = np.maximum(alpha0, alpha1)
        self.on_segment = self.D_min == 0.0
        return self

    def dot(self, v: np.ndarray) -> np.ndarray:
        """e0 . v[s] for a per-segment vector v (S, 3) -> (S, P)."""
        return self.ex * v[:, 0:1] + self.ey * v[:, 1:2] + self.ez * v[:, 2:3]

    def e0(self, si: np.ndarray, pj: np.ndarray) -> np.ndarray:
        """e0 of selected pairs, (K, 3)."""
        return np.stack([self.ex[si, pj], self.ey[si, pj], self.ez[si, pj]], axis=1)


def _pfl_values(pfl_u, pfl_s, pfl_rows, C, mh, close, dist):
    """PFL-alone utilisation, and the close-range PFL candidate with its binding.

    PFL does not depend on the point, only on its segment and region (C, m_H^-1): the
    PFL-alone maximum is taken over distinct (C, m_H^-1) of the cycle.
    """
    combos, first = np.unique(np.stack([C, mh], axis=1), axis=0, return_index=True)
    cols = pfl_rows[first]
    u = pfl_u[:, cols]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(
            combos[:, 0] > 0, u / np.where(combos[:, 0] > 0, combos[:, 0], 1.0), np.where(u > 0, np.inf, 0.0)
        )
    u_pfl = float(np.max(ratio))
    if not np.any(close):
        return u_pfl, -np.inf, None
    si, pj = np.nonzero(close)
    pu = pfl_u[si, pfl_rows[pj]]
    with np.errstate(divide="ignore", invalid="ignore"):
        pr = np.where(C[pj] > 0, pu / np.where(C[pj] > 0, C[pj], 1.0), np.where(pu > 0, np.inf, 0.0))
    best = float(np.max(pr))
    tie = np.nonzero(pr == best)[0]
    k = tie[int(np.argmin(dist[si[tie], pj[tie]]))]
    return u_pfl, best, (int(si[k]), int(pj[k]), float(pfl_s[si[k], pfl_rows[pj[k]]]))


def _nothing(min_distance: float) -> CycleEvaluation:
    nan = math.nan
    return CycleEvaluation(0.0, 1.0, nan, -1, -1, nan, nan, nan, min_distance, 0.0, 1.0, 0.0, 1.0)


def _pfl_table(seg: SegmentTerms, mh: np.ndarray):
    """U_max per (segment, distinct m_H^-1); rows maps each point to its m_H^-1 column."""
    values, rows = np.unique(mh, return_inverse=True)
    S, M = seg.L.shape[0], values.size
    si = np.repeat(np.arange(S), M)
    mhv = np.tile(values, S)
    u, s_star, nfb = maximize_pfl(seg, si, mhv)
    return u.reshape(S, M), s_star.reshape(S, M), rows.reshape(-1), nfb


def _pairs_max(seg, pairs: PairGeometry, C, mh, T, cull):
    """Combined and SSM-alone maxima over all pairs, culled, solved in one exact batch.

    Returns ((u, "combined", binding), (u_ssm, "ssm", binding_ssm), n_fallback); binding is
    (segment, point, s) or None when nothing approaches.
    """
    zeros = np.zeros_like(C)
    limits = [(-np.inf, None), (-np.inf, None)]
    if np.any(pairs.on_segment):
        limits = [
            _on_segment_limits(seg, pairs, C, mh, False),
            _on_segment_limits(seg, pairs, zeros, zeros, True),
        ]
    approaching = pairs.a_max > 0
    if not np.any(approaching):
        return (
            (max(0.0, limits[0][0]), "combined", limits[0][1] if limits[0][0] > 0 else None),
            (max(0.0, limits[1][0]), "ssm", limits[1][1] if limits[1][0] > 0 else None),
            0,
        )
    cand = approaching & ~pairs.on_segment
    with np.errstate(divide="ignore", invalid="ignore"):
        ub1 = np.where(cand, T * pairs.a_max / pairs.D_min, -np.inf)
    if cull:
        si_c, pj_c = _cull(seg, pairs, C, mh, T, cand, ub1, False)
        si_s, pj_s = _cull(seg, pairs, zeros, zeros, T, cand, ub1, True)
    else:
        si_c, pj_c = np.nonzero(cand)
        si_s, pj_s = si_c, pj_c
    si = np.concatenate([si_c, si_s])
    pj = np.concatenate([pj_c, pj_s])
    C_k = np.concatenate([C[pj_c], np.zeros(pj_s.size)])
    mh_k = np.concatenate([mh[pj_c], np.zeros(pj_s.size)])
    u, s_star, nfb = maximize_pairs(seg, si, pairs.e0(si, pj), C_k, mh_k, T)
    out = []
    for part, kind, (limit_u, limit_b) in (
        (slice(0, si_c.size), "combined", limits[0]),
        (slice(si_c.size, si.size), "ssm", limits[1]),
    ):
        best_u, binding = 0.0, None
        uu = u[part]
        if uu.size:
            i = int(np.argmax(uu))
            if uu[i] > 0:
                best_u = float(uu[i])
                binding = (int(si[part][i]), int(pj[part][i]), float(s_star[part][i]))
        if limit_u > best_u:
            best_u, binding = float(limit_u), limit_b
        out.append((best_u, kind, binding))
    return out[0], out[1], nfb


def _lower_bound(seg, pairs: PairGeometry, C, mh, T, score: np.ndarray) -> float:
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


def _cull(seg, pairs: PairGeometry, C, mh, T, cand, ub1, ssm):
    """Pairs that can reach the cycle's maximum: two bounds, the cheap one on every pair.

    Stage 1: ratio <= ub1 = T a_max / D_min (the combined denominator is at least D/T). Stage 2,
    on the survivors: ratio <= a_max / (D_min/T + C sqrt(Q_min)), Q_min a lower bound of Q.
    """
    lower = _lower_bound(seg, pairs, C, mh, T, ub1)
    if not lower > 0:
        return np.nonzero(cand)
    threshold = lower * (1.0 - CULL_SLACK)
    si, pj = np.nonzero(ub1 >= threshold)
    if ssm or si.size == 0:
        return si, pj
    ub2 = _q_upper_bound(
        seg, si, pairs.e0(si, pj), C[pj], mh[pj], T, pairs.a_max[si, pj], pairs.D_min[si, pj]
    )
    keep = ub2 >= threshold
    return si[keep], pj[keep]


def _q_upper_bound(seg, si, e0, C, mh, T, a_max, D_min) -> np.ndarray:
    """Upper bound a_max / (D_min/T + C sqrt(Q_min)) for K pairs, Q_min rounded down."""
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
    q_min = np.maximum(q_min - 1e-9 * (np.abs(q0) + np.abs(q1) + np.abs(q2)), 0.0)
    den = D_min * (1.0 - 1e-9) / T + C * np.sqrt(q_min)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0, a_max / np.where(den > 0, den, 1.0), np.inf)


def _quadratic_min(c0, c1, c2):
    """Minimum over s in [0, 1] of c0 + c1 s + c2 s^2 (elementwise)."""
    end = np.minimum(c0, c0 + c1 + c2)
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.where(c2 > 0, -c1 / (2.0 * np.where(c2 > 0, c2, 1.0)), -1.0)
    inside = (v > 0) & (v < 1)
    vertex = np.where(inside, c0 - c1 * c1 / (4.0 * np.where(c2 > 0, c2, 1.0)), np.inf)
    return np.minimum(end, vertex)


def _on_segment_limits(seg, pairs: PairGeometry, C, mh, ssm):
    """One-sided limits of the ratio where a point lies exactly on a segment (d = 0).

    Rare (an exact zero distance), so a loop over those pairs only.
    """
    best, binding = -np.inf, None
    for si, pj in zip(*np.nonzero(pairs.on_segment)):
        e0 = pairs.e0(np.array([si]), np.array([pj]))[0]
        L = seg.L[si]
        norm_L = float(np.linalg.norm(L))
        s0 = float(np.dot(e0, L) / norm_L**2) if norm_L > 0 else 0.0
        w = seg.w_a[si] + s0 * seg.dw[si]
        speed = float(np.linalg.norm(w))
        if ssm or C[pj] == 0 or norm_L == 0:
            value = math.inf if (speed > 0 and (ssm or C[pj] == 0)) else 0.0
        else:
            Lh = L / norm_L
            M = seg.M_aa[si] + s0 * (seg.M_s[si] + s0 * seg.M_dd[si])
            den = C[pj] * math.sqrt(max(float(Lh @ M @ Lh) + mh[pj], 0.0))
            along = abs(float(Lh @ w))
            value = along / den if den > 0 else (math.inf if along > 0 else 0.0)
        if value > best:
            best, binding = value, (int(si), int(pj), s0)
    return best, binding


def _assemble(
    seg, pts, C, mh, T, min_distance, u, kind, binding, u_ssm, u_pfl, fallbacks, speeds=None
) -> CycleEvaluation:
    u_r, u_ssm_r, u_pfl_r = round_up(u), round_up(u_ssm), round_up(u_pfl)
    if binding is None or not u > 0:
        base = _nothing(min_distance)
        return CycleEvaluation(
            0.0,
            1.0,
            base.margin,
            -1,
            -1,
            base.s_star,
            base.approach_speed,
            base.allowed_speed,
            min_distance,
            u_ssm_r,
            delta_from_utilisation(u_ssm_r),
            u_pfl_r,
            delta_from_utilisation(u_pfl_r),
            False,
            fallbacks,
        )
    si, pj, s = binding
    if speeds is None:
        v, allowed = binding_speeds(seg, si, pts[pj], C[pj], mh[pj], T, s, kind)
    else:
        v, allowed = speeds(si, pj, s, kind)
    v, allowed = float(v), float(allowed)
    return CycleEvaluation(
        utilisation=u_r,
        delta=delta_from_utilisation(u_r),
        margin=allowed - v,
        segment=si,
        point=pj,
        s_star=s,
        approach_speed=v,
        allowed_speed=allowed,
        min_distance=min_distance,
        utilisation_ssm=u_ssm_r,
        delta_ssm=delta_from_utilisation(u_ssm_r),
        utilisation_pfl=u_pfl_r,
        delta_pfl=delta_from_utilisation(u_pfl_r),
        close_range=(kind == "pfl"),
        n_fallback=fallbacks,
    )


def binding_speeds(seg, si, p, C, mh, T, s, kind) -> tuple[float, float]:
    """(v, allowed) [m/s] at the binding pair: approach speed and combined bound, or PFL speeds."""
    e = p - (seg.r_a[si] + s * seg.L[si])
    w = seg.w_a[si] + s * seg.dw[si]
    M = seg.M_aa[si] + s * (seg.M_s[si] + s * seg.M_dd[si])
    if kind == "pfl":
        speed = float(np.linalg.norm(w))
        if speed == 0:
            return 0.0, math.nan
        u = w / speed
        return speed, float(C * math.sqrt(max(float(u @ M @ u) + mh, 0.0)))
    d = float(np.linalg.norm(e))
    if d == 0:
        L = seg.L[si]
        n = L / np.linalg.norm(L) if np.linalg.norm(L) > 0 else np.zeros(3)
        v = abs(float(n @ w))
        return v, float(C * math.sqrt(max(float(n @ M @ n) + mh, 0.0)))
    n = e / d
    v = float(n @ w)
    return v, float(d / T + C * math.sqrt(max(float(n @ M @ n) + mh, 0.0)))
