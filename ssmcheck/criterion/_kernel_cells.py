"""Compiled (numba) kernel of one cycle with the points grouped in cells (criterion/cells.py):
the same results as _kernel_numba.cycle with culling, with a bound per (segment, cell) first.

For a cell of centre c and radius rho, every point p of it has, for segment k,
- a squared distance D(p) >= Dlow = (d(c) - rho)^2 (the distance to a segment is 1-Lipschitz),
  and D(p) <= Dup = (d(c) + rho)^2;
- an approach a_max(p) = max(alpha(0), alpha(1)) <= A = max(alpha_c(0) + rho |w_a|,
  alpha_c(1) + rho |w_b|) (alpha is linear in s for a rigid segment, |(p - c) . w| <= rho |w|);
each inflated by margins far above rounding. So
- the minimum distance is among the cells with Dlow <= min over cells of Dup, and close range
  (D <= d_min^2) among the cells with Dlow <= d_min^2: only their points are measured;
- a pair passes the engine's first cull test (T a_max >= thr D) only if its cell passes
  T A >= thr Dlow, with the same threshold (rounding is monotone): only the points of those
  cells are tested and maximised, exactly as _kernel_solve._solve_pairs does for every point.
The cells most likely to bind (largest T A / Dlow) are solved first, so the thresholds start
high. Every pair that can bind is still maximised exactly; ties are broken as the row-major
pass of cycle does (the smallest segment, then the smallest point index, among equal maxima;
for close range the smallest distance first), so the result is the same bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ._kernel_cell_bounds import _cell_bounds, _pair_geometry, _segment_constants
from ._kernel_mass_floor import cell_regions, combined_cell_low, combined_pair_low, segment_mass_floors
from ._kernel_pair import _OPT, _line_bound, _pair_max, ratio_lower
from ._kernel_pfl import _pfl_floor_t, _segment_table
from ._kernel_pieces import refined_bound
from ._kernel_solve import CULL_SLACK
from ._kernel_table import _distinct, _finite_segments, _pfl_ratio, _pfl_table_grouped

#: Cells solved first, by their bound T A / Dlow, to raise the thresholds early; fewer after a
#: hinted pair (the previous cycle's binding pair, 5 ms earlier, is usually near the maximum:
#: 0.40 -> 0.37 ms per call on the 20 s control-rate log with hints 50 ms old).
SEED_CELLS = 8
HINTED_SEED_CELLS = 1
_BUF = 24


@njit(**_OPT)
def _earlier(k: int, p: int, ck: int, cp: int) -> bool:
    """True when pair (k, p) comes before (ck, cp) in row-major order (or none is held)."""
    return ck < 0 or k < ck or (k == ck and p < cp)


@njit(**_OPT)
def _solve_cell(
    k: int,
    g: int,
    r_a: NDArray[np.float64],
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    sc: NDArray[np.float64],
    Maa: NDArray[np.float64],
    Ms: NDArray[np.float64],
    Mdd: NDArray[np.float64],
    pts: NDArray[np.float64],
    C: NDArray[np.float64],
    mh: NDArray[np.float64],
    T: float,
    order: NDArray[np.int64],
    starts: NDArray[np.int64],
    tab: NDArray[np.float64],
    lam: NDArray[np.float64],
    best: NDArray[np.float64],
    held: NDArray[np.int64],
    work: NDArray[np.float64],
    chain: NDArray[np.float64],
    b1: NDArray[np.float64],
    b2: NDArray[np.float64],
    roots: NDArray[np.float64],
) -> None:
    """_solve_pairs' maxima for every point of cell g and segment k. best holds (thr_c,
    thr_s, best_c, s, best_s, n_fallback, n_exact), held the binding (segment, point).

    The tests run in another order than _solve_pairs' (the SSM line bound only for pairs that
    can pass the SSM test; the combined ratio first bounded by a_max / (D_min / T + c), c the
    pair's PFL floor), each an upper bound of the ratio compared with the same threshold, so
    every pair that can reach a maximum or tie with it is still maximised exactly."""
    for j in range(starts[g], starts[g + 1]):
        p = order[j]
        D, a = _pair_geometry(k, r_a, L, w_a, sc, pts, p)
        if not a > 0:
            continue
        ta = T * a
        ok_s = ta >= best[1] * D
        ok_c = ta >= best[0] * D
        if not (ok_s or ok_c):
            continue
        ex = pts[p, 0] - r_a[k, 0]
        ey = pts[p, 1] - r_a[k, 1]
        ez = pts[p, 2] - r_a[k, 2]
        if ok_s:  # the SSM line bound, which also bounds the combined ratio (c = 0)
            g0 = _line_bound(k, L, w_a, dw, ex, ey, ez, 0.0, T)
            ok_c = ok_c and g0 >= best[0]
            if g0 >= best[1]:
                u, s, fb = _pair_max(
                    k, L, w_a, dw, Maa, Ms, Mdd, ex, ey, ez, 0.0, 0.0, T, work, chain, b1, b2, roots
                )
                best[5] += fb
                best[6] += 1
                if u > best[4]:
                    best[4] = u
                    best[1] = max(best[1], u * (1.0 - CULL_SLACK))
        if ok_c and ta >= best[0] * D:
            if ta < best[0] * combined_pair_low(D, lam[k], C[p], mh[p], T):
                continue  # the segment's mass floor, cheaper than the pair's own PFL floor
            c = _pfl_floor_t(tab, k, L, ex, ey, ez, C[p], mh[p])
            # ratio(s) <= a_max / (D_min / T + c) for every s: cheaper than the line bound,
            # and it culls about 60 % of the pairs that reach it (the 20 s control-rate log)
            if ta < best[0] * (D + T * c):
                continue
            if _line_bound(k, L, w_a, dw, ex, ey, ez, c, T) < best[0]:
                continue
            if refined_bound(k, L, w_a, dw, tab, ex, ey, ez, C[p], mh[p], T, best[0]) < best[0]:
                continue
            u, s, fb = _pair_max(
                k, L, w_a, dw, Maa, Ms, Mdd, ex, ey, ez, C[p], mh[p], T, work, chain, b1, b2, roots
            )
            best[5] += fb
            best[6] += 1
            if u > best[2] or (u == best[2] and u > 0 and _earlier(k, p, held[0], held[1])):
                best[2], best[3], held[0], held[1] = u, s, k, p
                best[0] = max(best[0], u * (1.0 - CULL_SLACK))


@njit(**_OPT)
def _cell_passes(ta: float, low: float, low_c: float, best: NDArray[np.float64]) -> bool:
    """True when a pair of the cell may reach a threshold: T a_max >= thr_s D for SSM alone, or
    T a_max >= thr_c (D + T c) combined (ta = T A; low = Dlow, low_c its combined floor,
    _kernel_mass_floor.combined_cell_low: 0 means no bound, and -inf * 0 would be NaN)."""
    return not low > 0 or ta >= best[1] * low or ta >= best[0] * low_c


@njit(**_OPT)
def _seeds(T: float, A: NDArray[np.float64], Dlow: NDArray[np.float64], n: int) -> NDArray[np.int64]:
    """The flat indices (k G + g) of up to n cells with the largest T A / Dlow (A > 0)."""
    S, G = A.shape
    picks = np.full(n, -1, dtype=np.int64)
    keys = np.full(n, -np.inf)
    for k in range(S):
        for g in range(G):
            a = A[k, g]
            if not a > 0:
                continue
            key = T * a / Dlow[k, g] if Dlow[k, g] > 0 else np.inf
            i = n - 1
            if not key > keys[i]:
                continue
            while i > 0 and key > keys[i - 1]:
                keys[i], picks[i] = keys[i - 1], picks[i - 1]
                i -= 1
            keys[i], picks[i] = key, k * G + g
    return picks


@njit(**_OPT)
def _raise_thresholds(
    cells: NDArray[np.int64],
    r_a: NDArray[np.float64],
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    sc: NDArray[np.float64],
    Maa: NDArray[np.float64],
    Ms: NDArray[np.float64],
    Mdd: NDArray[np.float64],
    pts: NDArray[np.float64],
    C: NDArray[np.float64],
    mh: NDArray[np.float64],
    T: float,
    order: NDArray[np.int64],
    starts: NDArray[np.int64],
    best: NDArray[np.float64],
) -> None:
    """Raise the thresholds (best[0] combined, best[1] SSM alone) to (1 - CULL_SLACK) x the
    ratios of two likely pairs per given cell (the largest T a / D, the largest heuristic
    a / (D/T + C sqrt(D m))) at the candidates every exact maximum evaluates (ratio_lower):
    values of real pairs, so true lower bounds of the cycle's maxima, for a few evaluations
    per pair instead of an exact maximum."""
    G = starts.shape[0] - 1
    for i in cells:
        if i < 0:
            continue
        k, g = i // G, i % G
        sqrt_m = math.sqrt(max((Maa[k, 0, 0] + Maa[k, 1, 1] + Maa[k, 2, 2]) / 3.0, 0.0))
        p_ub, p_est = -1, -1
        key_ub, key_est = -np.inf, -np.inf
        for j in range(starts[g], starts[g + 1]):
            p = order[j]
            D, a = _pair_geometry(k, r_a, L, w_a, sc, pts, p)
            if not a > 0:
                continue
            ub = T * a / D if D > 0 else np.inf
            if ub > key_ub:
                key_ub, p_ub = ub, p
            est = a / (D / T + C[p] * math.sqrt(D) * sqrt_m)  # a heuristic only
            if est > key_est:
                key_est, p_est = est, p
        for p in (p_ub, p_est):
            if p >= 0:
                _raise_by_pair(k, p, r_a, L, w_a, dw, Maa, Ms, Mdd, pts, C, mh, T, best)


@njit(**_OPT)
def _raise_by_pair(
    k: int,
    p: int,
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
    best: NDArray[np.float64],
) -> None:
    """Raise both thresholds to (1 - CULL_SLACK) x pair (k, p)'s ratios (ratio_lower)."""
    ex = pts[p, 0] - r_a[k, 0]
    ey = pts[p, 1] - r_a[k, 1]
    ez = pts[p, 2] - r_a[k, 2]
    u = ratio_lower(k, L, w_a, dw, Maa, Ms, Mdd, ex, ey, ez, C[p], mh[p], T)
    if u > 0:
        best[0] = max(best[0], u * (1.0 - CULL_SLACK))
    u = ratio_lower(k, L, w_a, dw, Maa, Ms, Mdd, ex, ey, ez, 0.0, 0.0, T)
    if u > 0:
        best[1] = max(best[1], u * (1.0 - CULL_SLACK))


