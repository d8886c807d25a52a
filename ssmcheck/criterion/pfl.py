"""Pure PFL on the full point speed, per segment: exact max over s of |w| / (C sqrt(m_R^-1(u) + m_H^-1)).

With w(s) = w_a + s dw, W = |w|^2 (quadratic) and Z = w^T M(s) w (quartic), the ratio is
    U(s) / C,   U(s) = W / sqrt(Z + m_H^-1 W)
(u = w/|w|, so m_R^-1(u) = Z / W). U does not depend on the human point, only on the segment
and on m_H^-1, so it is computed once per segment and distinct m_H^-1 of the cycle. Its
interior stationary points solve 2 W' Z - W Z' + m_H^-1 W W' = 0 (degree 5). A point that does
not move (W = 0) imposes nothing.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .polyroots import newton_polish, poly_add, poly_derivative, poly_mul, root_candidates
from .ratio import CHECK_GRID, CHECK_TOLERANCE, FALLBACK_GRID, FALLBACK_INFLATION
from .terms import SegmentTerms, quad_form_M


def pfl_at(seg: SegmentTerms, si: np.ndarray, mh: np.ndarray, s: np.ndarray) -> np.ndarray:
    """U(s) = |w|^2 / sqrt(w^T M w + m_H^-1 |w|^2) for K (segment, m_H^-1) rows at s (K, J) [m/s sqrt(kg)]."""
    w = seg.w_a[si][:, None, :] + s[..., None] * seg.dw[si][:, None, :]
    W = np.sum(w * w, axis=-1)
    Z = np.maximum(quad_form_M(seg, si, w, s), 0.0) + mh[:, None] * W
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(W > 0, np.where(Z > 0, W / np.sqrt(np.where(Z > 0, Z, 1.0)), np.inf), 0.0)


def pfl_polynomial(seg: SegmentTerms, si: np.ndarray, mh: np.ndarray) -> np.ndarray:
    """2 W' Z - W Z' + m_H^-1 W W' in s (degree 5), ascending coefficients, for K rows."""
    wa, dw = seg.w_a[si], seg.dw[si]
    W = np.stack([np.sum(wa * wa, 1), 2 * np.sum(wa * dw, 1), np.sum(dw * dw, 1)], axis=1)
    Maa, Ms, Mdd = seg.M_aa[si], seg.M_s[si], seg.M_dd[si]

    def form(x: NDArray[np.float64], M: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.einsum("ki,kij,kj->k", x, M, y)

    # Z(s) = (wa + s dw)^T (Maa + s Ms + s^2 Mdd) (wa + s dw)
    Z = np.stack(
        [
            form(wa, Maa, wa),
            2 * form(wa, Maa, dw) + form(wa, Ms, wa),
            form(dw, Maa, dw) + 2 * form(wa, Ms, dw) + form(wa, Mdd, wa),
            form(dw, Ms, dw) + 2 * form(wa, Mdd, dw),
            form(dw, Mdd, dw),
        ],
        axis=1,
    )
    dW, dZ = poly_derivative(W), poly_derivative(Z)
    out = poly_add(2.0 * poly_mul(dW, Z), -poly_mul(W, dZ))
    return poly_add(out, mh[:, None] * poly_mul(W, dW))


def maximize_pfl(seg: SegmentTerms, si: np.ndarray, mh: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Exact max over s in [0, 1] of U for K (segment, m_H^-1) rows: (U_max, s_star, n_fallback)."""
    k = si.shape[0]
    if k == 0:
        return np.zeros(0), np.zeros(0), 0
    F = pfl_polynomial(seg, si, mh)
    roots = root_candidates(F)
    roots = np.concatenate([roots, newton_polish(F, roots)], axis=1)
    roots = np.where(np.isfinite(roots), np.clip(roots, 0.0, 1.0), 0.0)
    cand = np.concatenate([np.zeros((k, 1)), np.ones((k, 1)), roots], axis=1)
    val = pfl_at(seg, si, mh, cand)
    best = np.argmax(val, axis=1)
    u = val[np.arange(k), best]
    s_star = cand[np.arange(k), best]
    grid = np.broadcast_to(CHECK_GRID, (k, CHECK_GRID.size))
    gmax = pfl_at(seg, si, mh, grid).max(axis=1)
    beaten = (gmax > u + CHECK_TOLERANCE * np.abs(u)) & np.isfinite(u)
    rows = np.nonzero(beaten)[0]
    if rows.size:
        dense = np.broadcast_to(FALLBACK_GRID, (rows.size, FALLBACK_GRID.size))
        dv = pfl_at(seg, si[rows], mh[rows], dense)
        j = np.argmax(dv, axis=1)
        fine = np.clip(FALLBACK_GRID[j][:, None] + np.linspace(-1, 1, 257)[None, :] * FALLBACK_GRID[1], 0, 1)
        fv = pfl_at(seg, si[rows], mh[rows], fine)
        jj = np.argmax(fv, axis=1)
        u = u.copy()
        s_star = s_star.copy()
        u[rows] = np.maximum(u[rows], fv[np.arange(rows.size), jj] * (1 + FALLBACK_INFLATION))
        s_star[rows] = fine[np.arange(rows.size), jj]
    return u, s_star, int(rows.size)
