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
- a point exactly on a segment (d = 0) is rare: the kernel reports it and the engine uses the
  numpy path for that cycle.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_OPT = dict(cache=True, fastmath=False, nogil=True, error_model="numpy")

CHECK_N = 17
CHECK_TOLERANCE = 1e-10
FALLBACK_N = 513
FALLBACK_INFLATION = 1e-9
CULL_SLACK = 1e-6
GOLDEN_ITERATIONS = 80
SCOUT_STRIDE = 16
MAX_DISTINCT_MH = 64
_BUF = 24


# ----------------------------------------------------------------------------- polynomials


@njit(**_OPT)
def _horner(c, n, x):
    """c[0] + c[1] x + ... + c[n] x^n."""
    v = c[n]
    for i in range(n - 1, -1, -1):
        v = v * x + c[i]
    return v


@njit(**_OPT)
def _bracket_root(c, n, a, b, fa):
    """Root of c (degree n) in [a, b], f(a) = fa and f(b) of opposite sign: safeguarded Newton."""
    x = 0.5 * (a + b)
    for _ in range(200):
        f = c[n]
        df = 0.0
        for i in range(n - 1, -1, -1):
            df = df * x + f
            f = f * x + c[i]
        if f == 0.0:
            return x
        if (f < 0.0) == (fa < 0.0):
            a = x
            fa = f
        else:
            b = x
        if b - a <= 4.5e-16 * max(abs(a), abs(b)) + 1e-300:
            return x
        xn = x - f / df if df != 0.0 else 0.5 * (a + b)
        if not (xn > a and xn < b):
            xn = 0.5 * (a + b)
        elif abs(xn - x) <= 4.5e-16 * (abs(x) + 1.0):
            return xn
        x = xn
    return x


@njit(**_OPT)
def _push(buf, count, x):
    if count > 0 and buf[count - 1] == x:
        return count
    if count < buf.shape[0]:
        buf[count] = x
        count += 1
    return count


@njit(**_OPT)
def _interval_roots(c, n, lo, hi, chain, prev, cur, out):
    """Real roots of c (degree <= n) in [lo, hi] and of its derivative, into out; returns count.

    The k-th derivative's roots split [lo, hi] into monotone pieces of the (k-1)-th; a piece
    with a sign change holds exactly one root. Identically-zero levels add only lo and hi.
    """
    if n <= 0:
        return 0
    for j in range(n + 1):
        chain[0, j] = c[j]
    for k in range(1, n + 1):
        for j in range(n - k + 1):
            chain[k, j] = chain[k - 1, j + 1] * (j + 1)
    nprev = 0
    a1, b1 = chain[n - 1, 0], chain[n - 1, 1]
    if b1 != 0.0:
        r = -a1 / b1
        if r >= lo and r <= hi:
            prev[0] = r
            nprev = 1
    nout = 0
    if n == 1:
        for i in range(nprev):
            out[nout] = prev[i]
            nout += 1
        return nout
    for k in range(n - 2, -1, -1):
        deg = n - k
        poly = chain[k]
        if k == 0:  # roots of F' are candidates too
            for i in range(nprev):
                nout = _push(out, nout, prev[i])
        ncur = 0
        xl = lo
        fl = _horner(poly, deg, lo)
        for i in range(nprev + 1):
            xr = prev[i] if i < nprev else hi
            fr = _horner(poly, deg, xr)
            if fl == 0.0:
                ncur = _push(cur, ncur, xl)
            elif fr != 0.0 and ((fl < 0.0) != (fr < 0.0)) and xr > xl:
                ncur = _push(cur, ncur, _bracket_root(poly, deg, xl, xr, fl))
            xl, fl = xr, fr
        if fl == 0.0:
            ncur = _push(cur, ncur, hi)
        for i in range(ncur):
            prev[i] = cur[i]
        nprev = ncur
    for i in range(nprev):
        if nout < out.shape[0]:
            out[nout] = prev[i]
            nout += 1
    return nout


# ----------------------------------------------------------------------------- combined ratio


