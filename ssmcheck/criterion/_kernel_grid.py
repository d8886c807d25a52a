"""Compiled (numba) grouping of a cloud's points into grid cells (cells.point_cells): a counting
sort over the dense grid of the cloud's bounding box instead of a sort of 64-bit keys (about
1 ms per cloud of 5,000 points in numpy). Five passes over the points: the bounding box, the
grid cell of each point, the order with each cell's box, the radii; every cell's centre and
radius come from min, max and one distance per point, so any pass order gives the same bits."""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ._kernel_pair import _OPT


@njit(**_OPT)
def grid_cells(
    pts: NDArray[np.float64], size: float, max_grid: int, inflation: float, floor: float
) -> tuple[bool, NDArray[np.int64], NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    """(ok, order, starts, centres, radii) of points (P, 3) on a grid of edge size [m], cells in
    (x, y, z) index order, points ascending within a cell; ok=False when the bounding box
    needs more than max_grid grid cells (the caller sorts keys instead)."""
    P = pts.shape[0]
    # scalars, not 3-arrays: they stay in registers in the passes over the points
    lo_x, lo_y, lo_z = pts[0, 0], pts[0, 1], pts[0, 2]
    hi_x, hi_y, hi_z = lo_x, lo_y, lo_z
    for p in range(P):
        lo_x, hi_x = min(lo_x, pts[p, 0]), max(hi_x, pts[p, 0])
        lo_y, hi_y = min(lo_y, pts[p, 1]), max(hi_y, pts[p, 1])
        lo_z, hi_z = min(lo_z, pts[p, 2]), max(hi_z, pts[p, 2])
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
