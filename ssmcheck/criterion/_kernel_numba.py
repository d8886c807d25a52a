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
  A pair that passes is then bounded piece by piece along s (_kernel_pieces.refined_bound)
  before its exact maximum: a quarter of the exact maxima remain on a control-rate log.
- with the points in cells (cells.py), the engine calls _kernel_cells.cycle_cells instead: the
  same results, with one bound per (segment, cell) before the pairs of the cell.
- a point exactly on a segment (d = 0) is rare: the kernel reports it and the engine uses the
  numpy path for that cycle.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ._kernel_cells import cycle_cells
from ._kernel_grid import cloud_cells, grid_cells
from ._kernel_mass_floor import cell_regions
from ._kernel_nearest import nearest_candidates
from ._kernel_pair import _OPT, ratio_lower
from ._kernel_segments import binding_speeds, segment_arrays
from ._kernel_solve import CULL_SLACK, _geometry, _solve_pairs
from ._kernel_table import _distinct, _finite_inputs, _pfl_ratio, _pfl_table
from .cells import sorted_cells

__all__ = [
    "cycle",
    "cycle_cells",
    "cloud_cells",
    "cell_regions",
    "grid_cells",
    "segment_arrays",
    "binding_speeds",
    "nearest_candidates",
    "warm_up",
]

SCOUT_STRIDE = 16
#: The distinct m_H^-1 of a cloud in first-seen order (HumanPoints.mh_groups, once per cloud).
distinct_values = _distinct
_BUF = 24


# ----------------------------------------------------------------------------- the cycle


@njit(**_OPT)
def _thresholds(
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
    pk: NDArray[np.int64],
    pp: NDArray[np.int64],
    work: NDArray[np.float64],
    chain: NDArray[np.float64],
    b1: NDArray[np.float64],
    b2: NDArray[np.float64],
    roots: NDArray[np.float64],
) -> tuple[float, float]:
    """Cull thresholds (1 - CULL_SLACK) x the picks' ratios at the candidates every exact
    maximum evaluates (_kernel_pair.ratio_lower; combined, SSM-alone): true lower bounds of the
    cycle's maxima, for a few evaluations instead of an exact maximum per pick; -inf where no
    pick is positive."""
    lower_c = -np.inf
    lower_s = -np.inf
    for i in range(pk.shape[0]):
        k, p = pk[i], pp[i]
        if k < 0:
            continue
        ex = pts[p, 0] - r_a[k, 0]
        ey = pts[p, 1] - r_a[k, 1]
        ez = pts[p, 2] - r_a[k, 2]
        lower_c = max(lower_c, ratio_lower(k, L, w_a, dw, Maa, Ms, Mdd, ex, ey, ez, C[p], mh[p], T))
        lower_s = max(lower_s, ratio_lower(k, L, w_a, dw, Maa, Ms, Mdd, ex, ey, ez, 0.0, 0.0, T))
    thr_c = lower_c * (1.0 - CULL_SLACK) if lower_c > 0 else -np.inf
    thr_s = lower_s * (1.0 - CULL_SLACK) if lower_s > 0 else -np.inf
    return thr_c, thr_s


@njit(**_OPT)
def cycle(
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
    cull: bool,
    mh_vals: NDArray[np.float64],
    mh_idx: NDArray[np.int64],
) -> tuple[int, float, float, int, int, float, float, float, float, int, int, float, int, int]:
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
    cells = sorted_cells(pts)
    assert cells is not None
    grid_cells(pts, 0.06, 4096, 1e-9, 1e-12)
    cloud_cells(pts, C, mh, 0.06, 4096, 1e-9, 1e-12)
    cycle_cells(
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
        np.zeros(0),
        np.zeros(0, dtype=np.int64),
        *cells,
        True,
        np.zeros((0, 2)),
        np.zeros(0),
        0,
        0,
    )
    binding_speeds(r_a, L, w_a, dw, Maa, Ms, Mdd, 0, 0.05, 0.5, 0.0, 1.0, 0.0, 0.25, 0.5, False)
    nearest_candidates(pts, 0.0, 0.0, 0.0)