@njit(**_OPT)
def _distances(
    r_a: NDArray[np.float64],
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    sc: NDArray[np.float64],
    pts: NDArray[np.float64],
    C: NDArray[np.float64],
    order: NDArray[np.int64],
    starts: NDArray[np.int64],
    Dlow: NDArray[np.float64],
    Dup: NDArray[np.float64],
    U: NDArray[np.float64],
    Us: NDArray[np.float64],
    mh_idx: NDArray[np.int64],
    d_min: float,
) -> tuple[bool, float, float, int, int, float]:
    """(on_segment, min D, close-range PFL ratio, its segment, point, s) over the cells that
    can hold the minimum distance or a close-range pair (cycle's first pass, same ties)."""
    S, G = Dlow.shape
    min_up = np.inf
    for k in range(S):
        for g in range(G):
            min_up = min(min_up, Dup[k, g])
    dmin2 = d_min * d_min * (1.0 + 1e-12)
    reach = max(min_up, dmin2)
    min_D = np.inf
    close_u, close_d, cl_k, cl_p, cl_s = -np.inf, np.inf, -1, -1, np.nan
    for k in range(S):
        for g in range(G):
            if not Dlow[k, g] <= reach:
                continue
            for j in range(starts[g], starts[g + 1]):
                p = order[j]
                D, a = _pair_geometry(k, r_a, L, w_a, sc, pts, p)
                if D < min_D:
                    min_D = D
                if D <= dmin2:
                    if D == 0.0:
                        return True, min_D, close_u, cl_k, cl_p, cl_s
                    d = math.sqrt(D)
                    if d < d_min:
                        m = mh_idx[p]
                        pr = _pfl_ratio(U[k, m], C[p])
                        if (
                            pr > close_u
                            or (pr == close_u and d < close_d)
                            or (pr == close_u and d == close_d and _earlier(k, p, cl_k, cl_p))
                        ):
                            close_u, close_d, cl_k, cl_p, cl_s = pr, d, k, p, Us[k, m]
    return False, min_D, close_u, cl_k, cl_p, cl_s


