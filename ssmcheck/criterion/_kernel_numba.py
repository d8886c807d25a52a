"""Compiled (numba) kernel of one cycle: the mathematics of ratio.py, pfl.py and engine.py fused
into loops over (segment, point) pairs, with no per-call numpy overhead.

Same definitions, same candidates, same guards as the numpy path:
- per pair, the combined (or SSM-alone, C = 0) ratio is maximised over s in [0, 1] at the ends,
  at the closest line point, and at every real root of the stationary polynomial F (degree 6,
  expanded about the closest line point; degree 2 for C = 0) and of F' in the interval. The roots
  are isolated exactly on the interval (derivative sequence + bracketed Newton/bisection), not
  through companion eigenvalues; a candidate only adds an evaluation point. The ratio is always
  evaluated directly, then cross-checked on the 17-point grid; a pair the grid beats falls back
  to the same dense grid + golden-section bracketing, inflated to the safe side.
- pure PFL per (segment, distinct m_H^-1): degree-5 stationary polynomial, same guards.
- culling: a pair is maximised only if T a_max / D_min and a_max / (D_min/T + C sqrt(Q_min))
  reach (1 - CULL_SLACK) of a true lower bound of the cycle maximum (the exact maximum of a few
  likely pairs, raised as pairs are solved). Q_min bounds the full quartic e^T M(s) e + m_H^-1 D
  from below (cubic and quartic terms, zero for a rigid segment, are subtracted in magnitude).
- a point exactly on a segment (d = 0) is rare: the kernel reports it and the engine uses the
  numpy path for that cycle.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._kernel_pair import _OPT, _line_bound, _pair_max, _pfl_floor_t, _pfl_max, _segment_table

CULL_SLACK = 1e-6
SCOUT_STRIDE = 16
MAX_DISTINCT_MH = 64
_BUF = 24


# ----------------------------------------------------------------------------- the cycle


@njit(**_OPT)
def _distinct(values, index):
    """Distinct entries of values (first-seen order) and each entry's index; ok=False if too many."""
    out = np.empty(MAX_DISTINCT_MH)
    n = 0
    last = 0
    for p in range(values.shape[0]):
        x = values[p]
        if n > 0 and out[last] == x:
            index[p] = last
            continue
        found = -1
        for j in range(n):
            if out[j] == x:
                found = j
                break
        if found < 0:
            if n == MAX_DISTINCT_MH:
                return out[:0].copy(), False
            out[n] = x
            found = n
            n += 1
        index[p] = found
        last = found
    return out[:n].copy(), True


@njit(**_OPT)
def _geometry(r_a, L, w_a, dw, pts, Dm, amax, C, T, sqrt_m, est):
    """Squared distance to the segment D_min and a_max = max(alpha(0), alpha(1)) of every pair,
    and est = a_max / (D_min/T + C sqrt(D_min) sqrt_m[k]): a heuristic only (picks a likely
    binding pair for the first lower bound), never used as a bound."""
    S = L.shape[0]
    P = pts.shape[0]
    px = np.ascontiguousarray(pts[:, 0])
    py = np.ascontiguousarray(pts[:, 1])
    pz = np.ascontiguousarray(pts[:, 2])
    for k in range(S):
        Lx, Ly, Lz = L[k, 0], L[k, 1], L[k, 2]
        LL = Lx * Lx + Ly * Ly + Lz * Lz
        inv_LL = 1.0 / LL if LL > 0 else 0.0
        rx, ry, rz = r_a[k, 0], r_a[k, 1], r_a[k, 2]
        wax, way, waz = w_a[k, 0], w_a[k, 1], w_a[k, 2]
        wbx, wby, wbz = wax + dw[k, 0], way + dw[k, 1], waz + dw[k, 2]
        Lwb = Lx * wbx + Ly * wby + Lz * wbz
        Dk = Dm[k]
        ak = amax[k]
        ek = est[k]
        smk = sqrt_m[k]
        for p in range(P):
            ex = px[p] - rx
            ey = py[p] - ry
            ez = pz[p] - rz
            t = (ex * Lx + ey * Ly + ez * Lz) * inv_LL
            s_cl = min(max(t, 0.0), 1.0)
            cx = ex - s_cl * Lx
            cy = ey - s_cl * Ly
            cz = ez - s_cl * Lz
            D = cx * cx + cy * cy + cz * cz
            a = max(ex * wax + ey * way + ez * waz, (ex * wbx + ey * wby + ez * wbz) - Lwb)
            Dk[p] = D
            ak[p] = a
            ek[p] = a / (D / T + C[p] * math.sqrt(D) * smk)


