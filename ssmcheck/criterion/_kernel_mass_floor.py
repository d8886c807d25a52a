"""Compiled (numba) floor of a segment's inverse mass along its length, and the cell bound of the
combined ratio it gives (_kernel_cells.cycle_cells).

Q(s) = e^T M(s) e + m_H^-1 |e|^2 with M(s) = M_aa + s M_s + s^2 M_dd, so for every unit x
Q(s) >= (lam + m_H^-1) D(s) when lam <= min over s in [0, 1] of lambda_min(M(s)). A cell whose
points all have C >= C_min and m_H^-1 >= m_min then bounds the combined ratio of every pair by
T A / (D_low + T C_min sqrt((lam + m_min) D_low)): the PFL term enters the cell test.

lam is certified, never estimated (docs/method.md §5, "The segment's mass floor"):
- at N + 1 nodes s_i = i / N, a lower bound of lambda_min(M(s_i)) proved by Sylvester's
  criterion: M(s_i) - l I positive definite (its leading minors above their rounding bounds)
  means lambda_min(M(s_i)) > l. l comes from Newton's method on det(M - l I) from below
  (from the larger of det / sigma_2 and Wolkowicz-Styan's bound), backed off, and only then
  proved;
- between nodes: for a unit x, f(s) = x^T M(s) x is a quadratic in s, its second coefficient
  x^T M_dd x <= g (Gershgorin's bound of M_dd's largest eigenvalue), so f is at least the line
  through its node values less g h^2 / 4 (h = 1 / N);
- minus 1e-12 of the entries' sizes, which covers the rounding of M(s)'s entries here and of
  Q wherever the kernel evaluates it (at most a few 1e-16 of |e|^2 times the same sizes).
A segment whose lam cannot be proved positive gets -inf: its cells keep the bound without PFL.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ._kernel_poly import _OPT

#: Intervals of s between the nodes where lambda_min is proved [-]: the curvature term
#: g / (4 N^2) costs 0.4 % of the floor at N = 8 on the 6-axis test cells.
MASS_FLOOR_INTERVALS = 8
#: Rounding bound of a minor, relative to the sum of the magnitudes of its terms [-]: far above
#: the few units of 1.1e-16 that two or three products and sums can lose.
_MINOR_ROUNDING = 1e-13
#: Absolute margin of lam, relative to the sum of |entries| of M_aa, M_s and M_dd [-].
_ENTRY_MARGIN = 1e-12
#: Newton's steps at most (each near a double eigenvalue halves the gap; it stops sooner).
_NEWTON_STEPS = 12
#: Relative deflation of the cell's combined denominator [-], as the cell bounds' own margin.
_CELL_MARGIN = 1e-9


@njit(**_OPT)
def _positive_definite(a: float, b: float, c: float, d: float, e: float, f: float) -> bool:
    """True when [[a, d, e], [d, b, f], [e, f, c]] is proved positive definite (Sylvester's
    criterion, each leading minor above the rounding bound of its computed value)."""
    if not a > 0.0:
        return False
    ab, dd = a * b, d * d
    if not ab - dd > _MINOR_ROUNDING * (abs(ab) + dd):
        return False
    t1 = a * (b * c - f * f)
    t2 = d * (d * c - f * e)
    t3 = e * (d * f - b * e)
    size = (
        abs(a) * (abs(b * c) + f * f)
        + abs(d) * (abs(d * c) + abs(f * e))
        + abs(e) * (abs(d * f) + abs(b * e))
    )
    return t1 - t2 + t3 > _MINOR_ROUNDING * size


@njit(**_OPT)
def _lambda_min_floor(a: float, b: float, c: float, d: float, e: float, f: float) -> float:
    """A proved lower bound of the smallest eigenvalue of the symmetric [[a, d, e], [d, b, f],
    [e, f, c]]; -inf when it is not proved positive definite."""
    if not _positive_definite(a, b, c, d, e, f):
        return -np.inf
    s1 = a + b + c
    s2 = a * b - d * d + a * c - e * e + b * c - f * f
    s3 = a * (b * c - f * f) - d * (d * c - f * e) + e * (d * f - b * e)
    # two lower bounds (exact arithmetic), each tight where the other is weak: det / sigma_2
    # (eigenvalues spread: lambda_1 lambda_2 <= sigma_2) and Wolkowicz-Styan's mean - sqrt(2)
    # std (eigenvalues clustered)
    first = s3 / s2 if s2 > 0.0 else 0.0
    mean = s1 / 3.0
    square = (a * a + b * b + c * c + 2.0 * (d * d + e * e + f * f)) / 3.0
    start = max(first, mean - math.sqrt(2.0 * max(square - mean * mean, 0.0)), 0.0)
    lam = start
    # p(l) = s3 - s2 l + s1 l^2 - l^3 is convex and decreasing on [0, lambda_min]: Newton's
    # iterates from below rise towards lambda_min without passing it (in exact arithmetic)
    for _ in range(_NEWTON_STEPS):
        p = s3 - lam * (s2 - lam * (s1 - lam))
        dp = -s2 + lam * (2.0 * s1 - 3.0 * lam)
        if not dp < 0.0:
            break
        step = p / dp
        lam -= step
        if not abs(step) > 1e-9 * lam:
            break
    lam = max(lam, start)  # rounding can turn a step near a cluster of eigenvalues backwards
    # Newton's estimate backed off further while the proof fails (the shifted matrix's minors
    # shrink with the gap to lambda_min, below their rounding bounds when it is tiny), then
    # the start
    for guess in (
        lam * (1.0 - 1e-6),
        lam * (1.0 - 1e-4),
        lam * (1.0 - 1e-3),
        lam * (1.0 - 1e-2),
        start * (1.0 - 1e-6),
    ):
        if guess > 0.0 and _positive_definite(a - guess, b - guess, c - guess, d, e, f):
            return guess
    return 0.0  # positive definite, proved: 0 is a floor


@njit(**_OPT)
def _entry(
    Maa: NDArray[np.float64],
    Ms: NDArray[np.float64],
    Mdd: NDArray[np.float64],
    k: int,
    i: int,
    j: int,
    s: float,
) -> float:
    """Entry (i, j) of the symmetric part of M(s) = M_aa + s M_s + s^2 M_dd of segment k."""
    mij = Maa[k, i, j] + s * (Ms[k, i, j] + s * Mdd[k, i, j])
    if i == j:
        return mij
    return 0.5 * (mij + Maa[k, j, i] + s * (Ms[k, j, i] + s * Mdd[k, j, i]))


@njit(**_OPT)
def segment_mass_floors(
    Maa: NDArray[np.float64], Ms: NDArray[np.float64], Mdd: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Per segment (S,): lam [1/kg], a proved lower bound of lambda_min(M(s)) for every s in
    [0, 1] (the module's docstring), or -inf when none positive is proved."""
    S = Maa.shape[0]
    N = MASS_FLOOR_INTERVALS
    out = np.empty(S)
    for k in range(S):
        size = 0.0
        for i in range(3):
            for j in range(3):
                size += abs(Maa[k, i, j]) + abs(Ms[k, i, j]) + abs(Mdd[k, i, j])
        curvature = 0.0  # Gershgorin: lambda_max of M_dd's symmetric part
        for i in range(3):
            row = Mdd[k, i, i]
            for j in range(3):
                if j != i:
                    row += 0.5 * abs(Mdd[k, i, j] + Mdd[k, j, i])
            curvature = max(curvature, row)
        lam = np.inf
        for n in range(N + 1):
            s = n / N
            node = _lambda_min_floor(
                _entry(Maa, Ms, Mdd, k, 0, 0, s),
                _entry(Maa, Ms, Mdd, k, 1, 1, s),
                _entry(Maa, Ms, Mdd, k, 2, 2, s),
                _entry(Maa, Ms, Mdd, k, 0, 1, s),
                _entry(Maa, Ms, Mdd, k, 0, 2, s),
                _entry(Maa, Ms, Mdd, k, 1, 2, s),
            )
            lam = min(lam, node)
        lam -= curvature * (1.0 + 1e-9) / (4.0 * N * N) + _ENTRY_MARGIN * size
        out[k] = lam if lam > 0.0 else -np.inf
    return out


