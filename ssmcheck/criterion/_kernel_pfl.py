"""Compiled pure PFL per segment (as pfl.py) and the per-segment table of the Q lower bound used
by culling (numba). Same array conventions as _kernel_pair.py.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ._kernel_pair import CHECK_N, CHECK_TOLERANCE, FALLBACK_INFLATION, FALLBACK_N, _bilinear, _quadratic_min
from ._kernel_poly import _OPT, _interval_roots


@njit(**_OPT)
def _segment_table(
    L: NDArray[np.float64], Maa: NDArray[np.float64], Ms: NDArray[np.float64], Mdd: NDArray[np.float64]
) -> NDArray[np.float64]:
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
                tab[k, 18 + 3 * m + i] = (
                    (M[k, i, 0] + M[k, 0, i]) * L[k, 0]
                    + (M[k, i, 1] + M[k, 1, i]) * L[k, 1]
                    + (M[k, i, 2] + M[k, 2, i]) * L[k, 2]
                )
            tab[k, 27 + m] = _bilinear(M, k, L[k, 0], L[k, 1], L[k, 2], L[k, 0], L[k, 1], L[k, 2])
    return tab


@njit(**_OPT)
def _sym_form(tab: NDArray[np.float64], k: int, o: int, x: float, y: float, z: float) -> float:
    return (
        tab[k, o] * x * x
        + tab[k, o + 1] * y * y
        + tab[k, o + 2] * z * z
        + tab[k, o + 3] * x * y
        + tab[k, o + 4] * x * z
        + tab[k, o + 5] * y * z
    )


@njit(**_OPT)
def q_coefficients(
    tab: NDArray[np.float64],
    k: int,
    e0x: float,
    e0y: float,
    e0z: float,
    mh: float,
    d0: float,
    d1: float,
    d2: float,
) -> tuple[float, float, float, float, float]:
    """Coefficients c0..c4 of Q(s) = e(s)^T M(s) e(s) + m_H^-1 D(s), e(s) = e0 - s L,
    M(s) = M_aa + s M_s + s^2 M_dd, from the per-segment table; D(s) = d0 + d1 s + d2 s^2."""
    c0 = _sym_form(tab, k, 0, e0x, e0y, e0z) + mh * d0
    c1 = (
        _sym_form(tab, k, 6, e0x, e0y, e0z)
        - (tab[k, 18] * e0x + tab[k, 19] * e0y + tab[k, 20] * e0z)
        + mh * d1
    )
    c2 = (
        tab[k, 27]
        - (tab[k, 21] * e0x + tab[k, 22] * e0y + tab[k, 23] * e0z)
        + _sym_form(tab, k, 12, e0x, e0y, e0z)
        + mh * d2
    )
    c3 = tab[k, 28] - (tab[k, 24] * e0x + tab[k, 25] * e0y + tab[k, 26] * e0z)
    c4 = tab[k, 29]
    return c0, c1, c2, c3, c4


@njit(**_OPT)
def _pfl_floor_t(
    tab: NDArray[np.float64],
    k: int,
    L: NDArray[np.float64],
    e0x: float,
    e0y: float,
    e0z: float,
    C: float,
    mh: float,
) -> float:
    """_pfl_floor from the per-segment table (same coefficients, fewer operations)."""
    Lx, Ly, Lz = L[k, 0], L[k, 1], L[k, 2]
    d0 = e0x * e0x + e0y * e0y + e0z * e0z
    d1 = -2.0 * (e0x * Lx + e0y * Ly + e0z * Lz)
    d2 = Lx * Lx + Ly * Ly + Lz * Lz
    c0, c1, c2, c3, c4 = q_coefficients(tab, k, e0x, e0y, e0z, mh, d0, d1, d2)
    q_min = _quadratic_min(c0, c1, c2) - abs(c3) - abs(c4)
    q_min -= 1e-9 * (abs(c0) + abs(c1) + abs(c2) + abs(c3) + abs(c4))
    if q_min < 0.0:
        q_min = 0.0
    return C * math.sqrt(q_min) * (1.0 - 1e-12)


# ----------------------------------------------------------------------------- pure PFL


@njit(**_OPT)
def _pfl_at(
    k: int,
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    Maa: NDArray[np.float64],
    Ms: NDArray[np.float64],
    Mdd: NDArray[np.float64],
    mh: float,
    s: float,
) -> float:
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
def _pfl_max(
    k: int,
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    Maa: NDArray[np.float64],
    Ms: NDArray[np.float64],
    Mdd: NDArray[np.float64],
    mh: float,
    work: NDArray[np.float64],
    chain: NDArray[np.float64],
    b1: NDArray[np.float64],
    b2: NDArray[np.float64],
    roots: NDArray[np.float64],
) -> tuple[float, float, bool]:
    """pfl.maximize_pfl for one (segment, m_H^-1): (U_max, s_star, fell_back)."""
    ax, ay, az = w_a[k, 0], w_a[k, 1], w_a[k, 2]
    bx, by, bz = dw[k, 0], dw[k, 1], dw[k, 2]
    W0 = ax * ax + ay * ay + az * az
    W1 = 2.0 * (ax * bx + ay * by + az * bz)
    W2 = bx * bx + by * by + bz * bz
    Z0 = _bilinear(Maa, k, ax, ay, az, ax, ay, az)
    Z1 = 2.0 * _bilinear(Maa, k, ax, ay, az, bx, by, bz) + _bilinear(Ms, k, ax, ay, az, ax, ay, az)
    Z2 = (
        _bilinear(Maa, k, bx, by, bz, bx, by, bz)
        + 2.0 * _bilinear(Ms, k, ax, ay, az, bx, by, bz)
        + _bilinear(Mdd, k, ax, ay, az, ax, ay, az)
    )
    Z3 = _bilinear(Ms, k, bx, by, bz, bx, by, bz) + 2.0 * _bilinear(Mdd, k, ax, ay, az, bx, by, bz)
    Z4 = _bilinear(Mdd, k, bx, by, bz, bx, by, bz)
    dW0, dW1 = W1, 2.0 * W2
    dZ0, dZ1, dZ2, dZ3 = Z1, 2.0 * Z2, 3.0 * Z3, 4.0 * Z4
    # 2 W' Z - W Z' + mh W W'
    work[0] = 2.0 * (dW0 * Z0) - W0 * dZ0 + mh * (W0 * dW0)
    work[1] = 2.0 * (dW0 * Z1 + dW1 * Z0) - (W0 * dZ1 + W1 * dZ0) + mh * (W0 * dW1 + W1 * dW0)
    work[2] = 2.0 * (dW0 * Z2 + dW1 * Z1) - (W0 * dZ2 + W1 * dZ1 + W2 * dZ0) + mh * (W1 * dW1 + W2 * dW0)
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
