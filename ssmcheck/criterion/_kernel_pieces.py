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
    """An upper bound of the pair's combined ratio over s in [0, 1] (inf when a piece's
    denominator bound is 0). tab: _kernel_pfl._segment_table of the cycle."""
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
    slack_a = SLACK_QUADRATIC * (abs(a0) + abs(a1) + abs(a2) + E * W)
    slack_d = SLACK_QUADRATIC * (abs(d0) + abs(d1) + abs(d2) + E * E)
    slack_q = SLACK_QUARTIC * (abs(c0) + abs(c1) + abs(c2) + abs(c3) + abs(c4) + E * E * (M + abs(mh)))
    best = 0.0
    h = 1.0 / PIECES
    for i in range(PIECES):
        lo = i * h
        hi = lo + h
        a_max = _quad_max(a0, a1, a2, lo, hi) + slack_a
        if not a_max > 0.0:
            continue  # the ratio is <= 0 on this piece
        d_min = max(_quad_min(d0, d1, d2, lo, hi) - slack_d, 0.0)
        q0 = c0 + lo * (c1 + lo * (c2 + lo * (c3 + lo * c4)))
        q1 = c1 + lo * (2.0 * c2 + lo * (3.0 * c3 + lo * 4.0 * c4))
        q2 = c2 + lo * (3.0 * c3 + lo * 6.0 * c4)
        q3 = c3 + lo * 4.0 * c4
        q_min = _quad_min(q0, q1, q2, 0.0, h) - abs(q3) * h * h * h - abs(c4) * h * h * h * h - slack_q
        q_min = max(q_min, 0.0)
        den = d_min / T + C * math.sqrt(q_min) * (1.0 - 1e-12)
        if not den > 0.0:
            return np.inf
        g = a_max / den
        if g > best:
            best = g
    return best * (1.0 + INFLATION)