@njit(**_OPT)
def _solve_pairs(
    r_a,
    L,
    w_a,
    dw,
    Maa,
    Ms,
    Mdd,
    pts,
    C,
    mh,
    T,
    Dm,
    amax,
    cull,
    thr_c,
    thr_s,
    stride,
    work,
    chain,
    b1,
    b2,
    roots,
):
    """Pass 2 over the points p = 0, stride, 2 stride, ... of every segment: bounds, then the
    exact maximum of the pairs that can reach the thresholds. Returns (thr_c, thr_s, best_c,
    seg, point, s, best_s, n_fallback, n_exact)."""
    S = L.shape[0]
    P = pts.shape[0]
    tab = _segment_table(L, Maa, Ms, Mdd)
    best_c, ck, cp, cs = 0.0, -1, -1, np.nan
    best_s = 0.0
    n_fb = 0
    n_exact = 0
    for k in range(S):
        for p in range(0, P, stride):
            a = amax[k, p]
            if not a > 0:
                continue
            D = Dm[k, p]
            ta = T * a  # T a / D >= thr  <=>  T a >= thr D  (D > 0)
            ok_s = ta >= thr_s * D
            ok_c = ta >= thr_c * D
            if not (ok_s or ok_c):
                continue
            ex = pts[p, 0] - r_a[k, 0]
            ey = pts[p, 1] - r_a[k, 1]
            ez = pts[p, 2] - r_a[k, 2]
            if cull:  # the closed-form bound without the PFL term bounds both ratios
                g0 = _line_bound(k, L, w_a, dw, ex, ey, ez, 0.0, T)
                ok_s = ok_s and g0 >= thr_s
                ok_c = ok_c and g0 >= thr_c
            if ok_s:
                u, s, fb = _pair_max(
                    k, L, w_a, dw, Maa, Ms, Mdd, ex, ey, ez, 0.0, 0.0, T, work, chain, b1, b2, roots
                )
                n_fb += fb
                n_exact += 1
                if u > best_s:
                    best_s = u
                    if cull:
                        thr_s = max(thr_s, u * (1.0 - CULL_SLACK))
            if ok_c and ta >= thr_c * D:
                if cull:
                    c = _pfl_floor_t(tab, k, L, ex, ey, ez, C[p], mh[p])
                    if _line_bound(k, L, w_a, dw, ex, ey, ez, c, T) < thr_c:
                        continue
                u, s, fb = _pair_max(
                    k, L, w_a, dw, Maa, Ms, Mdd, ex, ey, ez, C[p], mh[p], T, work, chain, b1, b2, roots
                )
                n_fb += fb
                n_exact += 1
                if u > best_c:
                    best_c, ck, cp, cs = u, k, p, s
                    if cull:
                        thr_c = max(thr_c, u * (1.0 - CULL_SLACK))
    return thr_c, thr_s, best_c, ck, cp, cs, best_s, n_fb, n_exact


@njit(**_OPT)
def _pfl_ratio(u, C):
    if C > 0:
        return u / C
    return np.inf if u > 0 else 0.0


