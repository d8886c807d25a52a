"""Compiled piecewise upper bound of one pair's combined ratio (numba), for culling.

On each of PIECES equal pieces of s in [0, 1] the ratio alpha / (D/T + C sqrt(Q)) is at most
max(alpha) / (min(D)/T + C sqrt(min(Q))): alpha(s) = e(s) . w(s) and D(s) = |e(s)|^2 are exact
quadratics in s (max and min in closed form), Q(s) = e(s)^T M(s) e(s) + m_H^-1 D(s) an exact
quartic (_kernel_pfl.q_coefficients, as the line bound's floor), bounded below on a piece by its Taylor
quadratic about the piece's start minus the cubic and quartic terms in magnitude. The pieces
decouple numerator and denominator over 1/PIECES of the segment only, so the bound is far
tighter than the whole-segment line bound; rounding slack is added on the safe side (the
exact maximum evaluates these quantities directly, in another order).

A pair whose bound is below the cull threshold (a proven lower bound of the cycle's maximum,
times 1 - CULL_SLACK) cannot bind, so skipping its exact maximisation changes no result.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ._kernel_pfl import q_coefficients
from ._kernel_poly import _OPT

PIECES = 8
#: Halvings of a piece whose bound reaches the threshold (refined_bound).
REFINE_LEVELS = 4
#: Relative slack of the quadratics (alpha, D) and the quartic Q against their direct
#: evaluation [-]: far above the rounding of either evaluation order.
SLACK_QUADRATIC = 1e-12
SLACK_QUARTIC = 1e-9
#: Final inflation of the bound [-] (the exact path's fallback inflates by 1e-9; the cull
#: threshold is lowered by CULL_SLACK = 1e-6, so this costs nothing).
INFLATION = 1e-9


@njit(**_OPT)
def _quad_max(a0: float, a1: float, a2: float, lo: float, hi: float) -> float:
    """max of a0 + a1 s + a2 s^2 over s in [lo, hi]."""
    m = max(a0 + lo * (a1 + lo * a2), a0 + hi * (a1 + hi * a2))
    if a2 < 0.0:
        v = -a1 / (2.0 * a2)
        if v > lo and v < hi:
            m = max(m, a0 + v * (a1 + v * a2))
    return m


@njit(**_OPT)
def _quad_min(a0: float, a1: float, a2: float, lo: float, hi: float) -> float:
    """min of a0 + a1 s + a2 s^2 over s in [lo, hi]."""
    return -_quad_max(-a0, -a1, -a2, lo, hi)


@njit(**_OPT)
def _pair_coefficients(
    k: int,
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    tab: NDArray[np.float64],
    e0x: float,
    e0y: float,
    e0z: float,
    mh: float,
) -> NDArray[np.float64]:
    """alpha's (0-2), D's (3-5) and Q's (6-10) coefficients in s, and their slacks (11-13)."""
    Lx, Ly, Lz = L[k, 0], L[k, 1], L[k, 2]
    wx, wy, wz = w_a[k, 0], w_a[k, 1], w_a[k, 2]
    dx, dy, dz = dw[k, 0], dw[k, 1], dw[k, 2]
    a0 = e0x * wx + e0y * wy + e0z * wz
    a1 = (e0x * dx + e0y * dy + e0z * dz) - (Lx * wx + Ly * wy + Lz * wz)
    a2 = -(Lx * dx + Ly * dy + Lz * dz)
    d0 = e0x * e0x + e0y * e0y + e0z * e0z
    d1 = -2.0 * (e0x * Lx + e0y * Ly + e0z * Lz)
    d2 = Lx * Lx + Ly * Ly + Lz * Lz
    c0, c1, c2, c3, c4 = q_coefficients(tab, k, e0x, e0y, e0z, mh, d0, d1, d2)
    # magnitudes that bound every term of the direct evaluations for s in [0, 1]
    E = math.sqrt(d0) + math.sqrt(d2)
    W = math.sqrt(wx * wx + wy * wy + wz * wz) + math.sqrt(dx * dx + dy * dy + dz * dz)
    M = 0.0
    for i in range(18):
        M += abs(tab[k, i])
    out = np.empty(14)
    out[0], out[1], out[2], out[3], out[4], out[5] = a0, a1, a2, d0, d1, d2
    out[6], out[7], out[8], out[9], out[10] = c0, c1, c2, c3, c4
    out[11] = SLACK_QUADRATIC * (abs(a0) + abs(a1) + abs(a2) + E * W)
    out[12] = SLACK_QUADRATIC * (abs(d0) + abs(d1) + abs(d2) + E * E)
    out[13] = SLACK_QUARTIC * (abs(c0) + abs(c1) + abs(c2) + abs(c3) + abs(c4) + E * E * (M + abs(mh)))
    return out