@njit(**_OPT)
def _ratio(k, L, w_a, dw, Maa, Ms, Mdd, e0x, e0y, e0z, C, mh, T, s):
    """v/allowed = alpha / (D/T + C sqrt(Q)) at s, directly (terms.ratio_at); NaN where undefined."""
    ex = e0x - s * L[k, 0]
    ey = e0y - s * L[k, 1]
    ez = e0z - s * L[k, 2]
    alpha = (ex * (w_a[k, 0] + s * dw[k, 0]) + ey * (w_a[k, 1] + s * dw[k, 1])
             + ez * (w_a[k, 2] + s * dw[k, 2]))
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
def _ratio_ninf(k, L, w_a, dw, Maa, Ms, Mdd, e0x, e0y, e0z, C, mh, T, s):
    r = _ratio(k, L, w_a, dw, Maa, Ms, Mdd, e0x, e0y, e0z, C, mh, T, s)
    return -np.inf if np.isnan(r) else r


@njit(**_OPT)
def _bilinear(M, k, x0, x1, x2, y0, y1, y2):
    """x^T M[k] y for 3-vectors."""
    return (x0 * (M[k, 0, 0] * y0 + M[k, 0, 1] * y1 + M[k, 0, 2] * y2)
            + x1 * (M[k, 1, 0] * y0 + M[k, 1, 1] * y1 + M[k, 1, 2] * y2)
            + x2 * (M[k, 2, 0] * y0 + M[k, 2, 1] * y1 + M[k, 2, 2] * y2))


@njit(**_OPT)
def _stationary_poly(k, L, w_a, dw, Maa, Ms, Mdd, e0x, e0y, e0z, C, mh, T, F):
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
    ece = (_bilinear(Maa, k, ecx, ecy, ecz, ecx, ecy, ecz)
           + s_c * (_bilinear(Ms, k, ecx, ecy, ecz, ecx, ecy, ecz)
                    + s_c * _bilinear(Mdd, k, ecx, ecy, ecz, ecx, ecy, ecz)))
    epe = (_bilinear(Ms, k, ecx, ecy, ecz, ecx, ecy, ecz)
           + 2.0 * s_c * _bilinear(Mdd, k, ecx, ecy, ecz, ecx, ecy, ecz))
    lce = (_bilinear(Maa, k, Lx, Ly, Lz, ecx, ecy, ecz)
           + s_c * (_bilinear(Ms, k, Lx, Ly, Lz, ecx, ecy, ecz)
                    + s_c * _bilinear(Mdd, k, Lx, Ly, Lz, ecx, ecy, ecz)))
    ede = _bilinear(Mdd, k, ecx, ecy, ecz, ecx, ecy, ecz)
    lpe = (_bilinear(Ms, k, Lx, Ly, Lz, ecx, ecy, ecz)
           + 2.0 * s_c * _bilinear(Mdd, k, Lx, Ly, Lz, ecx, ecy, ecz))
    lcl = (_bilinear(Maa, k, Lx, Ly, Lz, Lx, Ly, Lz)
           + s_c * (_bilinear(Ms, k, Lx, Ly, Lz, Lx, Ly, Lz)
                    + s_c * _bilinear(Mdd, k, Lx, Ly, Lz, Lx, Ly, Lz)))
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
def _golden(k, L, w_a, dw, Maa, Ms, Mdd, e0x, e0y, e0z, C, mh, T):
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
def _pair_max(k, L, w_a, dw, Maa, Ms, Mdd, e0x, e0y, e0z, C, mh, T, work, chain, b1, b2, roots):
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
def _line_bound(k, L, w_a, dw, e0x, e0y, e0z, c, T):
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
def _quadratic_min(c0, c1, c2):
    """Minimum over s in [0, 1] of c0 + c1 s + c2 s^2."""
    m = min(c0, c0 + c1 + c2)
    if c2 > 0:
        v = -c1 / (2.0 * c2)
        if v > 0 and v < 1:
            m = min(m, c0 - c1 * c1 / (4.0 * c2))
    return m


