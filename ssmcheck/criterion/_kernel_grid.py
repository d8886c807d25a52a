"""Compiled (numba) grouping of a cloud's points into grid cells (cells.point_cells): a counting
sort over the dense grid of the cloud's bounding box instead of a sort of 64-bit keys (about
1 ms per cloud of 5,000 points in numpy). Five passes over the points: the bounding box, the
grid cell of each point, the order with each cell's box, the radii; every cell's centre and
radius come from min, max and one distance per point, so any pass order gives the same bits.
cloud_cells adds what HumanPoints needs once per cloud (finiteness, the largest coordinate) to
the same bounding-box pass."""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ._kernel_pair import _OPT


@njit(**_OPT)
def _box(pts: NDArray[np.float64]) -> tuple[float, float, float, float, float, float, bool]:
    """(lo_x, lo_y, lo_z, hi_x, hi_y, hi_z [m], finite) of points (P >= 1, 3): the bounding
    box, and whether every coordinate is finite (x - x is 0 for a finite x, NaN otherwise; the
    box means nothing when one is not)."""
    # scalars, not 3-arrays: they stay in registers in the pass over the points
    lo_x, lo_y, lo_z = pts[0, 0], pts[0, 1], pts[0, 2]
    hi_x, hi_y, hi_z = lo_x, lo_y, lo_z
    finite = True
    for p in range(pts.shape[0]):
        x, y, z = pts[p, 0], pts[p, 1], pts[p, 2]
        lo_x, hi_x = min(lo_x, x), max(hi_x, x)
        lo_y, hi_y = min(lo_y, y), max(hi_y, y)
        lo_z, hi_z = min(lo_z, z), max(hi_z, z)
        finite &= (x - x == 0.0) & (y - y == 0.0) & (z - z == 0.0)
    return lo_x, lo_y, lo_z, hi_x, hi_y, hi_z, finite


