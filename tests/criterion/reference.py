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
    peaks = [
        i
        for i in range(len(GRID))
        if vals[i] >= vals[max(i - 1, 0)] and vals[i] >= vals[min(i + 1, len(GRID) - 1)]
    ]
    peaks = sorted(peaks, key=lambda i: -vals[i])[:6]
    for i in peaks:
        lo, hi = GRID[max(i - 1, 0)], GRID[min(i + 1, len(GRID) - 1)]
        res = minimize_scalar(
            lambda x: -float(f(np.array([x]))[0]), bounds=(lo, hi), method="bounded", options={"xatol": 1e-13}
        )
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


# ---------------------------------------------------------------------------------------------
# Vectorised brute force: many pairs at once on a grid, then golden-section refinement of the
# best grid peaks of every pair. Same definitions as pair_ratio / pfl_ratio / ssm_ratio.
# ---------------------------------------------------------------------------------------------

BATCH_GRID = np.linspace(0.0, 1.0, 513)
#: Pure PFL is point-independent and smooth in s: a coarser grid suffices before refinement.
PFL_GRID = np.linspace(0.0, 1.0, 129)
#: Pairs per chunk of the grid evaluation (memory: chunk x grid x n floats).
CHUNK = 1024


def batch_ratio(kind, s, r_a, r_b, J_a, J_b, B_inv, qd, p, C, mh, T):
    """v/allowed from the definitions for K pairs at parameters s (K, G).

    kind: "combined" (d/T + C sqrt(m_R^-1(n) + m_H^-1) on the approach speed), "ssm"
    (d/T on the approach speed) or "pfl" (C sqrt(m_R^-1(u) + m_H^-1) on the full speed).
    Shapes: r_a, r_b, p (K, 3); J_a, J_b (K, 3, n); B_inv (K, n, n); qd (K, n); C, mh, T (K,).
    A point at d = 0 gives NaN (combined/ssm); allowed = 0 with v > 0 gives inf.
    """
    J_ba = J_b - J_a
    v_a = (J_a @ qd[..., None])[..., 0]
    v_ba = (J_ba @ qd[..., None])[..., 0]
    v_s = v_a[:, None, :] + s[..., None] * v_ba[:, None, :]  # J_s qd, J_s = J_a + s J_ba
    if kind == "pfl":
        speed = np.linalg.norm(v_s, axis=-1)
        u = v_s / np.where(speed > 0, speed, 1.0)[..., None]
        m_inv = _reflected(u, J_a, J_ba, B_inv, s)
        allowed = C[:, None] * np.sqrt(np.maximum(m_inv + mh[:, None], 0.0))
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(speed > 0, np.where(allowed > 0, speed / allowed, np.inf), 0.0)
    r_s = r_a[:, None, :] + s[..., None] * (r_b - r_a)[:, None, :]
    e = p[:, None, :] - r_s
    d = np.linalg.norm(e, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        n = e / d[..., None]
    v = np.sum(n * v_s, axis=-1)
    allowed = d / T[:, None]
    if kind == "combined":
        m_inv = _reflected(n, J_a, J_ba, B_inv, s)
        allowed = allowed + C[:, None] * np.sqrt(np.maximum(m_inv + mh[:, None], 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(allowed > 0, v / allowed, np.where(v > 0, np.inf, 0.0))
    return np.where(d > 0, out, np.nan)


def _reflected(u, J_a, J_ba, B_inv, s):
    """m_R^-1(u) = u^T J_s B^-1 J_s^T u for directions u (K, G, 3)."""
    Ju = u @ J_a + s[..., None] * (u @ J_ba)  # (J_s^T u)^T, J_s = J_a + s J_ba
    return np.sum((Ju @ B_inv) * Ju, axis=-1)


def batch_max(
    kind,
    r_a,
    r_b,
    J_a,
    J_b,
    B_inv,
    qd,
    p,
    C,
    mh,
    T,
    peaks: int = 2,
    iterations: int = 44,
    grid: np.ndarray | None = None,
):
    """Sampled max over s in [0, 1] for K pairs: (u (K,), s (K,), second (K,)).

    second: the best value of another local peak of the same pair (-inf if none), refined the
    same way, so callers can tell a unique maximum from a near-tie. A sampled maximum can only
    underestimate the true one.
    """
    K = r_a.shape[0]
    u = np.full(K, -np.inf)
    s_best = np.full(K, np.nan)
    second = np.full(K, -np.inf)
    g = grid if grid is not None else (PFL_GRID if kind == "pfl" else BATCH_GRID)
    for lo in range(0, K, CHUNK):
        sl = slice(lo, min(lo + CHUNK, K))
        args = (r_a[sl], r_b[sl], J_a[sl], J_b[sl], B_inv[sl], qd[sl], p[sl], C[sl], mh[sl], T[sl])
        u[sl], s_best[sl], second[sl] = _chunk_max(kind, args, peaks, iterations, g)
    return u, s_best, second


def _chunk_max(kind, args, peaks, iterations, G):
    k = args[0].shape[0]
    vals = batch_ratio(kind, np.broadcast_to(G, (k, G.size)), *args)
    vals = np.where(np.isnan(vals), -np.inf, vals)
    left = np.concatenate([np.full((k, 1), -np.inf), vals[:, :-1]], axis=1)
    right = np.concatenate([vals[:, 1:], np.full((k, 1), -np.inf)], axis=1)
    is_peak = (vals >= left) & (vals >= right) & np.isfinite(vals)
    peak_vals = np.where(is_peak, vals, -np.inf)
    order = np.argsort(-peak_vals, axis=1, kind="stable")[:, :peaks]
    results = []
    for j in range(order.shape[1]):
        i = order[:, j]
        start = peak_vals[np.arange(k), i]
        results.append(_golden(kind, args, i, start, iterations, G))
    vals_r = np.stack([r[0] for r in results], axis=1)
    s_r = np.stack([r[1] for r in results], axis=1)
    # the grid max itself (inf values, or no peak found) as a floor
    gi = np.argmax(vals, axis=1)
    gmax = vals[np.arange(k), gi]
    best_j = np.argmax(vals_r, axis=1)
    u = vals_r[np.arange(k), best_j]
    s = s_r[np.arange(k), best_j]
    use_grid = ~(u >= gmax)
    u = np.where(use_grid, gmax, u)
    s = np.where(use_grid, G[gi], s)
    if vals_r.shape[1] > 1:
        other = np.where(np.arange(vals_r.shape[1])[None, :] == best_j[:, None], -np.inf, vals_r)
        second = other.max(axis=1)
    else:
        second = np.full(k, -np.inf)
    return u, s, second


def _golden(kind, args, i, start, iterations, G):
    """Golden-section maximisation in [G[i-1], G[i+1]] for every pair, vectorised."""
    lo = G[np.maximum(i - 1, 0)].astype(float)
    hi = G[np.minimum(i + 1, G.size - 1)].astype(float)
    best, best_s = start.copy(), G[i].astype(float)
    phi = (math.sqrt(5.0) - 1.0) / 2.0
    x1, x2 = hi - phi * (hi - lo), lo + phi * (hi - lo)
    f1 = _at(kind, args, x1)
    f2 = _at(kind, args, x2)
    for _ in range(iterations):
        go_left = f1 >= f2
        hi = np.where(go_left, x2, hi)
        lo = np.where(go_left, lo, x1)
        new_x = np.where(go_left, hi - phi * (hi - lo), lo + phi * (hi - lo))
        f_new = _at(kind, args, new_x)
        x1, x2 = np.where(go_left, new_x, x2), np.where(go_left, x1, new_x)
        f1, f2 = np.where(go_left, f_new, f2), np.where(go_left, f1, f_new)
        for x, f in ((x1, f1), (x2, f2)):
            better = f > best
            best = np.where(better, f, best)
            best_s = np.where(better, x, best_s)
    return best, best_s


def _at(kind, args, x):
    v = batch_ratio(kind, x[:, None], *args)[:, 0]
    return np.where(np.isnan(v), -np.inf, v)


def batch_min_distance(r_a, r_b, p):
    """Point-segment distances for K pairs [m]."""
    L = r_b - r_a
    LL = np.sum(L * L, axis=1)
    s = np.where(LL > 0, np.sum((p - r_a) * L, axis=1) / np.where(LL > 0, LL, 1.0), 0.0)
    s = np.clip(s, 0.0, 1.0)
    return np.linalg.norm(p - r_a - s[:, None] * L, axis=1)


def batch_reference(arrays: dict, d_min) -> dict:
    """Per-pair sampled maxima for K pairs given as arrays (keys of batch_ratio's arguments).

    Returns arrays (K,): comb, s_comb, second_comb (another local peak), pfl, s_pfl, ssm,
    close (distance < d_min, or d = 0), dist [m]. d_min: scalar or (K,).
    """
    a = arrays
    args = (a["r_a"], a["r_b"], a["J_a"], a["J_b"], a["B_inv"], a["qd"], a["p"], a["C"], a["mh"], a["T"])
    comb, s_comb, second = batch_max("combined", *args)
    pfl, s_pfl, _ = batch_max("pfl", *args)
    ssm, _, _ = batch_max("ssm", *args)
    dist = batch_min_distance(a["r_a"], a["r_b"], a["p"])
    return dict(
        comb=comb,
        s_comb=s_comb,
        second_comb=second,
        pfl=pfl,
        s_pfl=s_pfl,
        ssm=ssm,
        close=(dist < d_min) | (dist == 0),
        dist=dist,
    )


def cycle_reference(ref: dict, sl: slice = slice(None), P: int = 1) -> dict:
    """Reduce per-pair maxima (pairs sl, segment-major with P points) to one cycle's values.

    u: combined utilisation with close range (the stricter of combined and pure PFL on close
    pairs); kind "combined"/"pfl", segment, point, s of the best; gap: relative distance of the
    best to the next-best candidate (another pair, another peak, the other kind): ties have 0.
    """
    comb = ref["comb"][sl]
    pfl = np.where(ref["close"][sl], ref["pfl"][sl], -np.inf)
    cand = np.concatenate([comb, pfl, ref["second_comb"][sl]])
    K = comb.size
    best = int(np.argmax(cand[: 2 * K]))
    u = float(cand[best])
    rest = np.delete(cand, best)
    nxt = float(np.max(rest)) if rest.size else -np.inf
    gap = (u - nxt) / abs(u) if (u > 0 and np.isfinite(u)) else 0.0
    k = best % K
    kind = "combined" if best < K else "pfl"
    s = float(ref["s_comb"][sl][k] if kind == "combined" else ref["s_pfl"][sl][k])
    return dict(
        u=max(u, 0.0),
        kind=kind,
        segment=k // P,
        point=k % P,
        s=s,
        gap=gap,
        u_ssm=max(float(np.max(ref["ssm"][sl])), 0.0),
        u_pfl=max(float(np.max(ref["pfl"][sl])), 0.0),
    )


# ---------------------------------------------------------------------------------------------
# The distance budget and the rules (CONTRACT §4), from the definitions: d, n, v, m_R^-1 as in
# pair_ratio; b = b_near where the raw d <= split, else b_far; d_eff = d - b;
# allowed = max(d_eff, 0) / T_ssm + C sqrt(m_R^-1(n) + m_H^-1) (C = 0 for iso15066-ssm).
# ---------------------------------------------------------------------------------------------


def budget_pair_ratio(s, r_a, r_b, J_a, J_b, B_inv, qd, p, C, mh, T, b_near, b_far, split, near=None):
    """v / allowed under a budget at parameters s; near=True/False forces the side of the split."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    r_s = r_a[None] + s[:, None] * (r_b - r_a)[None]
    J_s = J_a[None] + s[:, None, None] * (J_b - J_a)[None]
    v_s = J_s @ qd
    e = p[None] - r_s
    d = np.linalg.norm(e, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        n = e / d[:, None]
    v = np.sum(n * v_s, axis=1)
    Jn = np.einsum("kin,ki->kn", J_s, n)
    m_inv = np.einsum("kn,nm,km->k", Jn, B_inv, Jn)
    side = (d <= split) if near is None else np.full(d.shape, near)
    d_eff = d - np.where(side, b_near, b_far)
    allowed = np.maximum(d_eff, 0.0) / T + C * np.sqrt(np.maximum(m_inv + mh, 0))
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(allowed > 0, v / allowed, np.where(v > 0, np.inf, 0.0))
    return np.where(d > 0, out, np.nan)


def distance_level_points(r_a, r_b, p, level) -> list[float]:
    """s in [0, 1] where |p - r_a - s (r_b - r_a)| = level (the quadratic, solved directly)."""
    L = r_b - r_a
    e0 = p - r_a
    a, b, c = float(L @ L), -2.0 * float(e0 @ L), float(e0 @ e0) - level * level
    if a == 0 or not math.isfinite(level):
        return []
    disc = b * b - 4 * a * c
    if disc < 0:
        return []
    roots = [(-b - math.sqrt(disc)) / (2 * a), (-b + math.sqrt(disc)) / (2 * a)]
    return [x for x in roots if 0.0 <= x <= 1.0]


def budget_sampled_max(r_a, r_b, J_a, J_b, B_inv, qd, p, C, mh, T, b_near, b_far, split) -> float:
    """Sampled max of the budgeted ratio: grid + refinement, plus the points where d = b (the SSM
    term's kink) and d = split (evaluated on the near side too)."""

    def f(x):
        return budget_pair_ratio(x, r_a, r_b, J_a, J_b, B_inv, qd, p, C, mh, T, b_near, b_far, split)

    best, _ = sampled_max(f)
    extra = []
    for level in (b_near, b_far):
        extra += distance_level_points(r_a, r_b, p, level)
    for x in extra:
        best = max(best, float(np.nan_to_num(f(np.array([x]))[0], nan=-np.inf)))
    for x in distance_level_points(r_a, r_b, p, split):
        near = budget_pair_ratio(
            np.array([x]), r_a, r_b, J_a, J_b, B_inv, qd, p, C, mh, T, b_near, b_far, split, True
        )
        best = max(best, float(np.nan_to_num(near[0], nan=-np.inf)))
    return best
