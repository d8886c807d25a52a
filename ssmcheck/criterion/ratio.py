"""Exact maximum over s in [0, 1] of the combined (or SSM-alone) ratio for a set of pairs.

ratio(s) = alpha(s) / (D(s)/T_s + C sqrt(Q(s))), alpha linear, D and Q quadratic in s.
Its interior stationary points solve alpha' den = alpha den'; multiplying by 2 sqrt(Q):

    sqrt(Q) * P1 = P2,   P1 = 2 (alpha' D - alpha D') / T_s,   P2 = C (alpha Q' - 2 alpha' Q)

and squaring gives the degree-6 polynomial F = Q P1^2 - P2^2 (for C = 0, F = P1, quadratic).
Every stationary point is a root of F (squaring only adds roots), so the maximum is the
largest ratio over the roots of F in [0, 1] and the two ends; we evaluate the ratio directly
(not through the polynomial) at every candidate. To keep the coefficients well conditioned,
the polynomials are expanded about the point s_c of the segment's line closest to the human
point (where D is computed without cancellation), in tau = (s - s_c) / h, h = max(s_c, 1 - s_c).

A coarse grid then cross-checks the result; a pair where the grid beats the candidates
falls back to a bracketing search (dense grid + golden section), counted in n_fallback.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .polyroots import newton_polish, poly_add, poly_mul, root_candidates
from .terms import SegmentTerms, ratio_at

CHECK_GRID = np.linspace(0.0, 1.0, 17)
CHECK_TOLERANCE = 1e-10
FALLBACK_GRID = np.linspace(0.0, 1.0, 513)
FALLBACK_INFLATION = 1e-9


def expansion(
    seg: SegmentTerms, si: NDArray[np.int64], e0: NDArray[np.float64], mh: NDArray[np.float64]
) -> tuple[
    NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]
]:
    """Coefficients of alpha, D, Q in tau about the closest line point; returns (s_c, h, a, d, q)."""
    L = seg.L[si]
    LL = np.sum(L * L, axis=1)
    safe = np.where(LL > 0, LL, 1.0)
    s_c = np.where(LL > 0, np.sum(e0 * L, axis=1) / safe, 0.0)
    h = np.maximum(np.abs(s_c), np.abs(1.0 - s_c))
    e_c = e0 - s_c[:, None] * L
    w_c = seg.w_a[si] + s_c[:, None] * seg.dw[si]
    Ms = seg.M_s[si]
    Mdd = seg.M_dd[si]
    M_c = seg.M_aa[si] + s_c[:, None, None] * (Ms + s_c[:, None, None] * Mdd)
    M_p = Ms + 2.0 * s_c[:, None, None] * Mdd
    Mc_e = np.einsum("kij,kj->ki", M_c, e_c)
    Mp_e = np.einsum("kij,kj->ki", M_p, e_c)
    Mdd_e = np.einsum("kij,kj->ki", Mdd, e_c)
    Mc_L = np.einsum("kij,kj->ki", M_c, L)
    alpha_c = np.sum(e_c * w_c, axis=1)
    a1 = np.sum(e_c * seg.dw[si], axis=1) - np.sum(L * w_c, axis=1)
    D_c = np.sum(e_c * e_c, axis=1)
    d1 = -2.0 * np.sum(e_c * L, axis=1)
    q0 = np.sum(e_c * Mc_e, axis=1) + mh * D_c
    q1 = np.sum(e_c * Mp_e, axis=1) - 2.0 * np.sum(L * Mc_e, axis=1) + mh * d1
    q2 = np.sum(e_c * Mdd_e, axis=1) - 2.0 * np.sum(L * Mp_e, axis=1) + np.sum(L * Mc_L, axis=1) + mh * LL
    a = np.stack([alpha_c, a1 * h], axis=1)
    d = np.stack([D_c, d1 * h, LL * h * h], axis=1)
    q = np.stack([q0, q1 * h, q2 * h * h], axis=1)
    return s_c, h, a, d, q


def stationary_polynomial(a: np.ndarray, d: np.ndarray, q: np.ndarray, C: np.ndarray, T: float) -> np.ndarray:
    """F(tau) = Q P1^2 - P2^2 (degree 6), or P1 where C = 0 (padded), ascending coefficients."""
    da = a[:, 1:2] * np.ones((1, 1))  # alpha' (constant)
    dd = np.stack([d[:, 1], 2.0 * d[:, 2]], axis=1)
    dq = np.stack([q[:, 1], 2.0 * q[:, 2]], axis=1)
    P1 = (2.0 / T) * poly_add(da * d, -poly_mul(a, dd))
    P2 = C[:, None] * poly_add(poly_mul(a, dq), -2.0 * da * q)
    F = poly_add(poly_mul(q, poly_mul(P1, P1)), -poly_mul(P2, P2))
    ssm = C == 0
    if np.any(ssm):
        F[ssm] = 0.0
        F[ssm, : P1.shape[1]] = P1[ssm]
    return F


def maximize_pairs(
    seg: SegmentTerms, si: np.ndarray, e0: np.ndarray, C: np.ndarray, mh: np.ndarray, T: float
) -> tuple[np.ndarray, np.ndarray, int]:
    """Exact max over s in [0, 1] of the ratio for K pairs: (u (K,), s_star (K,), n_fallback)."""
    k = si.shape[0]
    if k == 0:
        return np.zeros(0), np.zeros(0), 0
    s_c, h, a, d, q = expansion(seg, si, e0, mh)
    F = stationary_polynomial(a, d, q, C, T)
    tau = root_candidates(F)
    tau = np.concatenate([tau, newton_polish(F, tau)], axis=1)
    s_roots = np.clip(s_c[:, None] + h[:, None] * tau, 0.0, 1.0)
    s_roots = np.where(np.isfinite(s_roots), s_roots, 0.0)
    fixed = np.stack([np.zeros(k), np.ones(k), np.clip(s_c, 0.0, 1.0)], axis=1)
    cand = np.concatenate([fixed, s_roots], axis=1)
    ratio, *_ = ratio_at(seg, si, e0, C, mh, cand, T)
    ratio = np.where(np.isnan(ratio), -np.inf, ratio)
    best = np.argmax(ratio, axis=1)
    u = ratio[np.arange(k), best]
    s_star = cand[np.arange(k), best]
    u, s_star, n_fb = cross_check(seg, si, e0, C, mh, T, u, s_star)
    return u, s_star, n_fb


def cross_check(
    seg: SegmentTerms,
    si: NDArray[np.int64],
    e0: NDArray[np.float64],
    C: NDArray[np.float64],
    mh: NDArray[np.float64],
    T: float,
    u: NDArray[np.float64],
    s_star: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    """Grid cross-check of the exact maxima; pairs the grid beats go to the bracketing fallback."""
    k = si.shape[0]
    grid = np.broadcast_to(CHECK_GRID, (k, CHECK_GRID.size))
    g, *_ = ratio_at(seg, si, e0, C, mh, grid, T)
    g = np.where(np.isnan(g), -np.inf, g)
    gmax = g.max(axis=1)
    finite_u = np.isfinite(u)
    beaten = gmax > np.where(finite_u, u + CHECK_TOLERANCE * np.abs(u), u)
    beaten &= ~(np.isinf(u) & (u > 0))
    rows = np.nonzero(beaten)[0]
    if rows.size:
        fu, fs = bracket_maximum(seg, si[rows], e0[rows], C[rows], mh[rows], T)
        better = fu > u[rows]
        u = u.copy()
        s_star = s_star.copy()
        u[rows] = np.where(better, fu, u[rows])
        s_star[rows] = np.where(better, fs, s_star[rows])
    return u, s_star, int(rows.size)


def bracket_maximum(
    seg: SegmentTerms,
    si: NDArray[np.int64],
    e0: NDArray[np.float64],
    C: NDArray[np.float64],
    mh: NDArray[np.float64],
    T: float,
    iterations: int = 80,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Dense grid + golden-section refinement; the result is inflated to the safe side."""
    k = si.shape[0]
    grid = np.broadcast_to(FALLBACK_GRID, (k, FALLBACK_GRID.size))
    g, *_ = ratio_at(seg, si, e0, C, mh, grid, T)
    g = np.where(np.isnan(g), -np.inf, g)
    i = np.argmax(g, axis=1)
    step = FALLBACK_GRID[1]
    lo = np.clip(FALLBACK_GRID[i] - step, 0.0, 1.0)
    hi = np.clip(FALLBACK_GRID[i] + step, 0.0, 1.0)
    phi = (np.sqrt(5.0) - 1.0) / 2.0
    best_u = g[np.arange(k), i]
    best_s = FALLBACK_GRID[i].copy()
    for _ in range(iterations):
        x1 = hi - phi * (hi - lo)
        x2 = lo + phi * (hi - lo)
        r, *_ = ratio_at(seg, si, e0, C, mh, np.stack([x1, x2], axis=1), T)
        r = np.where(np.isnan(r), -np.inf, r)
        left = r[:, 0] >= r[:, 1]
        hi = np.where(left, x2, hi)
        lo = np.where(left, lo, x1)
        cand_u = np.where(left, r[:, 0], r[:, 1])
        cand_s = np.where(left, x1, x2)
        better = cand_u > best_u
        best_u = np.where(better, cand_u, best_u)
        best_s = np.where(better, cand_s, best_s)
    inflated = np.where(best_u > 0, best_u * (1.0 + FALLBACK_INFLATION), best_u * (1.0 - FALLBACK_INFLATION))
    return inflated, best_s
