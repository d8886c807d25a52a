"""Batched real-root candidates of small polynomials (companion-matrix eigenvalues).

Used to locate stationary points exactly. Any candidate that is not a true root only adds an
evaluation point, which can never overestimate a maximum; so complex roots are kept by their
real parts, and the caller always evaluates the ratio itself at every candidate.
"""

from __future__ import annotations

import numpy as np

#: Leading coefficients below this fraction of the largest one are treated as zero.
TRIM_RELATIVE = 1e-13


def poly_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Product of batched polynomials, coefficients ascending: (K, m+1) x (K, n+1) -> (K, m+n+1)."""
    k, m1 = a.shape
    n1 = b.shape[1]
    out = np.zeros((k, m1 + n1 - 1), dtype=np.result_type(a, b))
    for i in range(m1):  # loops over the degree only, never over points
        out[:, i : i + n1] += a[:, i : i + 1] * b
    return out


def poly_add(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Sum of batched polynomials of possibly different degree (ascending coefficients)."""
    if a.shape[1] < b.shape[1]:
        a, b = b, a
    out = a.copy()
    out[:, : b.shape[1]] += b
    return out


def poly_eval(c: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Horner evaluation of batched polynomials c (K, m+1) at x (K, j) -> (K, j)."""
    out = np.broadcast_to(c[:, -1:], x.shape).astype(float).copy()
    for i in range(c.shape[1] - 2, -1, -1):
        out = out * x + c[:, i : i + 1]
    return out


def poly_derivative(c: np.ndarray) -> np.ndarray:
    """Derivative of batched polynomials (ascending coefficients)."""
    if c.shape[1] == 1:
        return np.zeros_like(c)
    return c[:, 1:] * np.arange(1, c.shape[1], dtype=float)


def root_candidates(c: np.ndarray) -> np.ndarray:
    """Real parts of all roots of each polynomial c[k] (ascending), NaN-padded: (K, m).

    Polynomials are first trimmed of negligible leading coefficients (roots they would add lie
    far outside a unit-scaled domain). An identically-zero polynomial yields no candidate.
    """
    k, m1 = c.shape
    m = m1 - 1
    out = np.full((k, max(m, 1)), np.nan)
    if k == 0 or m == 0:
        return out
    scale = np.max(np.abs(c), axis=1)
    significant = np.abs(c) > (TRIM_RELATIVE * scale)[:, None]
    significant &= scale[:, None] > 0
    # effective degree: highest significant index
    idx = np.arange(m1)
    degree = np.where(significant.any(axis=1), np.max(np.where(significant, idx, -1), axis=1), 0)
    for deg in range(1, m + 1):
        rows = np.nonzero(degree == deg)[0]
        if rows.size == 0:
            continue
        lead = c[rows, deg]
        monic = c[rows, :deg] / lead[:, None]
        comp = np.zeros((rows.size, deg, deg))
        comp[:, 0, :] = -monic[:, ::-1]
        if deg > 1:
            comp[:, np.arange(1, deg), np.arange(0, deg - 1)] = 1.0
        finite = np.all(np.isfinite(comp), axis=(1, 2))
        roots = np.full((rows.size, deg), np.nan)
        if finite.any():
            roots[finite] = np.linalg.eigvals(comp[finite]).real
        out[rows, :deg] = roots
    return out


def newton_polish(c: np.ndarray, x: np.ndarray, iterations: int = 3) -> np.ndarray:
    """A few guarded Newton steps on c at x (K, j); entries that do not improve are kept."""
    dc = poly_derivative(c)
    best = x.copy()
    best_val = np.abs(poly_eval(c, np.nan_to_num(best)))
    cur = x.copy()
    with np.errstate(all="ignore"):
        for _ in range(iterations):
            f = poly_eval(c, np.nan_to_num(cur))
            df = poly_eval(dc, np.nan_to_num(cur))
            step = np.where(df != 0, f / df, 0.0)
            cur = cur - step
            val = np.abs(poly_eval(c, np.nan_to_num(cur)))
            better = np.isfinite(cur) & (val < best_val)
            best = np.where(better, cur, best)
            best_val = np.where(better, val, best_val)
    return best