@njit(**_OPT)
def _pfl_floor(k, L, Maa, Ms, Mdd, e0x, e0y, e0z, C, mh):
    """C sqrt(Q_min) / d-free part of the allowed speed: Q_min a rounded-down lower bound of
    Q(s) = e^T M(s) e + m_H^-1 D(s) on [0, 1] (the full quartic)."""
    Lx, Ly, Lz = L[k, 0], L[k, 1], L[k, 2]
    d0 = e0x * e0x + e0y * e0y + e0z * e0z
    d1 = -2.0 * (e0x * Lx + e0y * Ly + e0z * Lz)
    d2 = Lx * Lx + Ly * Ly + Lz * Lz
    c0 = _bilinear(Maa, k, e0x, e0y, e0z, e0x, e0y, e0z) + mh * d0
    c1 = (_bilinear(Ms, k, e0x, e0y, e0z, e0x, e0y, e0z)
          - _bilinear(Maa, k, Lx, Ly, Lz, e0x, e0y, e0z)
          - _bilinear(Maa, k, e0x, e0y, e0z, Lx, Ly, Lz) + mh * d1)
    c2 = (_bilinear(Maa, k, Lx, Ly, Lz, Lx, Ly, Lz)
          - _bilinear(Ms, k, Lx, Ly, Lz, e0x, e0y, e0z)
          - _bilinear(Ms, k, e0x, e0y, e0z, Lx, Ly, Lz)
          + _bilinear(Mdd, k, e0x, e0y, e0z, e0x, e0y, e0z) + mh * d2)
    c3 = (_bilinear(Ms, k, Lx, Ly, Lz, Lx, Ly, Lz)
          - _bilinear(Mdd, k, Lx, Ly, Lz, e0x, e0y, e0z)
          - _bilinear(Mdd, k, e0x, e0y, e0z, Lx, Ly, Lz))
    c4 = _bilinear(Mdd, k, Lx, Ly, Lz, Lx, Ly, Lz)
    q_min = _quadratic_min(c0, c1, c2) - abs(c3) - abs(c4)
    q_min -= 1e-9 * (abs(c0) + abs(c1) + abs(c2) + abs(c3) + abs(c4))
    if q_min < 0.0:
        q_min = 0.0
    return C * math.sqrt(q_min) * (1.0 - 1e-12)


@njit(**_OPT)
def _segment_table(L, Maa, Ms, Mdd):
    """Per-segment constants of _pfl_floor_t: symmetric-form entries of M_aa, M_s, M_dd,
    v = (M + M^T) L for each, and L^T M L for each; (S, 30)."""
    S = L.shape[0]
    tab = np.empty((S, 30))
    for k in range(S):
        for m in range(3):
            M = Maa if m == 0 else (Ms if m == 1 else Mdd)
            o = 6 * m
            tab[k, o + 0] = M[k, 0, 0]
            tab[k, o + 1] = M[k, 1, 1]
            tab[k, o + 2] = M[k, 2, 2]
            tab[k, o + 3] = M[k, 0, 1] + M[k, 1, 0]
            tab[k, o + 4] = M[k, 0, 2] + M[k, 2, 0]
            tab[k, o + 5] = M[k, 1, 2] + M[k, 2, 1]
            for i in range(3):
                tab[k, 18 + 3 * m + i] = ((M[k, i, 0] + M[k, 0, i]) * L[k, 0] + (M[k, i, 1] + M[k, 1, i]) * L[k, 1]
                                          + (M[k, i, 2] + M[k, 2, i]) * L[k, 2])
            tab[k, 27 + m] = _bilinear(M, k, L[k, 0], L[k, 1], L[k, 2], L[k, 0], L[k, 1], L[k, 2])
    return tab


@njit(**_OPT)
def _sym_form(tab, k, o, x, y, z):
    return (tab[k, o] * x * x + tab[k, o + 1] * y * y + tab[k, o + 2] * z * z
            + tab[k, o + 3] * x * y + tab[k, o + 4] * x * z + tab[k, o + 5] * y * z)


