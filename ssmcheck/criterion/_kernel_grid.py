"""Compiled (numba) grouping of a cloud's points into grid cells (cells.point_cells): a counting
sort over the dense grid of the cloud's bounding box, in one pass per step, instead of a
sort of 64-bit keys (about 1 ms per cloud of 5,000 points in numpy)."""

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
    lo = np.empty(3)
    n = np.empty(3, dtype=np.int64)
    for i in range(3):
        lo[i] = pts[0, i]
        for p in range(P):
            lo[i] = min(lo[i], pts[p, i])
    empty = np.zeros(0, dtype=np.int64)
    # a product per coordinate, not a division (as sorted_cells); the offsets from the minimum
    # are >= 0, so truncation is the floor (no libm call per coordinate)
    inv = 1.0 / size
    extent = np.zeros(3)
    for p in range(P):
        for i in range(3):
            extent[i] = max(extent[i], (pts[p, i] - lo[i]) * inv)
    for i in range(3):
        if not extent[i] < max_grid:  # also before any float -> int conversion could overflow
            return False, empty, empty, np.zeros((0, 3)), np.zeros(0)
        n[i] = int(extent[i]) + 1
    if n[0] * n[1] * n[2] > max_grid:
        return False, empty, empty, np.zeros((0, 3)), np.zeros(0)
    cell = np.empty(P, dtype=np.int64)
    count = np.zeros(n[0] * n[1] * n[2] + 1, dtype=np.int64)
    for p in range(P):
        gx = int((pts[p, 0] - lo[0]) * inv)
        gy = int((pts[p, 1] - lo[1]) * inv)
        gz = int((pts[p, 2] - lo[2]) * inv)
        c = (gx * n[1] + gy) * n[2] + gz
        cell[p] = c
        count[c + 1] += 1
    G = 0
    for c in range(1, count.shape[0]):
        G += count[c] > 0
        count[c] += count[c - 1]
    order = np.empty(P, dtype=np.int64)
    fill = count[:-1].copy()
    for p in range(P):  # stable: ascending point index within a cell
        order[fill[cell[p]]] = p
        fill[cell[p]] += 1
    starts = np.empty(G + 1, dtype=np.int64)
    g = 0
    for c in range(count.shape[0] - 1):
        if count[c + 1] > count[c]:
            starts[g] = count[c]
            g += 1
    starts[G] = P
    centres = np.empty((G, 3))
    radii = np.empty(G)
    for g in range(G):
        for i in range(3):
            a = np.inf
            b = -np.inf
            for j in range(starts[g], starts[g + 1]):
                x = pts[order[j], i]
                a = min(a, x)
                b = max(b, x)
            centres[g, i] = 0.5 * (a + b)
        reach = 0.0
        for j in range(starts[g], starts[g + 1]):
            p = order[j]
            dx = pts[p, 0] - centres[g, 0]
            dy = pts[p, 1] - centres[g, 1]
            dz = pts[p, 2] - centres[g, 2]
            reach = max(reach, math.sqrt(dx * dx + dy * dy + dz * dz))
        scale = max(abs(centres[g, 0]), abs(centres[g, 1]), abs(centres[g, 2])) + reach + 1.0
        radii[g] = reach * (1.0 + inflation) + floor * scale
    return True, order, starts, centres, radii
