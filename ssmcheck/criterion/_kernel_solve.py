"""Compiled culling geometry and the exact solve of every (segment, point) pair of a cycle (numba),
used by _kernel_numba.cycle. Same mathematics as engine._pairs_max / _cull (docs/method.md §5).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ._kernel_pair import _OPT, _line_bound, _pair_max
from ._kernel_pfl import _pfl_floor_t, _segment_table
from ._kernel_pieces import refined_bound

#: Culling keeps every pair whose upper bound is within this fraction of the lower bound.
CULL_SLACK = 1e-6


@njit(**_OPT)
def _geometry(
    r_a: NDArray[np.float64],
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    pts: NDArray[np.float64],
    Dm: NDArray[np.float64],
    amax: NDArray[np.float64],
    C: NDArray[np.float64],
    T: float,
    sqrt_m: NDArray[np.float64],
    est: NDArray[np.float64],
) -> None:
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
    r_a: NDArray[np.float64],
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    Maa: NDArray[np.float64],
    Ms: NDArray[np.float64],
    Mdd: NDArray[np.float64],
    pts: NDArray[np.float64],
    C: NDArray[np.float64],
    mh: NDArray[np.float64],
    T: float,
    Dm: NDArray[np.float64],
    amax: NDArray[np.float64],
    cull: bool,
    thr_c: float,
    thr_s: float,
    stride: int,
    work: NDArray[np.float64],
    chain: NDArray[np.float64],
    b1: NDArray[np.float64],
    b2: NDArray[np.float64],
    roots: NDArray[np.float64],
) -> tuple[float, float, float, int, int, float, float, int, int]:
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
                    if refined_bound(k, L, w_a, dw, tab, ex, ey, ez, C[p], mh[p], T, thr_c) < thr_c:
                        continue  # the piecewise bound, tighter, before the exact maximum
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