@njit(**_OPT)
def _pfl_floor_t(tab, k, L, e0x, e0y, e0z, C, mh):
    """_pfl_floor from the per-segment table (same coefficients, fewer operations)."""
    Lx, Ly, Lz = L[k, 0], L[k, 1], L[k, 2]
    d0 = e0x * e0x + e0y * e0y + e0z * e0z
    d1 = -2.0 * (e0x * Lx + e0y * Ly + e0z * Lz)
    d2 = Lx * Lx + Ly * Ly + Lz * Lz
    c0 = _sym_form(tab, k, 0, e0x, e0y, e0z) + mh * d0
    c1 = (_sym_form(tab, k, 6, e0x, e0y, e0z)
          - (tab[k, 18] * e0x + tab[k, 19] * e0y + tab[k, 20] * e0z) + mh * d1)
    c2 = (tab[k, 27] - (tab[k, 21] * e0x + tab[k, 22] * e0y + tab[k, 23] * e0z)
          + _sym_form(tab, k, 12, e0x, e0y, e0z) + mh * d2)
    c3 = tab[k, 28] - (tab[k, 24] * e0x + tab[k, 25] * e0y + tab[k, 26] * e0z)
    c4 = tab[k, 29]
    q_min = _quadratic_min(c0, c1, c2) - abs(c3) - abs(c4)
    q_min -= 1e-9 * (abs(c0) + abs(c1) + abs(c2) + abs(c3) + abs(c4))
    if q_min < 0.0:
        q_min = 0.0
    return C * math.sqrt(q_min) * (1.0 - 1e-12)


# ----------------------------------------------------------------------------- pure PFL


@njit(**_OPT)
def _pfl_at(k, w_a, dw, Maa, Ms, Mdd, mh, s):
    """U(s) = |w|^2 / sqrt(w^T M w + m_H^-1 |w|^2) (pfl.pfl_at)."""
    wx = w_a[k, 0] + s * dw[k, 0]
    wy = w_a[k, 1] + s * dw[k, 1]
    wz = w_a[k, 2] + s * dw[k, 2]
    W = wx * wx + wy * wy + wz * wz
    qa = _bilinear(Maa, k, wx, wy, wz, wx, wy, wz)
    qs = _bilinear(Ms, k, wx, wy, wz, wx, wy, wz)
    qd = _bilinear(Mdd, k, wx, wy, wz, wx, wy, wz)
    Z = max(qa + s * (qs + s * qd), 0.0) + mh * W
    if W > 0:
        return W / math.sqrt(Z) if Z > 0 else np.inf
    return 0.0


@njit(**_OPT)
def _pfl_max(k, w_a, dw, Maa, Ms, Mdd, mh, work, chain, b1, b2, roots):
    """pfl.maximize_pfl for one (segment, m_H^-1): (U_max, s_star, fell_back)."""
    ax, ay, az = w_a[k, 0], w_a[k, 1], w_a[k, 2]
    bx, by, bz = dw[k, 0], dw[k, 1], dw[k, 2]
    W0 = ax * ax + ay * ay + az * az
    W1 = 2.0 * (ax * bx + ay * by + az * bz)
    W2 = bx * bx + by * by + bz * bz
    Z0 = _bilinear(Maa, k, ax, ay, az, ax, ay, az)
    Z1 = 2.0 * _bilinear(Maa, k, ax, ay, az, bx, by, bz) + _bilinear(Ms, k, ax, ay, az, ax, ay, az)
    Z2 = (_bilinear(Maa, k, bx, by, bz, bx, by, bz) + 2.0 * _bilinear(Ms, k, ax, ay, az, bx, by, bz)
          + _bilinear(Mdd, k, ax, ay, az, ax, ay, az))
    Z3 = _bilinear(Ms, k, bx, by, bz, bx, by, bz) + 2.0 * _bilinear(Mdd, k, ax, ay, az, bx, by, bz)
    Z4 = _bilinear(Mdd, k, bx, by, bz, bx, by, bz)
    dW0, dW1 = W1, 2.0 * W2
    dZ0, dZ1, dZ2, dZ3 = Z1, 2.0 * Z2, 3.0 * Z3, 4.0 * Z4
    # 2 W' Z - W Z' + mh W W'
    work[0] = 2.0 * (dW0 * Z0) - W0 * dZ0 + mh * (W0 * dW0)
    work[1] = 2.0 * (dW0 * Z1 + dW1 * Z0) - (W0 * dZ1 + W1 * dZ0) + mh * (W0 * dW1 + W1 * dW0)
    work[2] = (2.0 * (dW0 * Z2 + dW1 * Z1) - (W0 * dZ2 + W1 * dZ1 + W2 * dZ0)
               + mh * (W1 * dW1 + W2 * dW0))
    work[3] = 2.0 * (dW0 * Z3 + dW1 * Z2) - (W0 * dZ3 + W1 * dZ2 + W2 * dZ1) + mh * (W2 * dW1)
    work[4] = 2.0 * (dW0 * Z4 + dW1 * Z3) - (W1 * dZ3 + W2 * dZ2)
    work[5] = 2.0 * (dW1 * Z4) - W2 * dZ3
    nroot = _interval_roots(work, 5, 0.0, 1.0, chain, b1, b2, roots)
    best_u = _pfl_at(k, w_a, dw, Maa, Ms, Mdd, mh, 0.0)
    best_s = 0.0
    r = _pfl_at(k, w_a, dw, Maa, Ms, Mdd, mh, 1.0)
    if r > best_u:
        best_u, best_s = r, 1.0
    for i in range(nroot):
        s = min(max(roots[i], 0.0), 1.0)
        r = _pfl_at(k, w_a, dw, Maa, Ms, Mdd, mh, s)
        if r > best_u:
            best_u, best_s = r, s
    if not np.isfinite(best_u):
        return best_u, best_s, False
    gmax = -np.inf
    for i in range(CHECK_N):
        gmax = max(gmax, _pfl_at(k, w_a, dw, Maa, Ms, Mdd, mh, i / (CHECK_N - 1.0)))
    if not gmax > best_u + CHECK_TOLERANCE * abs(best_u):
        return best_u, best_s, False
    j = 0
    dv = -np.inf
    for i in range(FALLBACK_N):
        v = _pfl_at(k, w_a, dw, Maa, Ms, Mdd, mh, i / (FALLBACK_N - 1.0))
        if v > dv:
            dv, j = v, i
    step = 1.0 / (FALLBACK_N - 1.0)
    fv, fs = -np.inf, 0.0
    for i in range(257):
        s = min(max(j * step + (-1.0 + i / 128.0) * step, 0.0), 1.0)
        v = _pfl_at(k, w_a, dw, Maa, Ms, Mdd, mh, s)
        if v > fv:
            fv, fs = v, s
    return max(best_u, fv * (1.0 + FALLBACK_INFLATION)), fs, True


