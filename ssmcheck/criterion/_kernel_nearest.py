"""Compiled nearest human point to one robot point (numba): the tool metric's search, one pass
over the cloud instead of numpy temporaries of its size every cycle; numpy settles the few
candidates, so the answer is numpy's to the bit."""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ._kernel_poly import _OPT

#: Relative width of the band of near-minimal distances handed back to numpy [-]: far wider
#: than the few ulps by which two summation orders of three squares can differ.
TIE_BAND = 1e-12


@njit(**_OPT)
def point_distance(pts: NDArray[np.float64], p: int, x: float, y: float, z: float) -> float:
    """|pts[p] - (x, y, z)| [m], the compiled search's own expression (every search over a
    cloud uses this one, so the same point gives the same double)."""
    dx = pts[p, 0] - x
    dy = pts[p, 1] - y
    dz = pts[p, 2] - z
    return math.sqrt(dx * dx + dy * dy + dz * dz)


@njit(**_OPT)
def band_limit(best: float) -> float:
    """The largest distance [m] within TIE_BAND of the smallest, best [m]."""
    return best * (1.0 + TIE_BAND) + 1e-300


@njit(**_OPT)
def indices_within(d: NDArray[np.float64], limit: float) -> NDArray[np.int64]:
    """The positions i (ascending) with d[i] <= limit [m]."""
    n = 0
    for i in range(d.shape[0]):
        n += d[i] <= limit
    out = np.empty(n, dtype=np.int64)
    n = 0
    for i in range(d.shape[0]):
        if d[i] <= limit:
            out[n] = i
            n += 1
    return out


@njit(**_OPT)
def nearest_candidates(pts: NDArray[np.float64], x: float, y: float, z: float) -> NDArray[np.int64]:
    """Indices (ascending) of the points whose distance to (x, y, z) is within TIE_BAND of the
    smallest; empty without points or when a distance is not finite (numpy decides then).

    The compiled sum may differ from numpy's einsum in the last bits, so the caller takes the
    exact distances of these few candidates from numpy: index and distance are numpy's.
    """
    P = pts.shape[0]
    d = np.empty(P)
    best = math.inf
    for p in range(P):
        d[p] = point_distance(pts, p, x, y, z)
        if not math.isfinite(d[p]):
            return np.zeros(0, dtype=np.int64)
        if d[p] < best:
            best = d[p]
    return indices_within(d, band_limit(best))
