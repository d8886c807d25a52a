"""The tool metric's nearest human point along the cycles that hold one cloud: nearest_point's
index and distance [m] bit for bit, with the cloud scanned in full only at an anchor position
of the tool (about one cycle in seven at control rate) instead of every cycle.

Why the answer is the same: nearest_point takes, from the compiled distances c_k of every
point, the candidates within TIE_BAND of the smallest, and settles them in numpy. At the anchor
x0 (smallest distance m0) this module keeps the points with c_k(x0) <= m0 + REACH. The tool at
x, D = |x - x0| from the anchor: a candidate at x is within D of its distance at x0 (triangle
inequality), and so is the anchor's nearest point, so every candidate has c_k(x0) <= m0 + 2 D
+ TIE_BAND (m0 + D), plus roundings of a few 1e-16 of the distances; while that bound (with a
relative 1e-9 and an absolute 1e-12 m to spare) stays within REACH, the kept points hold every
candidate, their distances are the same doubles, and subset_candidates returns the same
candidates in the same order. Beyond it the tool is anchored again. A cloud is one array
object, never modified while held (logs.types.Cycle: the cycles that hold it share it), so
the anchor is kept per thread for the array it was taken on.
"""

from __future__ import annotations

import math
import threading
from types import ModuleType
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from . import _kernel
from ._kernel_nearest import TIE_BAND
from .nearest import _distances, nearest_point

#: Points kept at an anchor: within this of the smallest distance [m].
REACH = 0.05
#: Distances [m] far below the square root of the largest double (~1.3e154): squares stay finite.
FAR_LIMIT = 1e150


class Anchor(NamedTuple):
    """The held cloud's points (P, 3) [m], the anchor (x, y, z) [m], the points kept there
    (ascending indices), the smallest and the largest distance there [m]."""

    points: NDArray[np.float64]
    position: tuple[float, float, float]
    kept: NDArray[np.int64]
    m0: float
    far: float


_slot = threading.local()  # one anchor per thread (a fleet worker may run audits in threads)


def held_nearest(points: NDArray[np.float64], position: NDArray[np.float64]) -> tuple[int, float]:
    """nearest_point(points, position): (index, distance [m]) of the first point nearest to
    position (3,) [m], through the anchor of the cloud when the tool is still near it."""
    helpers = _tool_kernel()
    if helpers is None or not _plain(points, position):
        return nearest_point(points, position)
    x, y, z = position.tolist()
    anchor: Anchor | None = getattr(_slot, "anchor", None)
    if anchor is not None and anchor.points is points and _within_reach(anchor, x, y, z):
        candidates = helpers.subset_candidates(points, anchor.kept, x, y, z)
    else:
        kept, m0, far = helpers.anchor_subset(points, x, y, z, REACH)
        if kept.size == 0:  # a distance that is not finite: nearest_point decides
            return nearest_point(points, position)
        _slot.anchor = Anchor(points, (x, y, z), kept, m0, far)
        candidates = helpers.subset_candidates(points, kept, x, y, z)
    if candidates.size == 0:
        return nearest_point(points, position)
    dist = _distances(points[candidates], position)  # nearest_point's own settling, in numpy
    i = int(dist.argmin())
    return int(candidates[i]), float(dist[i])


def _within_reach(anchor: Anchor, x: float, y: float, z: float) -> bool:
    """The bound of the module doc: every candidate at (x, y, z) is among the kept points, and
    no distance of a point left out can overflow there (nearest_point would hand the cycle to
    numpy then)."""
    ax, ay, az = anchor.position
    D = math.sqrt((x - ax) ** 2 + (y - ay) ** 2 + (z - az) ** 2) * (1.0 + 1e-9)
    m0 = anchor.m0
    need = 2.0 * D + TIE_BAND * (m0 + D) + 1e-9 * (m0 + D + REACH) + 1e-12
    return need <= REACH and anchor.far + D < FAR_LIMIT


def _plain(points: NDArray[np.float64], position: NDArray[np.float64]) -> bool:
    """C-contiguous float64 points (P, 3), P > 0, and a finite float64 3-vector: the arrays
    nearest_point hands to the compiled search unchanged."""
    return (
        type(points) is np.ndarray
        and points.dtype == np.float64
        and points.ndim == 2
        and points.shape[0] > 0
        and points.shape[1] == 3
        and points.flags.c_contiguous
        and type(position) is np.ndarray
        and position.dtype == np.float64
        and position.shape == (3,)
        and all(map(math.isfinite, position.tolist()))
    )


_tool_module: ModuleType | None = None
_tool_failed = False


def _tool_kernel() -> ModuleType | None:
    """The compiled _kernel_tool (None without the numba kernel or if it cannot compile:
    nearest_point then searches every cycle), imported after _kernel pointed numba's cache at
    this tree's kernel directory."""
    global _tool_module, _tool_failed
    if _kernel.numba_kernel() is None:  # the numpy kernel: nearest_point's numpy search
        return None
    if _tool_module is None and not _tool_failed:
        try:
            from . import _kernel_tool

            _kernel_tool.warm_up()
        except Exception:  # numba unusable here: nearest_point stays exact
            _tool_failed = True
        else:
            _tool_module = _kernel_tool
    return _tool_module
