"""Compiled per-pair mathematics (numba): the combined / SSM-alone ratio and its exact maximum
over s (as ratio.py), the culling bounds, and pure PFL per segment (as pfl.py).

Arrays are per segment, indexed by k: L, w_a, dw (S, 3); Maa, Ms, Mdd (S, 3, 3) the blocks of
M(s) = Maa + s Ms + s^2 Mdd. A pair is (segment k, point offset e0 = p - r_a).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ._kernel_poly import _OPT, _interval_roots

CHECK_N = 17
CHECK_TOLERANCE = 1e-10
FALLBACK_N = 513
FALLBACK_INFLATION = 1e-9
GOLDEN_ITERATIONS = 80


# ----------------------------------------------------------------------------- combined ratio


@njit(**_OPT)
def _ratio(
    k: int,
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    Maa: NDArray[np.float64],
    Ms: NDArray[np.float64],
    Mdd: NDArray[np.float64],
    e0x: float,
    e0y: float,
    e0z: float,
    C: float,
    mh: float,
    T: float,
    s: float,
) -> float:
    """v/allowed = alpha / (D/T + C sqrt(Q)) at s, directly (terms.ratio_at); NaN where undefined."""
    ex = e0x - s * L[k, 0]
    ey = e0y - s * L[k, 1]
    ez = e0z - s * L[k, 2]
    alpha = (
        ex * (w_a[k, 0] + s * dw[k, 0]) + ey * (w_a[k, 1] + s * dw[k, 1]) + ez * (w_a[k, 2] + s * dw[k, 2])
    )
    D = ex * ex + ey * ey + ez * ez
    qa = 0.0
    qs = 0.0
    qd = 0.0
    for i in range(3):
        ei = ex if i == 0 else (ey if i == 1 else ez)
        ra = ei * (Maa[k, i, 0] * ex + Maa[k, i, 1] * ey + Maa[k, i, 2] * ez)
        rs = ei * (Ms[k, i, 0] * ex + Ms[k, i, 1] * ey + Ms[k, i, 2] * ez)
        rd = ei * (Mdd[k, i, 0] * ex + Mdd[k, i, 1] * ey + Mdd[k, i, 2] * ez)
        qa += ra
        qs += rs
        qd += rd
    Q = qa + s * (qs + s * qd) + mh * D
    if Q < 0.0:
        Q = 0.0
    den = D / T + C * math.sqrt(Q)
    if den > 0.0:
        return alpha / den
    if D <= 0.0:
        return np.nan
    return np.inf if alpha > 0.0 else np.nan


@njit(**_OPT)
def _ratio_ninf(
    k: int,
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    Maa: NDArray[np.float64],
    Ms: NDArray[np.float64],
    Mdd: NDArray[np.float64],
    e0x: float,
    e0y: float,
    e0z: float,
    C: float,
    mh: float,
    T: float,
    s: float,
) -> float:
    r = _ratio(k, L, w_a, dw, Maa, Ms, Mdd, e0x, e0y, e0z, C, mh, T, s)
    return -np.inf if np.isnan(r) else r


@njit(**_OPT)
def ratio_lower(
    k: int,
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    Maa: NDArray[np.float64],
    Ms: NDArray[np.float64],
    Mdd: NDArray[np.float64],
    ex: float,
    ey: float,
    ez: float,
    C: float,
    mh: float,
    T: float,
) -> float:
    """The pair's ratio at s = 0, 1 and the clamped closest line point, the largest: the
    candidates _pair_max always evaluates, by the same function, so never above its maximum."""
    Lx, Ly, Lz = L[k, 0], L[k, 1], L[k, 2]
    LL = Lx * Lx + Ly * Ly + Lz * Lz
    s_c = (ex * Lx + ey * Ly + ez * Lz) / LL if LL > 0 else 0.0
    sc = min(max(s_c, 0.0), 1.0)
    u = _ratio_ninf(k, L, w_a, dw, Maa, Ms, Mdd, ex, ey, ez, C, mh, T, 0.0)
    u = max(u, _ratio_ninf(k, L, w_a, dw, Maa, Ms, Mdd, ex, ey, ez, C, mh, T, 1.0))
    return max(u, _ratio_ninf(k, L, w_a, dw, Maa, Ms, Mdd, ex, ey, ez, C, mh, T, sc))


@njit(**_OPT)
def _bilinear(
    M: NDArray[np.float64], k: int, x0: float, x1: float, x2: float, y0: float, y1: float, y2: float
) -> float:
    """x^T M[k] y for 3-vectors."""
    return (
        x0 * (M[k, 0, 0] * y0 + M[k, 0, 1] * y1 + M[k, 0, 2] * y2)
        + x1 * (M[k, 1, 0] * y0 + M[k, 1, 1] * y1 + M[k, 1, 2] * y2)
        + x2 * (M[k, 2, 0] * y0 + M[k, 2, 1] * y1 + M[k, 2, 2] * y2)
    )


@njit(**_OPT)
def _stationary_poly(
    k: int,
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    Maa: NDArray[np.float64],
    Ms: NDArray[np.float64],
    Mdd: NDArray[np.float64],
    e0x: float,
    e0y: float,
    e0z: float,
    C: float,
    mh: float,
    T: float,
    F: NDArray[np.float64],
) -> tuple[int, float, float]:
    """F(tau) into F (ratio.stationary_polynomial); returns (degree, s_c, h)."""
    Lx, Ly, Lz = L[k, 0], L[k, 1], L[k, 2]
    LL = Lx * Lx + Ly * Ly + Lz * Lz
    s_c = (e0x * Lx + e0y * Ly + e0z * Lz) / LL if LL > 0 else 0.0
    h = max(abs(s_c), abs(1.0 - s_c))
    ecx, ecy, ecz = e0x - s_c * Lx, e0y - s_c * Ly, e0z - s_c * Lz
    wcx = w_a[k, 0] + s_c * dw[k, 0]
    wcy = w_a[k, 1] + s_c * dw[k, 1]
    wcz = w_a[k, 2] + s_c * dw[k, 2]
    # M_c = Maa + s_c (Ms + s_c Mdd), M_p = Ms + 2 s_c Mdd, as bilinear forms
    ece = _bilinear(Maa, k, ecx, ecy, ecz, ecx, ecy, ecz) + s_c * (
        _bilinear(Ms, k, ecx, ecy, ecz, ecx, ecy, ecz) + s_c * _bilinear(Mdd, k, ecx, ecy, ecz, ecx, ecy, ecz)
    )
    epe = _bilinear(Ms, k, ecx, ecy, ecz, ecx, ecy, ecz) + 2.0 * s_c * _bilinear(
        Mdd, k, ecx, ecy, ecz, ecx, ecy, ecz
    )
    lce = _bilinear(Maa, k, Lx, Ly, Lz, ecx, ecy, ecz) + s_c * (
        _bilinear(Ms, k, Lx, Ly, Lz, ecx, ecy, ecz) + s_c * _bilinear(Mdd, k, Lx, Ly, Lz, ecx, ecy, ecz)
    )
    ede = _bilinear(Mdd, k, ecx, ecy, ecz, ecx, ecy, ecz)
    lpe = _bilinear(Ms, k, Lx, Ly, Lz, ecx, ecy, ecz) + 2.0 * s_c * _bilinear(
        Mdd, k, Lx, Ly, Lz, ecx, ecy, ecz
    )
    lcl = _bilinear(Maa, k, Lx, Ly, Lz, Lx, Ly, Lz) + s_c * (
        _bilinear(Ms, k, Lx, Ly, Lz, Lx, Ly, Lz) + s_c * _bilinear(Mdd, k, Lx, Ly, Lz, Lx, Ly, Lz)
    )
    alpha_c = ecx * wcx + ecy * wcy + ecz * wcz
    a1 = (ecx * dw[k, 0] + ecy * dw[k, 1] + ecz * dw[k, 2]) - (Lx * wcx + Ly * wcy + Lz * wcz)
    D_c = ecx * ecx + ecy * ecy + ecz * ecz
    d1 = -2.0 * (ecx * Lx + ecy * Ly + ecz * Lz)
    q0 = ece + mh * D_c
    q1 = epe - 2.0 * lce + mh * d1
    q2 = ede - 2.0 * lpe + lcl + mh * LL
    a0, a1 = alpha_c, a1 * h
    d0, d1, d2 = D_c, d1 * h, LL * h * h
    q0, q1, q2 = q0, q1 * h, q2 * h * h
    da = a1
    dd0, dd1 = d1, 2.0 * d2
    dq0, dq1 = q1, 2.0 * q2
    g = 2.0 / T
    p10 = g * (da * d0 - a0 * dd0)
    p11 = g * (da * d1 - (a0 * dd1 + a1 * dd0))
    p12 = g * (da * d2 - a1 * dd1)
    if C == 0.0:
        F[0], F[1], F[2] = p10, p11, p12
        return 2, s_c, h
    p20 = C * (a0 * dq0 - 2.0 * da * q0)
    p21 = C * ((a0 * dq1 + a1 * dq0) - 2.0 * da * q1)
    p22 = C * (a1 * dq1 - 2.0 * da * q2)
    # P1^2 (degree 4), q P1^2 (degree 6), P2^2 (degree 4)
    s0 = p10 * p10
    s1 = 2.0 * p10 * p11
    s2 = p11 * p11 + 2.0 * p10 * p12
    s3 = 2.0 * p11 * p12
    s4 = p12 * p12
    F[0] = q0 * s0 - p20 * p20
    F[1] = q0 * s1 + q1 * s0 - 2.0 * p20 * p21
    F[2] = q0 * s2 + q1 * s1 + q2 * s0 - (p21 * p21 + 2.0 * p20 * p22)
    F[3] = q0 * s3 + q1 * s2 + q2 * s1 - 2.0 * p21 * p22
    F[4] = q0 * s4 + q1 * s3 + q2 * s2 - p22 * p22
    F[5] = q1 * s4 + q2 * s3
    F[6] = q2 * s4
    return 6, s_c, h


@njit(**_OPT)
def _golden(
    k: int,
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    Maa: NDArray[np.float64],
    Ms: NDArray[np.float64],
    Mdd: NDArray[np.float64],
    e0x: float,
    e0y: float,
    e0z: float,
    C: float,
    mh: float,
    T: float,
) -> tuple[float, float]:
    """ratio.bracket_maximum for one pair: dense grid + golden section, inflated."""
    best_i = 0
    best_u = -np.inf
    for i in range(FALLBACK_N):
        r = _ratio_ninf(k, L, w_a, dw, Maa, Ms, Mdd, e0x, e0y, e0z, C, mh, T, i / (FALLBACK_N - 1.0))
        if r > best_u:
            best_u, best_i = r, i
    step = 1.0 / (FALLBACK_N - 1.0)
    best_s = best_i * step
    lo = min(max(best_s - step, 0.0), 1.0)
    hi = min(max(best_s + step, 0.0), 1.0)
    phi = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(GOLDEN_ITERATIONS):
        x1 = hi - phi * (hi - lo)
        x2 = lo + phi * (hi - lo)
        r1 = _ratio_ninf(k, L, w_a, dw, Maa, Ms, Mdd, e0x, e0y, e0z, C, mh, T, x1)
        r2 = _ratio_ninf(k, L, w_a, dw, Maa, Ms, Mdd, e0x, e0y, e0z, C, mh, T, x2)
        if r1 >= r2:
            hi = x2
            cu, cs = r1, x1
        else:
            lo = x1
            cu, cs = r2, x2
        if cu > best_u:
            best_u, best_s = cu, cs
    if best_u > 0:
        return best_u * (1.0 + FALLBACK_INFLATION), best_s
    return best_u * (1.0 - FALLBACK_INFLATION), best_s


@njit(**_OPT)
def _pair_max(
    k: int,
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    Maa: NDArray[np.float64],
    Ms: NDArray[np.float64],
    Mdd: NDArray[np.float64],
    e0x: float,
    e0y: float,
    e0z: float,
    C: float,
    mh: float,
    T: float,
    work: NDArray[np.float64],
    chain: NDArray[np.float64],
    b1: NDArray[np.float64],
    b2: NDArray[np.float64],
    roots: NDArray[np.float64],
) -> tuple[float, float, bool]:
    """Exact max over s in [0, 1] of the ratio of one pair: (u, s_star, fell_back)."""
    deg, s_c, h = _stationary_poly(k, L, w_a, dw, Maa, Ms, Mdd, e0x, e0y, e0z, C, mh, T, work)
    if h > 0:
        lo = (0.0 - s_c) / h
        hi = (1.0 - s_c) / h
    else:
        lo, hi = 0.0, 0.0
    nroot = _interval_roots(work, deg, lo, hi, chain, b1, b2, roots) if hi > lo else 0
    best_u = _ratio_ninf(k, L, w_a, dw, Maa, Ms, Mdd, e0x, e0y, e0z, C, mh, T, 0.0)
    best_s = 0.0
    r = _ratio_ninf(k, L, w_a, dw, Maa, Ms, Mdd, e0x, e0y, e0z, C, mh, T, 1.0)
    if r > best_u:
        best_u, best_s = r, 1.0
    sc = min(max(s_c, 0.0), 1.0)
    r = _ratio_ninf(k, L, w_a, dw, Maa, Ms, Mdd, e0x, e0y, e0z, C, mh, T, sc)
    if r > best_u:
        best_u, best_s = r, sc
    for i in range(nroot):
        s = s_c + h * roots[i]
        if not np.isfinite(s):
            continue
        s = min(max(s, 0.0), 1.0)
        r = _ratio_ninf(k, L, w_a, dw, Maa, Ms, Mdd, e0x, e0y, e0z, C, mh, T, s)
        if r > best_u:
            best_u, best_s = r, s
    if best_u == np.inf:
        return best_u, best_s, False
    gmax = -np.inf
    for i in range(CHECK_N):
        r = _ratio_ninf(k, L, w_a, dw, Maa, Ms, Mdd, e0x, e0y, e0z, C, mh, T, i / (CHECK_N - 1.0))
        if r > gmax:
            gmax = r
    limit = best_u + CHECK_TOLERANCE * abs(best_u) if np.isfinite(best_u) else best_u
    if gmax > limit:
        fu, fs = _golden(k, L, w_a, dw, Maa, Ms, Mdd, e0x, e0y, e0z, C, mh, T)
        if fu > best_u:
            best_u, best_s = fu, fs
        return best_u, best_s, True
    return best_u, best_s, False


@njit(**_OPT)
def _line_bound(
    k: int,
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    e0x: float,
    e0y: float,
    e0z: float,
    c: float,
    T: float,
) -> float:
    """Upper bound of the ratio on [0, 1] with the C sqrt(Q) term replaced by its lower bound c.

    About the closest line point s_c (t = s - s_c): D = D_c + |L|^2 t^2 exactly and
    alpha = alpha_c + a1 t - (L . dw) t^2 <= A + a1 t, A = alpha_c + |L . dw| h^2 (L . dw = 0 for
    a rigid segment). g(t) = (A + a1 t) / (D/T + c) is maximised in closed form (its stationary
    points solve a1 |L|^2 t^2 + 2 A |L|^2 t - a1 (D_c + c T) = 0); rounding slack is added.
    """
    Lx, Ly, Lz = L[k, 0], L[k, 1], L[k, 2]
    LL = Lx * Lx + Ly * Ly + Lz * Lz
    s_c = (e0x * Lx + e0y * Ly + e0z * Lz) / LL if LL > 0 else 0.0
    ecx, ecy, ecz = e0x - s_c * Lx, e0y - s_c * Ly, e0z - s_c * Lz
    wcx = w_a[k, 0] + s_c * dw[k, 0]
    wcy = w_a[k, 1] + s_c * dw[k, 1]
    wcz = w_a[k, 2] + s_c * dw[k, 2]
    t_lo, t_hi = -s_c, 1.0 - s_c
    h2 = max(t_lo * t_lo, t_hi * t_hi)
    Ldw = Lx * dw[k, 0] + Ly * dw[k, 1] + Lz * dw[k, 2]
    A = (ecx * wcx + ecy * wcy + ecz * wcz) + abs(Ldw) * h2
    a1 = (ecx * dw[k, 0] + ecy * dw[k, 1] + ecz * dw[k, 2]) - (Lx * wcx + Ly * wcy + Lz * wcz)
    D_c = ecx * ecx + ecy * ecy + ecz * ecz
    slack_num = 1e-13 * (abs(A) + abs(a1) * math.sqrt(h2))
    slack_D = 1e-13 * (e0x * e0x + e0y * e0y + e0z * e0z + s_c * s_c * LL)
    K = D_c + c * T
    best = -np.inf
    for i in range(4):
        if i == 0:
            t = t_lo
        elif i == 1:
            t = t_hi
        else:
            if LL > 0 and a1 != 0.0:
                # a1 LL t^2 + 2 A LL t - a1 K = 0, stable roots
                b = A * LL
                disc = math.sqrt(b * b + a1 * a1 * LL * K)
                q = -(b + disc) if b >= 0 else -(b - disc)
                t = (q / (a1 * LL)) if i == 2 else ((-a1 * K) / q if q != 0.0 else 0.0)
            elif i == 2:
                t = 0.0
            else:
                continue
            if not np.isfinite(t):
                continue
            t = min(max(t, t_lo), t_hi)
        num = A + a1 * t + slack_num
        den = max(D_c + LL * t * t - slack_D, 0.0) / T + c
        if den > 0:
            g = num / den
        else:
            g = np.inf if num > 0 else 0.0
        if g > best:
            best = g
    return best * (1.0 + 1e-12) if best > 0 else best


@njit(**_OPT)
def _quadratic_min(c0: float, c1: float, c2: float) -> float:
    """Minimum over s in [0, 1] of c0 + c1 s + c2 s^2."""
    m = min(c0, c0 + c1 + c2)
    if c2 > 0:
        v = -c1 / (2.0 * c2)
        if v > 0 and v < 1:
            m = min(m, c0 - c1 * c1 / (4.0 * c2))
    return m
