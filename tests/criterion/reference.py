"""Brute-force reference for the engine: dense sampling of s from the definitions, refined.

Written independently of ssmcheck.criterion: it uses J_s, n, m_R^-1 exactly as CONTRACT §4
defines them, never the polynomials. A sampled maximum can only underestimate, so its delta
can only overestimate the true delta.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize_scalar

GRID = np.linspace(0.0, 1.0, 2001)


def random_rigid_segment(rng: np.random.Generator, n: int, length: float | None = None):
    """r_a, r_b, J_a, J_b of a rigid segment: J_b = J_a - [L]x J_w (a rigid body's points)."""
    r_a = rng.uniform(-0.6, 0.6, 3)
    L = rng.normal(size=3)
    L *= (length if length is not None else rng.uniform(0.05, 0.5)) / np.linalg.norm(L)
    J_a = rng.normal(scale=0.4, size=(3, n))
    J_w = rng.normal(scale=1.0, size=(3, n))
    skew = np.array([[0, -L[2], L[1]], [L[2], 0, -L[0]], [-L[1], L[0], 0]])
    J_b = J_a - skew @ J_w  # v_b = v_a + w x L
    return r_a, r_a + L, J_a, J_b


def random_inverse_inertia(rng: np.random.Generator, n: int) -> np.ndarray:
    A = rng.normal(size=(n, n))
    B = A @ A.T + n * 0.3 * np.eye(n)
    return np.linalg.inv(B)


def pair_ratio(s, r_a, r_b, J_a, J_b, B_inv, qd, p, C, mh, T):
    """Combined v/allowed at parameters s (array), from the definitions."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    r_s = r_a[None] + s[:, None] * (r_b - r_a)[None]
    J_s = J_a[None] + s[:, None, None] * (J_b - J_a)[None]
    v_s = J_s @ qd
    e = p[None] - r_s
    d = np.linalg.norm(e, axis=1)
    n = e / d[:, None]
    v = np.sum(n * v_s, axis=1)
    Jn = np.einsum("kin,ki->kn", J_s, n)
    m_inv = np.einsum("kn,nm,km->k", Jn, B_inv, Jn)
    allowed = d / T + C * np.sqrt(np.maximum(m_inv + mh, 0))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(allowed > 0, v / allowed, np.where(v > 0, np.inf, 0.0))


def pfl_ratio(s, r_a, r_b, J_a, J_b, B_inv, qd, C, mh):
    """Pure-PFL |J_s qd| / (C sqrt(m_R^-1(u) + m_H^-1)) at s, from the definitions."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    J_s = J_a[None] + s[:, None, None] * (J_b - J_a)[None]
    v_s = J_s @ qd
    speed = np.linalg.norm(v_s, axis=1)
    u = v_s / np.where(speed > 0, speed, 1)[:, None]
    Ju = np.einsum("kin,ki->kn", J_s, u)
    m_inv = np.einsum("kn,nm,km->k", Ju, B_inv, Ju)
    allowed = C * np.sqrt(np.maximum(m_inv + mh, 0))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(speed > 0, np.where(allowed > 0, speed / allowed, np.inf), 0.0)


def ssm_ratio(s, r_a, r_b, J_a, J_b, B_inv, qd, p, T):
    return pair_ratio(s, r_a, r_b, J_a, J_b, B_inv, qd, p, 0.0, 0.0, T)


def sampled_max(f) -> tuple[float, float]:
    """Max of f over [0, 1]: dense grid, then bounded refinement around every local maximum."""
    vals = f(GRID)
    vals = np.where(np.isnan(vals), -np.inf, vals)
    best_i = int(np.argmax(vals))
    best, best_s = float(vals[best_i]), float(GRID[best_i])
    if math.isinf(best):
        return best, best_s
    peaks = [i for i in range(len(GRID))
             if vals[i] >= vals[max(i - 1, 0)] and vals[i] >= vals[min(i + 1, len(GRID) - 1)]]
    peaks = sorted(peaks, key=lambda i: -vals[i])[:6]
    for i in peaks:
        lo, hi = GRID[max(i - 1, 0)], GRID[min(i + 1, len(GRID) - 1)]
        res = minimize_scalar(lambda x: -float(f(np.array([x]))[0]), bounds=(lo, hi),
                              method="bounded", options={"xatol": 1e-13})
        if -res.fun > best:
            best, best_s = float(-res.fun), float(res.x)
    return best, best_s


def min_distance(r_a, r_b, p) -> float:
    L = r_b - r_a
    LL = float(L @ L)
    s = 0.0 if LL == 0 else min(max(float((p - r_a) @ L) / LL, 0.0), 1.0)
    return float(np.linalg.norm(p - r_a - s * L))


def reference_cycle(segments, B_inv, qd, points, C, mh, T, d_min):
    """Utilisation (combined with close range), SSM-alone and PFL-alone utilisations, binding."""
    best = (0.0, -1, -1, math.nan)
    u_ssm = 0.0
    u_pfl = 0.0
    for si, (r_a, r_b, J_a, J_b) in enumerate(segments):
        for pj, p in enumerate(points):
            u, s = sampled_max(lambda x: pair_ratio(x, r_a, r_b, J_a, J_b, B_inv, qd, p, C[pj], mh[pj], T))
            if min_distance(r_a, r_b, p) < d_min:
                up, sp = sampled_max(lambda x: pfl_ratio(x, r_a, r_b, J_a, J_b, B_inv, qd, C[pj], mh[pj]))
                if up > u:
                    u, s = up, sp
            if u > best[0]:
                best = (u, si, pj, s)
            us, _ = sampled_max(lambda x: ssm_ratio(x, r_a, r_b, J_a, J_b, B_inv, qd, p, T))
            u_ssm = max(u_ssm, us)
            up, _ = sampled_max(lambda x: pfl_ratio(x, r_a, r_b, J_a, J_b, B_inv, qd, C[pj], mh[pj]))
            u_pfl = max(u_pfl, up)
    return {"u": best[0], "segment": best[1], "point": best[2], "s": best[3], "u_ssm": u_ssm, "u_pfl": u_pfl}