@njit(**_OPT)
def _piece(cf: NDArray[np.float64], lo: float, h: float, C: float, T: float) -> float:
    """The bound on the piece [lo, lo + h] (before INFLATION); 0 where alpha <= 0 on it, inf
    where its denominator bound is 0."""
    a_max = _quad_max(cf[0], cf[1], cf[2], lo, lo + h) + cf[11]
    if not a_max > 0.0:
        return 0.0  # the ratio is <= 0 on this piece
    d_min = max(_quad_min(cf[3], cf[4], cf[5], lo, lo + h) - cf[12], 0.0)
    c0, c1, c2, c3, c4 = cf[6], cf[7], cf[8], cf[9], cf[10]
    q0 = c0 + lo * (c1 + lo * (c2 + lo * (c3 + lo * c4)))
    q1 = c1 + lo * (2.0 * c2 + lo * (3.0 * c3 + lo * 4.0 * c4))
    q2 = c2 + lo * (3.0 * c3 + lo * 6.0 * c4)
    q3 = c3 + lo * 4.0 * c4
    q_min = _quad_min(q0, q1, q2, 0.0, h) - abs(q3) * h * h * h - abs(c4) * h * h * h * h - cf[13]
    q_min = max(q_min, 0.0)
    den = d_min / T + C * math.sqrt(q_min) * (1.0 - 1e-12)
    if not den > 0.0:
        return np.inf
    return a_max / den


@njit(**_OPT)
def piece_bound(
    k: int,
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    tab: NDArray[np.float64],
    e0x: float,
    e0y: float,
    e0z: float,
    C: float,
    mh: float,
    T: float,
) -> float:
    """An upper bound of the pair's combined ratio over s in [0, 1] on the PIECES pieces alone
    (refined_bound with no threshold: a piece is refined only while its bound is inf, i.e. its
    denominator bound 0). tab: _kernel_pfl._segment_table of the cycle."""
    return refined_bound(k, L, w_a, dw, tab, e0x, e0y, e0z, C, mh, T, np.inf)


@njit(**_OPT)
def refined_bound(
    k: int,
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    tab: NDArray[np.float64],
    e0x: float,
    e0y: float,
    e0z: float,
    C: float,
    mh: float,
    T: float,
    thr: float,
) -> float:
    """An upper bound of the pair's combined ratio, made tight where it matters: the PIECES
    pieces of s, and each piece whose bound reaches thr cut in halves, down
    to pieces of 1 / (PIECES 2^REFINE_LEVELS). Returns at the first finest piece that still
    reaches thr (the pair needs its exact maximum), else the largest bound of the pieces."""
    cf = _pair_coefficients(k, L, w_a, dw, tab, e0x, e0y, e0z, mh)
    lo_stack = np.empty(REFINE_LEVELS * 2 + PIECES)
    level_stack = np.empty(REFINE_LEVELS * 2 + PIECES, dtype=np.int64)
    n = 0
    best = 0.0
    h0 = 1.0 / PIECES
    for i in range(PIECES - 1, -1, -1):  # stacked so that s is visited in increasing order
        lo_stack[n], level_stack[n] = i * h0, 0
        n += 1
    while n > 0:
        n -= 1
        lo, level = lo_stack[n], level_stack[n]
        h = h0 / (1 << level)
        g = _piece(cf, lo, h, C, T) * (1.0 + INFLATION)
        if g >= thr and level < REFINE_LEVELS:
            lo_stack[n], level_stack[n] = lo + 0.5 * h, level + 1
            lo_stack[n + 1], level_stack[n + 1] = lo, level + 1
            n += 2
            continue
        if g >= thr:
            return g
        if g > best:
            best = g
    return best
