"""Inputs and outputs of the combined SSM+PFL engine (pure numpy, no pinocchio)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from . import _kernel
from .cells import (
    CELL_SIZE,
    MAX_GRID_FLOOR,
    MAX_GRID_PER_POINT,
    RADIUS_FLOOR,
    RADIUS_INFLATION,
    CellRegions,
    PointCells,
    point_cells,
)

#: Distinct m_H^-1 values the compiled kernel groups by itself (more: the engine sorts them).
MAX_DISTINCT_MH = 64
#: HumanPoints' arrays in the order nonfinite_field names them.
_FIELDS = ("points", "C", "mh_inv")


class CloudScan(NamedTuple):
    """What a cloud needs once: nonfinite_field, largest_coordinate [m], and its cells when
    the compiled pass made them (None: HumanPoints.cells asks point_cells)."""

    nonfinite_field: str | None
    largest_coordinate: float
    cells: PointCells | None


class NonFiniteError(FloatingPointError):
    """A non-finite input or intermediate: the cycle is unverifiable (never ok)."""


@dataclass(frozen=True)
class BindingPair:
    """What the criterion computed at the binding pair (CONTRACT §4), every term by name.

    segment, point: indices; s_star in [0, 1]; kind: "combined" (the rule's bound on the approach
    speed) or "close-range" (pure PFL on the full point speed, raw d < d_min).
    distance: raw d(s*) [m] (binding_distance); d_eff: d - budget, signed [m]; radius [m].
    approach_speed v [m/s]; allowed_speed [m/s] = ssm_term + pfl_term.
    ssm_term: max(d_eff, 0) / T_ssm [m/s]; pfl_term: C sqrt(m_R^-1 + m_H^-1) [m/s] (v_pfl; 0
    when the rule has no PFL part). region_constant C [sqrt(N m)], mr_inv m_R^-1 [1/kg] of the
    direction used (n, or u = w/|w| at close range), mh_inv m_H^-1 [1/kg].
    S_h = v_h (T_r + T_s), S_r = v_r T_r, S_s = k v_r T_s [m] (v_r = approach_speed).
    human_speed v_h [m/s] in force at the pair.
    """

    segment: int
    point: int
    s_star: float
    kind: str
    distance: float
    d_eff: float
    radius: float
    approach_speed: float
    allowed_speed: float
    ssm_term: float
    pfl_term: float
    region_constant: float
    mr_inv: float
    mh_inv: float
    human_speed: float
    S_h: float
    S_r: float
    S_s: float


@dataclass(frozen=True)
class RobotState:
    """The robot quantities of one configuration q, for S segments and n joints.

    r_a, r_b: (S, 3) segment end positions in the base frame [m].
    J_a, J_b: (S, 3, n) positional Jacobians of those points, base-frame axes [m/rad or m/m].
    B_inv: (n, n) inverse joint-space inertia B(q)^-1, symmetric positive definite.
    radius: (S,) capsule radius of each segment [m], or None (beams: radius 0).
    """

    r_a: NDArray[np.float64]
    r_b: NDArray[np.float64]
    J_a: NDArray[np.float64]
    J_b: NDArray[np.float64]
    B_inv: NDArray[np.float64]
    radius: NDArray[np.float64] | None = None

    @property
    def n_segments(self) -> int:
        """S, the number of segments."""
        return int(self.r_a.shape[0])


@dataclass(frozen=True)
class HumanPoints:
    """The human points of one cycle, P of them, in the base frame.

    points: (P, 3) [m]; C: (P,) region constant force_scale*F_max/sqrt(1000 k) [sqrt(N m)];
    mh_inv: (P,) human inverse effective mass [1/kg] (0 for quasi-static contact);
    region: (P,) int region index (into the cell's region_names()).
    """

    points: NDArray[np.float64]
    C: NDArray[np.float64]
    mh_inv: NDArray[np.float64]
    region: NDArray[np.integer[Any]]

    @property
    def n_points(self) -> int:
        """P, the number of points."""
        return int(self.points.shape[0])

    # What depends on the points alone is computed once per HumanPoints, not once per cycle:
    # the cycles that hold one cloud share one HumanPoints (audit.evaluate keeps it).

    @cached_property
    def nonfinite_field(self) -> str | None:
        """The first of points, C, mh_inv holding a non-finite value, or None."""
        return self._scan.nonfinite_field

    @cached_property
    def largest_coordinate(self) -> float:
        """max |coordinate| over every point [m] (-inf without points, NaN with a NaN): the
        far-point test's bound |p - r|_2 >= |p|_inf - |r|_inf needs only this per cloud."""
        return self._scan.largest_coordinate

    @cached_property
    def arrays(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(points (P, 3), C (P,), mh_inv (P,)) as C-contiguous float64 arrays."""
        c = np.ascontiguousarray
        return c(self.points, dtype=float), c(self.C, dtype=float), c(self.mh_inv, dtype=float)

    @cached_property
    def cells(self) -> PointCells | None:
        """The points grouped in grid cells (cells.point_cells), None when they cannot be."""
        scan = self._scan
        if scan.cells is not None:
            return scan.cells
        return point_cells(self.arrays[0], points_finite=scan.nonfinite_field != "points")

    @cached_property
    def binding_hints(self) -> dict[int, tuple[int, int]]:
        """The last binding (segment, point) the cell kernel found on this cloud, per velocity
        slot (0 the checked, 1 the measured velocity): the next cycle's threshold hint. It
        changes the kernel's work only, never a result (_kernel_cells.cycle_cells)."""
        return {}

    @cached_property
    def cell_regions(self) -> CellRegions | None:
        """What the cell kernel needs of the cells' regions (cells.CellRegions), None without
        cells or the compiled kernel."""
        cells, kernel = self.cells, _kernel.numba_kernel()
        if cells is None or kernel is None:
            return None
        values, index = self.mh_groups
        _, C, mh = self.arrays
        finite, minima, group_c_min = kernel.cell_regions(
            C, mh, index, values.shape[0], cells.order, cells.starts
        )
        return CellRegions(bool(finite), minima, group_c_min)

    @cached_property
    def _scan(self) -> CloudScan:
        """What the cloud needs once: one compiled pass (_kernel_grid.cloud_cells) when the numba
        kernel is active and the arrays have their usual shapes, else numpy (scan_numpy)."""
        pts, C, mh = self.arrays
        kernel = _kernel.numba_kernel()
        if kernel is None or pts.ndim != 2 or pts.shape[1] != 3 or C.ndim != 1 or mh.ndim != 1:
            return scan_numpy(pts, C, mh)
        first, largest, ok, *grid = kernel.cloud_cells(
            pts,
            C,
            mh,
            CELL_SIZE,
            MAX_GRID_PER_POINT * pts.shape[0] + MAX_GRID_FLOOR,
            RADIUS_INFLATION,
            RADIUS_FLOOR,
        )
        field = None if first < 0 else _FIELDS[first]
        return CloudScan(field, float(largest), PointCells(*grid) if ok else None)

    @cached_property
    def mh_groups(self) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
        """The distinct m_H^-1 values and each point's index into them, in the order the
        compiled kernel would find them itself: first seen for up to MAX_DISTINCT_MH values,
        sorted beyond (as the engine regroups then). Compiled (one pass) when the numba kernel
        is active, else mh_groups_sorted."""
        mh = self.arrays[2]
        kernel = _kernel.numba_kernel()
        if kernel is not None:
            index = np.empty(mh.shape[0], dtype=np.int64)
            values, ok = kernel.distinct_values(mh, index)
            if ok:
                return values, index
        return mh_groups_sorted(mh)


def scan_numpy(pts: NDArray[np.float64], C: NDArray[np.float64], mh: NDArray[np.float64]) -> CloudScan:
    """HumanPoints' once-per-cloud checks in numpy: the first of points, C, mh_inv with a
    non-finite value, the largest |coordinate| [m] (-inf without points); no cells."""
    field = next((name for name, a in zip(_FIELDS, (pts, C, mh)) if not np.all(np.isfinite(a))), None)
    largest = float(np.max(np.abs(pts))) if pts.size else -math.inf
    return CloudScan(field, largest, None)


def mh_groups_sorted(mh: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """HumanPoints.mh_groups through a sort (np.unique): the same groups in the same order."""
    values, first, inverse = np.unique(mh, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1).astype(np.int64)
    if values.size > MAX_DISTINCT_MH:
        return np.ascontiguousarray(values), np.ascontiguousarray(inverse)
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    return np.ascontiguousarray(mh[first[order]]), np.ascontiguousarray(rank[inverse].astype(np.int64))


@dataclass(frozen=True)
class CycleEvaluation:
    """The engine's verdict on one cycle (CONTRACT §4).

    utilisation: max over segments, points and s of v/allowed (0 when nothing approaches;
    inf when allowed = 0 with v > 0). delta = min(1, 1/utilisation), exact, rounded down.
    margin: allowed - v at the binding pair [m/s] (nan when nothing approaches).
    segment, point: binding indices (-1 when nothing approaches); s_star in [0, 1] (nan).
    approach_speed, allowed_speed: v and allowed at the binding pair [m/s] (nan if none).
    min_distance: smallest point-segment distance [m] (inf without points).
    *_ssm / *_pfl: the same under SSM alone and PFL alone.
    close_range: the binding pair was checked as a close-range pair (d < d_min).
    n_fallback: pairs for which the exact path fell back to the bracketing method.
    binding: every term at the binding pair (None when nothing approaches).
    rule: the rule's tag, e.g. "lucci2020@1".
    """

    utilisation: float
    delta: float
    margin: float
    segment: int
    point: int
    s_star: float
    approach_speed: float
    allowed_speed: float
    min_distance: float
    utilisation_ssm: float
    delta_ssm: float
    utilisation_pfl: float
    delta_pfl: float
    close_range: bool = False
    n_fallback: int = 0
    binding: BindingPair | None = None
    rule: str = "lucci2020@1"