@njit(**_OPT)
def grid_cells(
    pts: NDArray[np.float64], size: float, max_grid: int, inflation: float, floor: float
) -> tuple[bool, NDArray[np.int64], NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    """(ok, order, starts, centres, radii) of finite points (P >= 1, 3) on a grid of edge size
    [m], cells in (x, y, z) index order, points ascending within a cell; ok=False when the
    bounding box needs more than max_grid grid cells (the caller sorts keys instead)."""
    lo_x, lo_y, lo_z, hi_x, hi_y, hi_z, _ = _box(pts)
    return _grid(pts, lo_x, lo_y, lo_z, hi_x, hi_y, hi_z, size, max_grid, inflation, floor)


@njit(**_OPT)
def cloud_cells(
    pts: NDArray[np.float64],
    C: NDArray[np.float64],
    mh: NDArray[np.float64],
    size: float,
    max_grid: int,
    inflation: float,
    floor: float,
) -> tuple[int, float, bool, NDArray[np.int64], NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    """What a cloud needs once, in one call (HumanPoints): (the first of points (0), C (1),
    mh (2) holding a non-finite value, -1 for none; the largest |coordinate| [m] as
    np.max(np.abs(pts)) gives it: NaN with a NaN, inf with an inf, -inf without points; then
    grid_cells' (ok, order, starts, centres, radii), ok=False also without points or with a
    non-finite coordinate)."""
    empty = np.zeros(0, dtype=np.int64)
    first, largest, finite = -1, -np.inf, True
    if pts.shape[0] > 0:
        lo_x, lo_y, lo_z, hi_x, hi_y, hi_z, finite = _box(pts)
        if finite:  # min and max are exact: the largest |x| is at an end of the box (+ 0.0:
            # np.abs gives 0.0, never -0.0)
            largest = max(-lo_x, hi_x, -lo_y, hi_y, -lo_z, hi_z) + 0.0
        else:
            first = 0
            largest = np.inf
            for x in pts.ravel():
                if x != x:
                    largest = np.nan
                    break
    if first < 0 and not _all_finite(C):
        first = 1
    if first < 0 and not _all_finite(mh):
        first = 2
    if pts.shape[0] == 0 or not finite:
        return first, largest, False, empty, empty, np.zeros((0, 3)), np.zeros(0)
    ok, order, starts, centres, radii = _grid(
        pts, lo_x, lo_y, lo_z, hi_x, hi_y, hi_z, size, max_grid, inflation, floor
    )
    return first, largest, ok, order, starts, centres, radii


@njit(**_OPT)
def _all_finite(values: NDArray[np.float64]) -> bool:
    finite = True
    for x in values:
        finite &= x - x == 0.0
    return finite


@njit(**_OPT)
def _grid(
    pts: NDArray[np.float64],
    lo_x: float,
    lo_y: float,
    lo_z: float,
    hi_x: float,
    hi_y: float,
    hi_z: float,
    size: float,
    max_grid: int,
    inflation: float,
    floor: float,
) -> tuple[bool, NDArray[np.int64], NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    """grid_cells from the points' bounding box."""
    P = pts.shape[0]
    empty = np.zeros(0, dtype=np.int64)
    # a product per coordinate, not a division (as sorted_cells); the offsets from the minimum
    # are >= 0, so truncation is the floor (no libm call per coordinate); (x - lo) * inv is
    # monotone in x, so its largest value over the points is the one at hi
    inv = 1.0 / size
    e_x, e_y, e_z = (hi_x - lo_x) * inv, (hi_y - lo_y) * inv, (hi_z - lo_z) * inv
    if not (e_x < max_grid and e_y < max_grid and e_z < max_grid):  # before any int conversion
        return False, empty, empty, np.zeros((0, 3)), np.zeros(0)
    n_y, n_z = int(e_y) + 1, int(e_z) + 1
    N = (int(e_x) + 1) * n_y * n_z
    if N > max_grid:
        return False, empty, empty, np.zeros((0, 3)), np.zeros(0)
    cell = np.empty(P, dtype=np.int64)
    count = np.zeros(N + 1, dtype=np.int64)
    for p in range(P):
        gx = int((pts[p, 0] - lo_x) * inv)
        gy = int((pts[p, 1] - lo_y) * inv)
        gz = int((pts[p, 2] - lo_z) * inv)
        c = (gx * n_y + gy) * n_z + gz
        cell[p] = c
        count[c + 1] += 1
    # the occupied grid cells numbered in grid order; count becomes the prefix sum
    compact = np.empty(N, dtype=np.int64)
    G = 0
    for c in range(N):
        if count[c + 1] > 0:
            compact[c] = G
            G += 1
        count[c + 1] += count[c]
    starts = np.empty(G + 1, dtype=np.int64)
    for c in range(N):
        if count[c + 1] > count[c]:
            starts[compact[c]] = count[c]
    starts[G] = P
    order = np.empty(P, dtype=np.int64)
    fill = starts[:-1].copy()
    box_lo = np.full((G, 3), np.inf)
    box_hi = np.full((G, 3), -np.inf)
    for p in range(P):  # stable: ascending point index within a cell
        g = compact[cell[p]]
        cell[p] = g
        order[fill[g]] = p
        fill[g] += 1
        for i in range(3):
            box_lo[g, i] = min(box_lo[g, i], pts[p, i])
            box_hi[g, i] = max(box_hi[g, i], pts[p, i])
    centres = np.empty((G, 3))
    for g in range(G):
        for i in range(3):
            centres[g, i] = 0.5 * (box_lo[g, i] + box_hi[g, i])
    reach = np.zeros(G)
    for p in range(P):
        g = cell[p]
        dx = pts[p, 0] - centres[g, 0]
        dy = pts[p, 1] - centres[g, 1]
        dz = pts[p, 2] - centres[g, 2]
        reach[g] = max(reach[g], math.sqrt(dx * dx + dy * dy + dz * dz))
    radii = np.empty(G)
    for g in range(G):
        scale = max(abs(centres[g, 0]), abs(centres[g, 1]), abs(centres[g, 2])) + reach[g] + 1.0
        radii[g] = reach[g] * (1.0 + inflation) + floor * scale
    return True, order, starts, centres, radii