# ----------------------------------------------------------------------------- the cycle


@njit(**_OPT)
def _distinct(values, index):
    """Distinct entries of values (first-seen order) and each entry's index; ok=False if too many."""
    out = np.empty(MAX_DISTINCT_MH)
    n = 0
    last = 0
    for p in range(values.shape[0]):
        x = values[p]
        if n > 0 and out[last] == x:
            index[p] = last
            continue
        found = -1
        for j in range(n):
            if out[j] == x:
                found = j
                break
        if found < 0:
            if n == MAX_DISTINCT_MH:
                return out[:0].copy(), False
            out[n] = x
            found = n
            n += 1
        index[p] = found
        last = found
    return out[:n].copy(), True


@njit(**_OPT)
def _geometry(r_a, L, w_a, dw, pts, Dm, amax, C, T, sqrt_m, est):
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
def _solve_pairs(r_a, L, w_a, dw, Maa, Ms, Mdd, pts, C, mh, T, Dm, amax, cull, thr_c, thr_s,
                 stride, work, chain, b1, b2, roots):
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
                u, s, fb = _pair_max(k, L, w_a, dw, Maa, Ms, Mdd, ex, ey, ez, 0.0, 0.0, T,
                                     work, chain, b1, b2, roots)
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
                u, s, fb = _pair_max(k, L, w_a, dw, Maa, Ms, Mdd, ex, ey, ez, C[p], mh[p], T,
                                     work, chain, b1, b2, roots)
                n_fb += fb
                n_exact += 1
                if u > best_c:
                    best_c, ck, cp, cs = u, k, p, s
                    if cull:
                        thr_c = max(thr_c, u * (1.0 - CULL_SLACK))
    return thr_c, thr_s, best_c, ck, cp, cs, best_s, n_fb, n_exact


@njit(**_OPT)
def _pfl_ratio(u, C):
    if C > 0:
        return u / C
    return np.inf if u > 0 else 0.0