@njit(**_OPT)
def _finite_inputs(r_a, L, w_a, dw, Maa, Ms, Mdd, pts, C, mh):
    """True when every input of the cycle is finite."""
    for p in range(pts.shape[0]):
        if not (
            np.isfinite(pts[p, 0])
            and np.isfinite(pts[p, 1])
            and np.isfinite(pts[p, 2])
            and np.isfinite(C[p])
            and np.isfinite(mh[p])
        ):
            return False
    for k in range(L.shape[0]):
        for i in range(3):
            if not (
                np.isfinite(r_a[k, i])
                and np.isfinite(L[k, i])
                and np.isfinite(w_a[k, i])
                and np.isfinite(dw[k, i])
            ):
                return False
            for j in range(3):
                if not (np.isfinite(Maa[k, i, j]) and np.isfinite(Ms[k, i, j]) and np.isfinite(Mdd[k, i, j])):
                    return False
    return True


@njit(**_OPT)
def _pfl_table(w_a, dw, Maa, Ms, Mdd, C, mh_vals, mh_idx, work, chain, b1, b2, roots):
    """Pure PFL per (segment, distinct m_H^-1): (U_max, s_star, PFL-alone utilisation, n_fb)."""
    S = w_a.shape[0]
    M = mh_vals.shape[0]
    U = np.empty((S, M))
    Us = np.empty((S, M))
    umax = np.full(M, -np.inf)
    n_fb = 0
    for k in range(S):
        for m in range(M):
            u, s, fb = _pfl_max(k, w_a, dw, Maa, Ms, Mdd, mh_vals[m], work, chain, b1, b2, roots)
            U[k, m] = u
            Us[k, m] = s
            n_fb += fb
            umax[m] = max(umax[m], u)
    u_pfl = -np.inf
    for p in range(C.shape[0]):
        u_pfl = max(u_pfl, _pfl_ratio(umax[mh_idx[p]], C[p]))
    return U, Us, u_pfl, n_fb


@njit(**_OPT)
def _thresholds(r_a, L, w_a, dw, Maa, Ms, Mdd, pts, C, mh, T, pk, pp, work, chain, b1, b2, roots):
    """Cull thresholds (1 - CULL_SLACK) x the exact maxima (combined, SSM-alone) of the picks:
    true lower bounds of the cycle's maxima; -inf where no pick is positive."""
    lower_c = -np.inf
    lower_s = -np.inf
    for i in range(pk.shape[0]):
        k, p = pk[i], pp[i]
        if k < 0:
            continue
        ex = pts[p, 0] - r_a[k, 0]
        ey = pts[p, 1] - r_a[k, 1]
        ez = pts[p, 2] - r_a[k, 2]
        u, s, fb = _pair_max(
            k, L, w_a, dw, Maa, Ms, Mdd, ex, ey, ez, C[p], mh[p], T, work, chain, b1, b2, roots
        )
        lower_c = max(lower_c, u)
        u, s, fb = _pair_max(k, L, w_a, dw, Maa, Ms, Mdd, ex, ey, ez, 0.0, 0.0, T, work, chain, b1, b2, roots)
        lower_s = max(lower_s, u)
    thr_c = lower_c * (1.0 - CULL_SLACK) if lower_c > 0 else -np.inf
    thr_s = lower_s * (1.0 - CULL_SLACK) if lower_s > 0 else -np.inf
    return thr_c, thr_s