@njit(**_OPT)
def cycle_cells(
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
    d_min: float,
    mh_vals: NDArray[np.float64],
    mh_idx: NDArray[np.int64],
    order: NDArray[np.int64],
    starts: NDArray[np.int64],
    centres: NDArray[np.float64],
    radii: NDArray[np.float64],
    regions_finite: bool,
    minima: NDArray[np.float64],
    group_c_min: NDArray[np.float64],
    hint_k: int,
    hint_p: int,
) -> tuple[int, float, float, int, int, float, float, float, float, int, int, float, int, int]:
    """_kernel_numba.cycle with culling (the same 14 results; n_fallback and n_exact count
    the pairs this kernel maximised), with the cells (order, starts, centres, radii) of
    cells.point_cells(pts), which exist only for finite points, and their regions
    (regions_finite, minima, group_c_min) of _kernel_mass_floor.cell_regions for the groups
    (mh_vals, mh_idx); empty mh_vals: the kernel groups m_H^-1 and finds the regions itself.
    (hint_k, hint_p): a pair likely to bind, e.g. the previous cycle's on the same cloud (-1:
    none); its ratios raise the thresholds before fewer seed cells do. Any pair's ratios are
    lower bounds of the maxima, so the hint changes the work, never a result."""
    P = pts.shape[0]
    nan = np.nan
    if mh_vals.shape[0] == 0:
        mh_idx = np.empty(P, dtype=np.int64)
        mh_vals, ok = _distinct(mh, mh_idx)
        if not ok:
            return 2, nan, nan, -1, -1, nan, nan, nan, nan, -1, -1, nan, 0, 0
        regions_finite, minima, group_c_min = cell_regions(C, mh, mh_idx, mh_vals.shape[0], order, starts)
    if not (regions_finite and _finite_segments(r_a, L, w_a, dw, Maa, Ms, Mdd)):
        return 1, nan, nan, -1, -1, nan, nan, nan, nan, -1, -1, nan, 0, 0
    work = np.zeros(8)
    chain = np.zeros((8, 8))
    b1 = np.zeros(_BUF)
    b2 = np.zeros(_BUF)
    roots = np.zeros(2 * _BUF)
    U, Us, u_pfl, n_fb = _pfl_table_grouped(
        w_a, dw, Maa, Ms, Mdd, group_c_min, mh_vals, work, chain, b1, b2, roots
    )
    S, G = L.shape[0], radii.shape[0]
    Dlow = np.empty((S, G))
    Dup = np.empty((S, G))
    A = np.empty((S, G))
    _cell_bounds(r_a, L, w_a, dw, centres, radii, Dlow, Dup, A)
    lam = segment_mass_floors(Maa, Ms, Mdd)
    low_c = combined_cell_low(Dlow, lam, minima, T)
    sc = _segment_constants(L, w_a, dw)
    on_segment, min_D, close_u, cl_k, cl_p, cl_s = _distances(
        r_a, L, w_a, dw, sc, pts, C, order, starts, Dlow, Dup, U, Us, mh_idx, d_min
    )
    if on_segment:
        return 1, nan, nan, -1, -1, nan, nan, nan, nan, -1, -1, nan, 0, 0
    min_d = math.sqrt(min_D)
    tab = _segment_table(L, Maa, Ms, Mdd)
    best = np.array([-np.inf, -np.inf, 0.0, nan, 0.0, 0.0, 0.0])
    held = np.array([-1, -1], dtype=np.int64)
    # thresholds from the likeliest pairs of the few cells with the largest bound; then every
    # cell that can still pass, solved in decreasing order of its bound and tested again with
    # the thresholds of its turn (they rise as pairs are solved)
    n_seeds = SEED_CELLS
    if 0 <= hint_k < S and 0 <= hint_p < P:
        _raise_by_pair(hint_k, hint_p, r_a, L, w_a, dw, Maa, Ms, Mdd, pts, C, mh, T, best)
        n_seeds = HINTED_SEED_CELLS
    seeds = _seeds(T, A, Dlow, n_seeds)
    _raise_thresholds(seeds, r_a, L, w_a, dw, sc, Maa, Ms, Mdd, pts, C, mh, T, order, starts, best)
    cand = np.empty(S * G, dtype=np.int64)
    key = np.empty(S * G)
    n = 0
    for k in range(S):
        for g in range(G):
            if A[k, g] > 0 and _cell_passes(T * A[k, g], Dlow[k, g], low_c[k, g], best):
                cand[n] = k * G + g
                key[n] = -(T * A[k, g] / Dlow[k, g]) if Dlow[k, g] > 0 else -np.inf
                n += 1
    cand = cand[:n][np.argsort(key[:n])]
    for i in cand:
        k, g = i // G, i % G
        if _cell_passes(T * A[k, g], Dlow[k, g], low_c[k, g], best):
            _solve_cell(
                k, g, r_a, L, w_a, dw, sc, Maa, Ms, Mdd, pts, C, mh, T, order, starts, tab, lam, best, held,
                work, chain, b1, b2, roots,
            )  # fmt: skip
    n_fb += int(best[5])
    return (
        0, min_d, best[2], held[0], held[1], best[3], best[4], u_pfl, close_u, cl_k, cl_p, cl_s, n_fb, int(best[6])
    )  # fmt: skip