@njit(**_OPT)
def cycle(r_a, L, w_a, dw, Maa, Ms, Mdd, pts, C, mh, T, d_min, cull, mh_vals, mh_idx):
    """One cycle. mh_vals/mh_idx: distinct m_H^-1 and each point's column (empty: computed here).

    Returns (status, min_distance, u_comb, seg, point, s, u_ssm, u_pfl, close_u, close_seg,
    close_point, close_s, n_fallback, n_exact); status 1: a point lies on a segment, or an input
    is not finite (use the numpy path);
    status 2: too many distinct m_H^-1 (pass mh_vals/mh_idx).
    """
    S = L.shape[0]
    P = pts.shape[0]
    nan = np.nan
    for p in range(P):  # non-finite inputs: leave them to the numpy path's semantics
        if not (np.isfinite(pts[p, 0]) and np.isfinite(pts[p, 1]) and np.isfinite(pts[p, 2])
                and np.isfinite(C[p]) and np.isfinite(mh[p])):
            return 1, nan, nan, -1, -1, nan, nan, nan, nan, -1, -1, nan, 0, 0
    for k in range(S):
        for i in range(3):
            if not (np.isfinite(r_a[k, i]) and np.isfinite(L[k, i]) and np.isfinite(w_a[k, i])
                    and np.isfinite(dw[k, i])):
                return 1, nan, nan, -1, -1, nan, nan, nan, nan, -1, -1, nan, 0, 0
            for j in range(3):
                if not (np.isfinite(Maa[k, i, j]) and np.isfinite(Ms[k, i, j])
                        and np.isfinite(Mdd[k, i, j])):
                    return 1, nan, nan, -1, -1, nan, nan, nan, nan, -1, -1, nan, 0, 0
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
    n_fb = 0
    n_exact = 0  # pairs maximised exactly (SSM-alone and combined), for benchmarks
    # pure PFL table per (segment, distinct m_H^-1)
    M = mh_vals.shape[0]
    U = np.empty((S, M))
    Us = np.empty((S, M))
    umax = np.full(M, -np.inf)
    for k in range(S):
        for m in range(M):
            u, s, fb = _pfl_max(k, w_a, dw, Maa, Ms, Mdd, mh_vals[m], work, chain, b1, b2, roots)
            U[k, m] = u
            Us[k, m] = s
            n_fb += fb
            umax[m] = max(umax[m], u)
    u_pfl = -np.inf
    for p in range(P):
        u_pfl = max(u_pfl, _pfl_ratio(umax[mh_idx[p]], C[p]))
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
    pick_ub_a, pick_ub_D, pick_ub_k, pick_ub_p = 0.0, 1.0, -1, -1
    pick_d, pick_d_k, pick_d_p = np.inf, -1, -1
    pick_a, pick_a_k, pick_a_p = -np.inf, -1, -1
    pick_e, pick_e_k, pick_e_p = -np.inf, -1, -1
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
                    pick_ub_a, pick_ub_D, pick_ub_k, pick_ub_p = a, D, k, p
                if D < pick_d:
                    pick_d, pick_d_k, pick_d_p = D, k, p
                if a > pick_a:
                    pick_a, pick_a_k, pick_a_p = a, k, p
                if est[k, p] > pick_e:
                    pick_e, pick_e_k, pick_e_p = est[k, p], k, p
    min_d = math.sqrt(min_D)  # sqrt is monotone and correctly rounded: = min of the distances
    best_c, ck, cp, cs = 0.0, -1, -1, nan
    best_s = 0.0
    if not any_cand:
        return 0, min_d, best_c, ck, cp, cs, best_s, u_pfl, close_u, cl_k, cl_p, cl_s, n_fb, n_exact
    # lower bounds of the combined and SSM-alone maxima: exact maxima of the picks
    thr_c = -np.inf
    thr_s = -np.inf
    if cull:
        lower_c = -np.inf
        lower_s = -np.inf
        for i in range(4):
            k = pick_ub_k if i == 0 else (pick_d_k if i == 1 else (pick_a_k if i == 2 else pick_e_k))
            p = pick_ub_p if i == 0 else (pick_d_p if i == 1 else (pick_a_p if i == 2 else pick_e_p))
            if k < 0:
                continue
            ex = pts[p, 0] - r_a[k, 0]
            ey = pts[p, 1] - r_a[k, 1]
            ez = pts[p, 2] - r_a[k, 2]
            u, s, fb = _pair_max(k, L, w_a, dw, Maa, Ms, Mdd, ex, ey, ez, C[p], mh[p], T,
                                 work, chain, b1, b2, roots)
            lower_c = max(lower_c, u)
            u, s, fb = _pair_max(k, L, w_a, dw, Maa, Ms, Mdd, ex, ey, ez, 0.0, 0.0, T,
                                 work, chain, b1, b2, roots)
            lower_s = max(lower_s, u)
        if lower_c > 0:
            thr_c = lower_c * (1.0 - CULL_SLACK)
        if lower_s > 0:
            thr_s = lower_s * (1.0 - CULL_SLACK)
    # pass 2: exact maxima of the pairs that can reach the threshold (raised as we go). With
    # culling, a scouting pass over every SCOUT_STRIDE-th point first raises the thresholds
    # (its values are true maxima of real pairs, so true lower bounds); the full pass then
    # decides every pair, in row-major order, so ties bind as in the numpy path.
    if cull:
        res = _solve_pairs(r_a, L, w_a, dw, Maa, Ms, Mdd, pts, C, mh, T, Dm, amax, True,
                           thr_c, thr_s, SCOUT_STRIDE, work, chain, b1, b2, roots)
        thr_c, thr_s = res[0], res[1]
    res = _solve_pairs(r_a, L, w_a, dw, Maa, Ms, Mdd, pts, C, mh, T, Dm, amax, cull,
                       thr_c, thr_s, 1, work, chain, b1, b2, roots)
    best_c, ck, cp, cs, best_s = res[2], res[3], res[4], res[5], res[6]
    n_fb += res[7]
    n_exact += res[8]
    return 0, min_d, best_c, ck, cp, cs, best_s, u_pfl, close_u, cl_k, cl_p, cl_s, n_fb, n_exact