@njit(**_OPT)
def cycle(r_a, L, w_a, dw, Maa, Ms, Mdd, pts, C, mh, T, d_min, cull, mh_vals, mh_idx):
    """One cycle. mh_vals/mh_idx: distinct m_H^-1 and each point's column (empty: computed here).

    Returns (status, min_distance, u_comb, seg, point, s, u_ssm, u_pfl, close_u, close_seg,
    close_point, close_s, n_fallback, n_exact); status 1: a point lies on a segment, or an input
    is not finite (use the numpy path);
    status 2: too many distinct m_H^-1 (pass mh_vals/mh_idx).
    """
    S = L.shape[0]
    P = pts.shape[0]
    nan = np.nan
    if not _finite_inputs(r_a, L, w_a, dw, Maa, Ms, Mdd, pts, C, mh):
        return 1, nan, nan, -1, -1, nan, nan, nan, nan, -1, -1, nan, 0, 0  # numpy semantics
    if mh_vals.shape[0] == 0:
        mh_idx = np.empty(P, dtype=np.int64)
        mh_vals, ok = _distinct(mh, mh_idx)
        if not ok:
            return 2, nan, nan, -1, -1, nan, nan, nan, nan, -1, -1, nan, 0, 0
    work = np.zeros(8)
    chain = np.zeros((8, 8))
    b1 = np.zeros(_BUF)
    b2 = np.zeros(_BUF)
    roots = np.zeros(2 * _BUF)
    n_exact = 0  # pairs maximised exactly (SSM-alone and combined), for benchmarks
    U, Us, u_pfl, n_fb = _pfl_table(w_a, dw, Maa, Ms, Mdd, C, mh_vals, mh_idx, work, chain, b1, b2, roots)
    # pass 1: geometry of every pair (branch-free, vectorisable), then a scan for the minimum
    # distance, points on a segment, close-range PFL and the picks for the lower bound
    Dm = np.empty((S, P))
    amax = np.empty((S, P))
    est = np.empty((S, P))
    sqrt_m = np.empty(S)
    for k in range(S):
        sqrt_m[k] = math.sqrt(max((Maa[k, 0, 0] + Maa[k, 1, 1] + Maa[k, 2, 2]) / 3.0, 0.0))
    _geometry(r_a, L, w_a, dw, pts, Dm, amax, C, T, sqrt_m, est)
    min_D = np.inf
    dmin2 = d_min * d_min * (1.0 + 1e-12)
    close_u, close_d, cl_k, cl_p, cl_s = -np.inf, np.inf, -1, -1, nan
    pick_ub_a, pick_ub_D = 0.0, 1.0
    pick_d, pick_a, pick_e = np.inf, -np.inf, -np.inf
    pk = np.full(4, -1, dtype=np.int64)  # segment and point of the four likely pairs
    pp = np.full(4, -1, dtype=np.int64)
    any_cand = False
    for k in range(S):
        for p in range(P):
            D = Dm[k, p]
            if D < min_D:
                min_D = D
            if D <= dmin2:
                if D == 0.0:
                    return 1, nan, nan, -1, -1, nan, nan, nan, nan, -1, -1, nan, 0, 0
                d = math.sqrt(D)
                if d < d_min:
                    m = mh_idx[p]
                    pr = _pfl_ratio(U[k, m], C[p])
                    if pr > close_u or (pr == close_u and d < close_d):
                        close_u, close_d, cl_k, cl_p, cl_s = pr, d, k, p, Us[k, m]
            a = amax[k, p]
            if a > 0:
                any_cand = True
                if a * pick_ub_D > pick_ub_a * D:  # T a / D larger, without a division
                    pick_ub_a, pick_ub_D, pk[0], pp[0] = a, D, k, p
                if D < pick_d:
                    pick_d, pk[1], pp[1] = D, k, p
                if a > pick_a:
                    pick_a, pk[2], pp[2] = a, k, p
                if est[k, p] > pick_e:
                    pick_e, pk[3], pp[3] = est[k, p], k, p
    min_d = math.sqrt(min_D)  # sqrt is monotone and correctly rounded: = min of the distances
    best_c, ck, cp, cs = 0.0, -1, -1, nan
    best_s = 0.0
    if not any_cand:
        return 0, min_d, best_c, ck, cp, cs, best_s, u_pfl, close_u, cl_k, cl_p, cl_s, n_fb, n_exact
    thr_c, thr_s = -np.inf, -np.inf
    if cull:
        thr_c, thr_s = _thresholds(
            r_a, L, w_a, dw, Maa, Ms, Mdd, pts, C, mh, T, pk, pp, work, chain, b1, b2, roots
        )
    # pass 2: exact maxima of the pairs that can reach the threshold (raised as we go). With
    # culling, a scouting pass over every SCOUT_STRIDE-th point first raises the thresholds
    # (its values are true maxima of real pairs, so true lower bounds); the full pass then
    # decides every pair, in row-major order, so ties bind as in the numpy path.
    if cull:
        res = _solve_pairs(
            r_a,
            L,
            w_a,
            dw,
            Maa,
            Ms,
            Mdd,
            pts,
            C,
            mh,
            T,
            Dm,
            amax,
            True,
            thr_c,
            thr_s,
            SCOUT_STRIDE,
            work,
            chain,
            b1,
            b2,
            roots,
        )
        thr_c, thr_s = res[0], res[1]
    res = _solve_pairs(
        r_a,
        L,
        w_a,
        dw,
        Maa,
        Ms,
        Mdd,
        pts,
        C,
        mh,
        T,
        Dm,
        amax,
        cull,
        thr_c,
        thr_s,
        1,
        work,
        chain,
        b1,
        b2,
        roots,
    )
    best_c, ck, cp, cs, best_s = res[2], res[3], res[4], res[5], res[6]
    n_fb += res[7]
    n_exact += res[8]
    return 0, min_d, best_c, ck, cp, cs, best_s, u_pfl, close_u, cl_k, cl_p, cl_s, n_fb, n_exact


