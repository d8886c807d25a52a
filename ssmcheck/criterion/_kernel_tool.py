"""Compiled helpers of tool_nearest.py (numba): the tool metric's nearest-point search limited to
the points that can still be nearest since an anchor position of the tool.

Distances come from _kernel_nearest.point_distance, nearest_candidates' own expression (so the same
doubles), and the candidates within TIE_BAND of the smallest come back in the same ascending
order: over a subset that holds every such point, subset_candidates returns exactly what
nearest_candidates returns over the whole cloud.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ._kernel_nearest import band_limit, indices_within, point_distance
from ._kernel_poly import _OPT


@njit(**_OPT)
def anchor_subset(
    pts: NDArray[np.float64], x: float, y: float, z: float, reach: float
) -> tuple[NDArray[np.int64], float, float]:
    """(indices (ascending) of the points within reach [m] of the smallest distance to (x, y,
    z), that smallest and the largest distance [m]); (empty, nan, nan) when a distance is not
    finite."""
    P = pts.shape[0]
    d = np.empty(P)
    best = math.inf
    worst = 0.0
    for p in range(P):
        d[p] = point_distance(pts, p, x, y, z)
        if not math.isfinite(d[p]):
            return np.zeros(0, dtype=np.int64), np.nan, np.nan
        if d[p] < best:
            best = d[p]
        if d[p] > worst:
            worst = d[p]
    return indices_within(d, best + reach), best, worst


@njit(**_OPT)
def subset_candidates(
    pts: NDArray[np.float64], subset: NDArray[np.int64], x: float, y: float, z: float
) -> NDArray[np.int64]:
    """nearest_candidates(pts, x, y, z) over the points subset (ascending indices into pts):
    those within TIE_BAND of the smallest distance in the subset, ascending; empty when a
    distance is not finite."""
    m = subset.shape[0]
    d = np.empty(m)
    best = math.inf
    for i in range(m):
        d[i] = point_distance(pts, subset[i], x, y, z)
        if not math.isfinite(d[i]):
            return np.zeros(0, dtype=np.int64)
        if d[i] < best:
            best = d[i]
    return subset[indices_within(d, band_limit(best))]


def warm_up() -> None:
    """Compile (or load from the cache) on a tiny cloud, so a numba problem shows at load."""
    pts = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    subset, _, _ = anchor_subset(pts, 0.0, 0.0, 0.0, 0.05)
    subset_candidates(pts, subset, 0.0, 0.0, 0.0)