# ----------------------------------------------------------------------------- per-cycle setup


@njit(**_OPT)
def segment_arrays(r_a, r_b, J_a, J_b, B_inv, qd, rigidity_tolerance):
    """terms.segment_terms without numpy overhead: (L, w_a, dw, M_aa, M_s, M_dd, bad), bad the
    first segment failing the rigidity check (J_b - J_a)^T L = 0 (terms.check_rigid), or -1."""
    S = r_a.shape[0]
    n = qd.shape[0]
    L = np.empty((S, 3))
    w_a = np.empty((S, 3))
    dw = np.empty((S, 3))
    Maa = np.empty((S, 3, 3))
    Mad = np.empty((S, 3, 3))
    Mdd = np.empty((S, 3, 3))
    Ms = np.empty((S, 3, 3))
    dJ = np.empty((3, n))
    JaB = np.empty((3, n))
    dJB = np.empty((3, n))
    bad = -1
    for k in range(S):
        for i in range(3):
            L[k, i] = r_b[k, i] - r_a[k, i]
            wa = 0.0
            wd = 0.0
            for j in range(n):
                dJ[i, j] = J_b[k, i, j] - J_a[k, i, j]
                wa += J_a[k, i, j] * qd[j]
                wd += dJ[i, j] * qd[j]
            w_a[k, i] = wa
            dw[k, i] = wd
        for i in range(3):
            for j in range(n):
                xa = 0.0
                xd = 0.0
                for m in range(n):
                    xa += J_a[k, i, m] * B_inv[m, j]
                    xd += dJ[i, m] * B_inv[m, j]
                JaB[i, j] = xa
                dJB[i, j] = xd
        for i in range(3):
            for j in range(3):
                aa = 0.0
                ad = 0.0
                dd = 0.0
                for m in range(n):
                    aa += JaB[i, m] * J_a[k, j, m]
                    ad += JaB[i, m] * dJ[j, m]
                    dd += dJB[i, m] * dJ[j, m]
                Maa[k, i, j] = aa
                Mad[k, i, j] = ad
                Mdd[k, i, j] = dd
        for i in range(3):
            for j in range(3):
                Ms[k, i, j] = Mad[k, i, j] + Mad[k, j, i]
        res2 = 0.0
        fro2 = 0.0
        for j in range(n):
            r = dJ[0, j] * L[k, 0] + dJ[1, j] * L[k, 1] + dJ[2, j] * L[k, 2]
            res2 += r * r
            for i in range(3):
                fro2 += dJ[i, j] * dJ[i, j]
        scale = math.sqrt(L[k, 0] ** 2 + L[k, 1] ** 2 + L[k, 2] ** 2) * (math.sqrt(fro2) + 1e-12)
        if bad < 0 and math.sqrt(res2) > rigidity_tolerance * scale + 1e-12:
            bad = k
    return L, w_a, dw, Maa, Mad, Ms, Mdd, bad