# ----------------------------------------------------------------------------- per-cycle setup


@njit(**_OPT)
def segment_arrays(r_a, r_b, J_a, J_b, B_inv, qd, rigidity_tolerance):
    """terms.segment_terms without numpy overhead: (L, w_a, dw, M_aa, M_s, M_dd, bad), bad the
    first segment failing the rigidity check (J_b - J_a)^T L = 0 (terms.check_rigid), or -1."""
    S = r_a.shape[0]
    n = qd.shape[0]
    L = np.empty((S, 3))
    w_a = np.empty((S, 3))
    dw = np.empty((S, 3))
    Maa = np.empty((S, 3, 3))
    Mad = np.empty((S, 3, 3))
    Mdd = np.empty((S, 3, 3))
    Ms = np.empty((S, 3, 3))
    dJ = np.empty((3, n))
    JaB = np.empty((3, n))
    dJB = np.empty((3, n))
    bad = -1
    for k in range(S):
        for i in range(3):
            L[k, i] = r_b[k, i] - r_a[k, i]
            wa = 0.0
            wd = 0.0
            for j in range(n):
                dJ[i, j] = J_b[k, i, j] - J_a[k, i, j]
                wa += J_a[k, i, j] * qd[j]
                wd += dJ[i, j] * qd[j]
            w_a[k, i] = wa
            dw[k, i] = wd
        for i in range(3):
            for j in range(n):
                xa = 0.0
                xd = 0.0
                for m in range(n):
                    xa += J_a[k, i, m] * B_inv[m, j]
                    xd += dJ[i, m] * B_inv[m, j]
                JaB[i, j] = xa
                dJB[i, j] = xd
        for i in range(3):
            for j in range(3):
                aa = 0.0
                ad = 0.0
                dd = 0.0
                for m in range(n):
                    aa += JaB[i, m] * J_a[k, j, m]
                    ad += JaB[i, m] * dJ[j, m]
                    dd += dJB[i, m] * dJ[j, m]
                Maa[k, i, j] = aa
                Mad[k, i, j] = ad
                Mdd[k, i, j] = dd
        for i in range(3):
            for j in range(3):
                Ms[k, i, j] = Mad[k, i, j] + Mad[k, j, i]
        res2 = 0.0
        fro2 = 0.0
        for j in range(n):
            r = dJ[0, j] * L[k, 0] + dJ[1, j] * L[k, 1] + dJ[2, j] * L[k, 2]
            res2 += r * r
            for i in range(3):
                fro2 += dJ[i, j] * dJ[i, j]
        scale = math.sqrt(L[k, 0] ** 2 + L[k, 1] ** 2 + L[k, 2] ** 2) * (math.sqrt(fro2) + 1e-12)
        if bad < 0 and math.sqrt(res2) > rigidity_tolerance * scale + 1e-12:
            bad = k
    return L, w_a, dw, Maa, Mad, Ms, Mdd, bad


