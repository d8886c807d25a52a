"""The human point nearest to one robot point (the tool metric of CONTRACT §4), through the
compiled kernel when it is active, else numpy; both give the same index and distance."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from . import _kernel


def nearest_point(points: NDArray[np.float64], position: NDArray[np.float64]) -> tuple[int, float]:
    """(index, distance [m]) of the first point of points (P, 3) nearest to position (3,) [m].

    Raises ValueError without points. Non-finite input takes the numpy path (its argmin
    semantics).
    """
    pts = np.ascontiguousarray(points, dtype=float)
    if pts.shape[0] == 0:
        raise ValueError("nearest_point needs at least one point")
    x = np.asarray(position, dtype=float)
    compiled = _kernel.numba_kernel()
    if compiled is not None and pts.ndim == 2 and pts.shape[1] == 3 and _finite3(x):
        candidates = compiled.nearest_candidates(pts, float(x[0]), float(x[1]), float(x[2]))
        if candidates.size:
            dist = _distances(pts[candidates], x)
            i = int(dist.argmin())  # candidates ascend: the first minimum, as below
            return int(candidates[i]), float(dist[i])
    dist = _distances(pts, x)
    i = int(dist.argmin())
    return i, float(dist[i])


def _finite3(x: NDArray[np.float64]) -> bool:
    """np.all(np.isfinite(x)), for a 3-vector through math.isfinite on its values."""
    if x.shape == (3,) and x.dtype == np.float64:
        return all(map(math.isfinite, x.tolist()))
    return bool(np.all(np.isfinite(x)))


def _distances(pts: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    diff = pts - x
    return np.sqrt(np.einsum("ij,ij->i", diff, diff))