@njit(**_OPT)
def binding_speeds(r_a, L, w_a, dw, Maa, Ms, Mdd, k, px, py, pz, C, mh, T, s, pfl):
    """engine.binding_speeds: (v, allowed) [m/s] at the binding pair."""
    w0 = w_a[k, 0] + s * dw[k, 0]
    w1 = w_a[k, 1] + s * dw[k, 1]
    w2 = w_a[k, 2] + s * dw[k, 2]
    M = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            M[i, j] = Maa[k, i, j] + s * (Ms[k, i, j] + s * Mdd[k, i, j])
    if pfl:
        speed = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
        if speed == 0:
            return 0.0, np.nan
        u0, u1, u2 = w0 / speed, w1 / speed, w2 / speed
        return speed, C * math.sqrt(max(_form(M, u0, u1, u2) + mh, 0.0))
    e0 = px - (r_a[k, 0] + s * L[k, 0])
    e1 = py - (r_a[k, 1] + s * L[k, 1])
    e2 = pz - (r_a[k, 2] + s * L[k, 2])
    d = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    if d == 0:
        nl = math.sqrt(L[k, 0] ** 2 + L[k, 1] ** 2 + L[k, 2] ** 2)
        if nl > 0:
            n0, n1, n2 = L[k, 0] / nl, L[k, 1] / nl, L[k, 2] / nl
        else:
            n0, n1, n2 = 0.0, 0.0, 0.0
        v = abs(n0 * w0 + n1 * w1 + n2 * w2)
        return v, C * math.sqrt(max(_form(M, n0, n1, n2) + mh, 0.0))
    n0, n1, n2 = e0 / d, e1 / d, e2 / d
    v = n0 * w0 + n1 * w1 + n2 * w2
    return v, d / T + C * math.sqrt(max(_form(M, n0, n1, n2) + mh, 0.0))


@njit(**_OPT)
def _form(M, x0, x1, x2):
    return (x0 * (M[0, 0] * x0 + M[0, 1] * x1 + M[0, 2] * x2)
            + x1 * (M[1, 0] * x0 + M[1, 1] * x1 + M[1, 2] * x2)
            + x2 * (M[2, 0] * x0 + M[2, 1] * x1 + M[2, 2] * x2))


def warm_up() -> None:
    """Compile (or load from the cache) every entry point on a tiny cycle, so that a numba
    problem (no usable cache directory, broken LLVM) shows here, before any real cycle."""
    S, n, P = 1, 2, 2
    r_a = np.zeros((S, 3))
    r_b = np.array([[0.1, 0.0, 0.0]])
    J = np.zeros((S, 3, n))
    J[0, 1, 0] = 1.0
    L, w_a, dw, Maa, Mad, Ms, Mdd, bad = segment_arrays(r_a, r_b, J, J.copy(), np.eye(n),
                                                        np.ones(n), 1e-6)
    pts = np.array([[0.05, 0.5, 0.0], [0.2, 0.3, 0.1]])
    C = np.ones(P)
    mh = np.zeros(P)
    for cull in (True, False):
        cycle(r_a, L, w_a, dw, Maa, Ms, Mdd, pts, C, mh, 0.25, 0.05, cull, np.zeros(0),
              np.zeros(0, dtype=np.int64))
    cycle(r_a, L, w_a, dw, Maa, Ms, Mdd, pts, C, mh, 0.25, 0.05, True, np.zeros(1),
          np.zeros(P, dtype=np.int64))
    binding_speeds(r_a, L, w_a, dw, Maa, Ms, Mdd, 0, 0.05, 0.5, 0.0, 1.0, 0.0, 0.25, 0.5, False)