@njit(**_OPT)
def binding_speeds(r_a, L, w_a, dw, Maa, Ms, Mdd, k, px, py, pz, C, mh, T, s, pfl):
    """engine.binding_speeds: (v, allowed) [m/s] at the binding pair."""
    w0 = w_a[k, 0] + s * dw[k, 0]
    w1 = w_a[k, 1] + s * dw[k, 1]
    w2 = w_a[k, 2] + s * dw[k, 2]
    M = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            M[i, j] = Maa[k, i, j] + s * (Ms[k, i, j] + s * Mdd[k, i, j])
    if pfl:
        speed = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
        if speed == 0:
            return 0.0, np.nan
        u0, u1, u2 = w0 / speed, w1 / speed, w2 / speed
        return speed, C * math.sqrt(max(_form(M, u0, u1, u2) + mh, 0.0))
    e0 = px - (r_a[k, 0] + s * L[k, 0])
    e1 = py - (r_a[k, 1] + s * L[k, 1])
    e2 = pz - (r_a[k, 2] + s * L[k, 2])
    d = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    if d == 0:
        nl = math.sqrt(L[k, 0] ** 2 + L[k, 1] ** 2 + L[k, 2] ** 2)
        if nl > 0:
            n0, n1, n2 = L[k, 0] / nl, L[k, 1] / nl, L[k, 2] / nl
        else:
            n0, n1, n2 = 0.0, 0.0, 0.0
        v = abs(n0 * w0 + n1 * w1 + n2 * w2)
        return v, C * math.sqrt(max(_form(M, n0, n1, n2) + mh, 0.0))
    n0, n1, n2 = e0 / d, e1 / d, e2 / d
    v = n0 * w0 + n1 * w1 + n2 * w2
    return v, d / T + C * math.sqrt(max(_form(M, n0, n1, n2) + mh, 0.0))


@njit(**_OPT)
def _form(M, x0, x1, x2):
    return (
        x0 * (M[0, 0] * x0 + M[0, 1] * x1 + M[0, 2] * x2)
        + x1 * (M[1, 0] * x0 + M[1, 1] * x1 + M[1, 2] * x2)
        + x2 * (M[2, 0] * x0 + M[2, 1] * x1 + M[2, 2] * x2)
    )


def warm_up() -> None:
    """Compile (or load from the cache) every entry point on a tiny cycle, so that a numba
    problem (no usable cache directory, broken LLVM) shows here, before any real cycle."""
    S, n, P = 1, 2, 2
    r_a = np.zeros((S, 3))
    r_b = np.array([[0.1, 0.0, 0.0]])
    J = np.zeros((S, 3, n))
    J[0, 1, 0] = 1.0
    L, w_a, dw, Maa, Mad, Ms, Mdd, bad = segment_arrays(r_a, r_b, J, J.copy(), np.eye(n), np.ones(n), 1e-6)
    pts = np.array([[0.05, 0.5, 0.0], [0.2, 0.3, 0.1]])
    C = np.ones(P)
    mh = np.zeros(P)
    for cull in (True, False):
        cycle(
            r_a,
            L,
            w_a,
            dw,
            Maa,
            Ms,
            Mdd,
            pts,
            C,
            mh,
            0.25,
            0.05,
            cull,
            np.zeros(0),
            np.zeros(0, dtype=np.int64),
        )
    cycle(
        r_a, L, w_a, dw, Maa, Ms, Mdd, pts, C, mh, 0.25, 0.05, True, np.zeros(1), np.zeros(P, dtype=np.int64)
    )
    binding_speeds(r_a, L, w_a, dw, Maa, Ms, Mdd, 0, 0.05, 0.5, 0.0, 1.0, 0.0, 0.25, 0.5, False)