@njit(**_OPT)
def cell_regions(
    C: NDArray[np.float64],
    mh: NDArray[np.float64],
    mh_idx: NDArray[np.int64],
    n_groups: int,
    order: NDArray[np.int64],
    starts: NDArray[np.int64],
) -> tuple[bool, NDArray[np.float64], NDArray[np.float64]]:
    """What the cell kernel needs of the points' regions, once per cloud: (every C and m_H^-1
    finite; per cell (G, 2) the smallest C [-] and m_H^-1 [1/kg] of its points; per m_H^-1
    group (n_groups,) the smallest C of its points, mh_idx giving each point's group)."""
    G = starts.shape[0] - 1
    minima = np.empty((G, 2))
    group_c_min = np.full(n_groups, np.inf)
    finite = True
    for g in range(G):
        c_min, m_min = np.inf, np.inf
        for j in range(starts[g], starts[g + 1]):
            p = order[j]
            c, m = C[p], mh[p]
            finite &= (c - c == 0.0) and (m - m == 0.0)
            c_min = min(c_min, c)
            m_min = min(m_min, m)
            group_c_min[mh_idx[p]] = min(group_c_min[mh_idx[p]], c)
        minima[g, 0], minima[g, 1] = c_min, m_min
    return finite, minima, group_c_min


@njit(**_OPT)
def combined_pair_low(D: float, lam: float, C: float, mh: float, T: float) -> float:
    """D + T C sqrt((lam + m_H^-1) D) [m^2], deflated: a lower bound of D(s) + T C sqrt(Q(s))
    of one pair (D its squared distance to the segment); D where no PFL floor holds."""
    floor = lam + mh
    if D > 0.0 and floor > 0.0 and C > 0.0:
        return (D + T * C * math.sqrt(floor * D)) * (1.0 - _CELL_MARGIN)
    return D


@njit(**_OPT)
def combined_cell_low(
    Dlow: NDArray[np.float64],
    lam: NDArray[np.float64],
    minima: NDArray[np.float64],
    T: float,
) -> NDArray[np.float64]:
    """Per (segment, cell): D_low + T C_min sqrt((lam + m_min) D_low) [m^2], deflated, a lower
    bound of D(s) + T C sqrt(Q(s)) of every pair of the cell; D_low where no PFL floor holds."""
    S, G = Dlow.shape
    out = np.empty((S, G))
    for k in range(S):
        for g in range(G):
            out[k, g] = combined_pair_low(Dlow[k, g], lam[k], minima[g, 0], minima[g, 1], T)
    return out
