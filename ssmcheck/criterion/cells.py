"""The points of one cloud grouped into small cells, once per cloud, for the compiled kernel's
cell bounds (_kernel_cells.cycle_cells): one bound per (segment, cell) replaces the cheap test
of every (segment, point) pair in the cells that cannot bind.

A cell is the set of points in one cube of CELL_SIZE (a regular grid); it is described by a
centre (the middle of its points' bounding box) and a radius covering every point, inflated
so that it still covers them after rounding. Points keep their indices: `order` lists them
cell by cell, ascending within a cell.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from . import _kernel

#: Edge of a grid cell [m]: small enough that a cell's bound is close to its points' (a human
#: is about 0.5 x 0.5 x 1.8 m; 5,000 points make about 200 cells), large enough that the
#: cells are far fewer than the points. With the PFL floor in the cell test, 0.08-0.12 m
#: are equally fast and 0.06 m about 6 % slower per kernel call (docs/performance.md).
CELL_SIZE = 0.08
#: Relative and absolute [m] inflation of a cell's radius: far above the rounding of |p - c|.
RADIUS_INFLATION = 1e-9
RADIUS_FLOOR = 1e-12
#: The compiled counting sort runs over the bounding box's dense grid when it has at most
#: this many cells per point (plus the floor); a sparser cloud is sorted by keys.
MAX_GRID_PER_POINT = 16
MAX_GRID_FLOOR = 4096


class PointCells(NamedTuple):
    """Points grouped by cell: order (P,) point indices cell by cell; starts (G + 1,) offsets
    into order; centres (G, 3) [m]; radii (G,) [m], each covering its cell's points."""

    order: NDArray[np.int64]
    starts: NDArray[np.int64]
    centres: NDArray[np.float64]
    radii: NDArray[np.float64]


class CellRegions(NamedTuple):
    """What the cell kernel needs of the cells' points' regions, once per cloud
    (_kernel_mass_floor.cell_regions): finite, every C and m_H^-1 finite; minima (G, 2) each
    cell's smallest C [-] and m_H^-1 [1/kg]; group_c_min (M,) each m_H^-1 group's smallest C."""

    finite: bool
    minima: NDArray[np.float64]
    group_c_min: NDArray[np.float64]


def point_cells(
    points: NDArray[np.float64], size: float = CELL_SIZE, points_finite: bool | None = None
) -> PointCells | None:
    """The cells of points (P, 3) [m] on a grid of edge `size` [m]; None without points or
    when a coordinate is not finite (the kernel then works point by point). Compiled (a
    counting sort, _kernel_grid) when the numba kernel is active, else sorted_cells.
    points_finite: whether every coordinate is finite, when the caller knows (else checked)."""
    pts = np.ascontiguousarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] == 0:
        return None
    if points_finite is None:
        points_finite = bool(np.all(np.isfinite(pts)))
    if not points_finite:
        return None
    kernel = _kernel.numba_kernel()
    if kernel is not None:
        ok, order, starts, centres, radii = kernel.grid_cells(
            pts, size, MAX_GRID_PER_POINT * pts.shape[0] + MAX_GRID_FLOOR, RADIUS_INFLATION, RADIUS_FLOOR
        )
        if ok:
            return PointCells(order, starts, centres, radii)
    return sorted_cells(pts, size)


def sorted_cells(pts: NDArray[np.float64], size: float = CELL_SIZE) -> PointCells | None:
    """point_cells by a sort of the cells' keys (numpy): the same cells, any grid size."""
    grid = np.floor((pts - pts.min(axis=0)) * (1.0 / size))
    if not np.all(grid < 2.0**20):  # a cloud kilometres wide: the cell keys would not fit
        return None
    g = grid.astype(np.int64)
    key = (g[:, 0] << 40) | (g[:, 1] << 20) | g[:, 2]
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    first = np.flatnonzero(np.r_[True, sorted_key[1:] != sorted_key[:-1]])
    starts = np.append(first, order.size).astype(np.int64)
    cell_pts = pts[order]
    lo = np.minimum.reduceat(cell_pts, first, axis=0)
    hi = np.maximum.reduceat(cell_pts, first, axis=0)
    centres = 0.5 * (lo + hi)
    member_cell = np.repeat(np.arange(first.size), np.diff(starts))
    reach = np.linalg.norm(cell_pts - centres[member_cell], axis=1)
    radii = np.maximum.reduceat(reach, first)
    scale = np.max(np.abs(centres), axis=1) + radii + 1.0
    radii = radii * (1.0 + RADIUS_INFLATION) + RADIUS_FLOOR * scale
    return PointCells(
        order.astype(np.int64), starts, np.ascontiguousarray(centres), np.ascontiguousarray(radii)
    )
