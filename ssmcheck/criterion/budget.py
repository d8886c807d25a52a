"""Exact maximum over s of the ratio under a distance budget (docs/method.md §11).

With the budget b = d - d_eff > 0 (per pair, piecewise constant in s: b_near where the raw
d(s) <= split, b_far beyond), the ratio v / allowed multiplied by d on both sides is

    ratio(s) = alpha / (max(D - b d, 0) / T + C sqrt(Q)),   d = sqrt(D)

(alpha, D, Q as in ratio.py; T the rule's SSM time). d(s) is convex in s, so every region
{d <= c} is one interval, found exactly from the quadratic D(s) = c^2. The candidates are:

- the ends, the closest point, the points where d = b (the SSM term's kink) and d = split
  (where v_h changes; evaluated with the near budget, the larger one);
- where D > b d: the stationary points alpha' N = alpha N', N = (D - b d)/T + C sqrt(Q).
  Multiplied by 2 d sqrt(Q): sqrt(Q) (G d + E) = P2 d with G = 2 (alpha' D - alpha D')/T,
  E = b (alpha D' - 2 alpha' D)/T, P2 = C (alpha Q' - 2 alpha' Q); squared twice,
  H = 4 Q^2 G^2 E^2 D - (P2^2 D - Q G^2 D - Q E^2)^2 (degree 16; b = 0 gives the F^2 D^2 of
  ratio.py). For C = 0 the condition is G d + E = 0, i.e. G^2 D - E^2 = 0 (degree 6);
- where D <= b d (d <= b): ratio = alpha / (C sqrt Q), stationary where P2 = 0 (degree 2);
  with C = 0 any approach there is allowed nothing: utilisation inf.

Every candidate only adds an evaluation point; the ratio is evaluated directly. A 65-point
grid per pair cross-checks the result; a pair the grid beats goes to the bracketing fallback
(dense grid + golden section, inflated to the safe side), counted in n_fallback.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .polyroots import poly_add, poly_mul, root_candidates
from .ratio import CHECK_TOLERANCE, FALLBACK_INFLATION, expansion
from .terms import SegmentTerms, ratio_at

Array = NDArray[np.float64]
BUDGET_GRID = np.linspace(0.0, 1.0, 65)
BUDGET_FALLBACK_GRID = np.linspace(0.0, 1.0, 1025)


class PairBudget:
    """The budget of K pairs: b_near, b_far (K,) [m], the split distance [m] (inf: none)."""

    __slots__ = ("near", "far", "split")

    def __init__(self, near: Array, far: Array, split: float) -> None:
        self.near, self.far, self.split = near, far, split

    def at(self, D: Array) -> Array:
        """b at squared raw distances D (K, J): near where d <= split."""
        return np.where(D <= self.split * self.split, self.near[:, None], self.far[:, None])


def budget_ratio(
    seg: SegmentTerms,
    si: NDArray[np.int64],
    e0: Array,
    C: Array,
    mh: Array,
    s: Array,
    T: float,
    b: Array | None,
    budget: PairBudget,
) -> tuple[Array, Array, Array]:
    """ratio at s (K, J) with budget b (K, J) (None: b from the raw distance). (ratio, alpha, D)."""
    _, alpha, D, Q = ratio_at(seg, si, e0, C, mh, s, 1.0)
    bb = budget.at(D) if b is None else b
    d = np.sqrt(D)
    ssm = np.maximum(d - bb, 0.0) * d / T  # max(D - b d, 0)/T without cancellation
    den = ssm + C[:, None] * np.sqrt(Q)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(den > 0, alpha / np.where(den > 0, den, 1.0), np.where(alpha > 0, np.inf, 0.0))
    return np.where(D > 0, ratio, np.nan), alpha, D


def maximize_budget_pairs(
    seg: SegmentTerms,
    si: NDArray[np.int64],
    e0: Array,
    C: Array,
    mh: Array,
    T: float,
    budget: PairBudget,
) -> tuple[Array, Array, int]:
    """Exact max over s in [0, 1] of the budgeted ratio for K pairs: (u, s_star, n_fallback)."""
    k = si.shape[0]
    if k == 0:
        return np.zeros(0), np.zeros(0), 0
    s_c, h, a, d, q = expansion(seg, si, e0, mh)
    cand = [np.stack([np.zeros(k), np.ones(k), np.clip(s_c, 0.0, 1.0)], axis=1)]
    near_cand: list[Array] = []
    for b in _distinct_budgets(budget):
        cand.append(_level_points(s_c, h, d, b))
        cand.append(_stationary(s_c, h, a, d, q, C, T, b))
    if np.isfinite(budget.split):
        near_cand.append(_level_points(s_c, h, d, np.full(k, budget.split)))
    s_all = np.concatenate(cand, axis=1)
    ratio, _, _ = budget_ratio(seg, si, e0, C, mh, s_all, T, None, budget)
    if near_cand:
        s_near = np.concatenate(near_cand, axis=1)
        _, _, D_near = budget_ratio(seg, si, e0, C, mh, s_near, T, None, budget)
        # the near budget only where the level point is one (d = split up to rounding)
        on_level = D_near <= (budget.split * budget.split) * (1.0 + 1e-9)
        b_near = np.where(on_level, budget.near[:, None], budget.at(D_near))
        r_near, _, _ = budget_ratio(seg, si, e0, C, mh, s_near, T, b_near, budget)
        s_all = np.concatenate([s_all, s_near], axis=1)
        ratio = np.concatenate([ratio, r_near], axis=1)
    ratio = np.where(np.isnan(ratio), -np.inf, ratio)
    best = np.argmax(ratio, axis=1)
    u = ratio[np.arange(k), best]
    s_star = s_all[np.arange(k), best]
    return _cross_check(seg, si, e0, C, mh, T, budget, u, s_star)


def _distinct_budgets(budget: PairBudget) -> list[Array]:
    if np.isfinite(budget.split) and np.any(budget.near != budget.far):
        return [budget.near, budget.far]
    return [budget.near]


def _level_points(s_c: Array, h: Array, d: Array, level: Array) -> Array:
    """s where D(s) = level^2 (two per pair, NaN-free, clipped): tau = +-sqrt((c^2 - D0)/D2)."""
    D0, D1, D2 = d[:, 0], d[:, 1], d[:, 2]
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = D1 * D1 - 4.0 * D2 * (D0 - level * level)
        root = np.sqrt(np.maximum(disc, 0.0))
        t1 = np.where(D2 > 0, (-D1 - root) / (2.0 * np.where(D2 > 0, D2, 1.0)), 0.0)
        t2 = np.where(D2 > 0, (-D1 + root) / (2.0 * np.where(D2 > 0, D2, 1.0)), 0.0)
    s = s_c[:, None] + h[:, None] * np.stack([t1, t2], axis=1)
    return np.clip(np.where(np.isfinite(s), s, 0.0), 0.0, 1.0)


def _stationary(s_c: Array, h: Array, a: Array, d: Array, q: Array, C: Array, T: float, b: Array) -> Array:
    """Real roots (as s, clipped) of H (C > 0), G^2 D - E^2 (C = 0) and P2, for budget b (K,)."""
    da = a[:, 1:2]
    dd = np.stack([d[:, 1], 2.0 * d[:, 2]], axis=1)
    dq = np.stack([q[:, 1], 2.0 * q[:, 2]], axis=1)
    with np.errstate(all="ignore"):
        G = (2.0 / T) * poly_add(da * d, -poly_mul(a, dd))
        E = (b[:, None] / T) * poly_add(poly_mul(a, dd), -2.0 * da * d)
        P2 = C[:, None] * poly_add(poly_mul(a, dq), -2.0 * da * q)
        GG, EE = poly_mul(G, G), poly_mul(E, E)
        QQ = poly_mul(q, q)
        inner = poly_add(
            poly_mul(poly_mul(P2, P2), d), -poly_add(poly_mul(poly_mul(q, GG), d), poly_mul(q, EE))
        )
        H = poly_add(4.0 * poly_mul(poly_mul(QQ, GG), poly_mul(EE, d)), -poly_mul(inner, inner))
        ssm_only = poly_add(poly_mul(GG, d), -EE)
        ssm = C == 0
        H[ssm] = 0.0
        H[ssm, : ssm_only.shape[1]] = ssm_only[ssm]
        P2c = np.where(ssm[:, None], np.array([[1.0, 0.0, 0.0]]), P2)  # no candidate when C = 0
    tau = np.concatenate([root_candidates(np.nan_to_num(H)), root_candidates(np.nan_to_num(P2c))], axis=1)
    s = s_c[:, None] + h[:, None] * tau
    return np.clip(np.where(np.isfinite(s), s, 0.0), 0.0, 1.0)


def _cross_check(
    seg: SegmentTerms,
    si: NDArray[np.int64],
    e0: Array,
    C: Array,
    mh: Array,
    T: float,
    budget: PairBudget,
    u: Array,
    s_star: Array,
) -> tuple[Array, Array, int]:
    """Grid cross-check; pairs the grid beats get the dense bracketing search (inflated)."""
    k = si.shape[0]
    grid = np.broadcast_to(BUDGET_GRID, (k, BUDGET_GRID.size))
    g, _, _ = budget_ratio(seg, si, e0, C, mh, grid, T, None, budget)
    g = np.where(np.isnan(g), -np.inf, g)
    gmax = g.max(axis=1)
    finite_u = np.isfinite(u)
    beaten = gmax > np.where(finite_u, u + CHECK_TOLERANCE * np.abs(u), u)
    beaten &= ~(np.isinf(u) & (u > 0))
    rows = np.nonzero(beaten)[0]
    if rows.size == 0:
        return u, s_star, 0
    sub = PairBudget(budget.near[rows], budget.far[rows], budget.split)
    fu, fs = _bracket(seg, si[rows], e0[rows], C[rows], mh[rows], T, sub)
    u, s_star = u.copy(), s_star.copy()
    better = fu > u[rows]
    u[rows] = np.where(better, fu, u[rows])
    s_star[rows] = np.where(better, fs, s_star[rows])
    return u, s_star, int(rows.size)


def _bracket(
    seg: SegmentTerms,
    si: NDArray[np.int64],
    e0: Array,
    C: Array,
    mh: Array,
    T: float,
    budget: PairBudget,
    iterations: int = 80,
) -> tuple[Array, Array]:
    """Dense grid + golden section around its best point; inflated by FALLBACK_INFLATION."""
    k = si.shape[0]
    G = BUDGET_FALLBACK_GRID
    g, _, _ = budget_ratio(seg, si, e0, C, mh, np.broadcast_to(G, (k, G.size)), T, None, budget)
    g = np.where(np.isnan(g), -np.inf, g)
    i = np.argmax(g, axis=1)
    lo = np.clip(G[i] - G[1], 0.0, 1.0)
    hi = np.clip(G[i] + G[1], 0.0, 1.0)
    phi = (np.sqrt(5.0) - 1.0) / 2.0
    best_u, best_s = g[np.arange(k), i], G[i].copy()
    for _ in range(iterations):
        x = np.stack([hi - phi * (hi - lo), lo + phi * (hi - lo)], axis=1)
        r, _, _ = budget_ratio(seg, si, e0, C, mh, x, T, None, budget)
        r = np.where(np.isnan(r), -np.inf, r)
        left = r[:, 0] >= r[:, 1]
        hi = np.where(left, x[:, 1], hi)
        lo = np.where(left, lo, x[:, 0])
        cu = np.where(left, r[:, 0], r[:, 1])
        better = cu > best_u
        best_u = np.where(better, cu, best_u)
        best_s = np.where(better, np.where(left, x[:, 0], x[:, 1]), best_s)
    inflated = np.where(best_u > 0, best_u * (1.0 + FALLBACK_INFLATION), best_u)
    return inflated, best_s


def clipped_approach(
    seg: SegmentTerms, si: NDArray[np.int64], e0: Array, budget: PairBudget
) -> tuple[Array, Array]:
    """Where d_eff <= 0 and the pair approaches (alpha > 0): SSM allows nothing there.

    Returns (flag (K,), s (K,)): whether some s with d(s) <= b(s) has alpha(s) > 0, and that s
    (alpha is linear, so its max over the interval {d <= b} is at an end of it).
    """
    k = si.shape[0]
    s_c, h, _, d, _ = expansion(seg, si, e0, np.zeros(k))
    s_all = np.concatenate(
        [
            _level_points(s_c, h, d, budget.near),
            _level_points(s_c, h, d, budget.far),
            np.clip(s_c, 0.0, 1.0)[:, None],
        ],
        axis=1,
    )
    _, alpha, D, _ = ratio_at(seg, si, e0, np.zeros(k), np.zeros(k), s_all, 1.0)
    # d <= b with a relative slack: the level points are computed, not exact (safe side)
    inside = np.sqrt(D) <= budget.at(D) * (1.0 + 1e-12) + 1e-15
    score = np.where(inside & (alpha > 0), alpha, -np.inf)
    j = np.argmax(score, axis=1)
    flag = np.isfinite(score[np.arange(k), j])
    return flag, s_all[np.arange(k), j]
