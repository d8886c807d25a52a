"""Compiled (numba) bounds of a cell of points against a segment, and the exact geometry of one
(segment, point) pair, for _kernel_cells.cycle_cells (the bounds are derived in its docstring
and in docs/method.md §5, "Culling in the compiled kernel").
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ._kernel_pair import _OPT

#: Relative margins of the cell bounds [-], and of lengths against the cell's size [-]: far
#: above the rounding of the kernel's own evaluation of D and a_max.
MARGIN_RELATIVE = 1e-9
MARGIN_LENGTH = 1e-12


@njit(**_OPT)
def _cell_bounds(
    r_a: NDArray[np.float64],
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    centres: NDArray[np.float64],
    radii: NDArray[np.float64],
    Dlow: NDArray[np.float64],
    Dup: NDArray[np.float64],
    A: NDArray[np.float64],
) -> None:
    """Per (segment, cell): bounds of the squared distance Dlow <= D <= Dup [m^2] and of the
    approach a_max <= A [m^2/s] of every point of the cell."""
    S = L.shape[0]
    G = radii.shape[0]
    for k in range(S):
        Lx, Ly, Lz = L[k, 0], L[k, 1], L[k, 2]
        LL = Lx * Lx + Ly * Ly + Lz * Lz
        inv_LL = 1.0 / LL if LL > 0 else 0.0
        L_norm = math.sqrt(LL)
        wax, way, waz = w_a[k, 0], w_a[k, 1], w_a[k, 2]
        wbx, wby, wbz = wax + dw[k, 0], way + dw[k, 1], waz + dw[k, 2]
        Lwb = Lx * wbx + Ly * wby + Lz * wbz
        speed_a = math.sqrt(wax * wax + way * way + waz * waz)
        speed_b = math.sqrt(wbx * wbx + wby * wby + wbz * wbz)
        for g in range(G):
            ex = centres[g, 0] - r_a[k, 0]
            ey = centres[g, 1] - r_a[k, 1]
            ez = centres[g, 2] - r_a[k, 2]
            t = (ex * Lx + ey * Ly + ez * Lz) * inv_LL
            s_cl = min(max(t, 0.0), 1.0)
            cx = ex - s_cl * Lx
            cy = ey - s_cl * Ly
            cz = ez - s_cl * Lz
            d = math.sqrt(cx * cx + cy * cy + cz * cz)
            rho = radii[g]
            size = math.sqrt(ex * ex + ey * ey + ez * ez) + rho + L_norm
            slack = MARGIN_LENGTH * size
            lo = max(d - rho - slack, 0.0)
            hi = d + rho + slack
            Dlow[k, g] = lo * lo * (1.0 - MARGIN_RELATIVE)
            Dup[k, g] = hi * hi * (1.0 + MARGIN_RELATIVE)
            a0 = ex * wax + ey * way + ez * waz + rho * speed_a
            a1 = (ex * wbx + ey * wby + ez * wbz) - Lwb + rho * speed_b
            a = max(a0, a1)
            A[k, g] = a + abs(a) * MARGIN_RELATIVE + MARGIN_LENGTH * size * (speed_a + speed_b + L_norm)


@njit(**_OPT)
def _segment_constants(
    L: NDArray[np.float64], w_a: NDArray[np.float64], dw: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Per segment (S, 5): 1 / |L|^2 (0 for a point), w_b = w_a + dw, L . w_b; computed as
    _kernel_solve._geometry computes them."""
    S = L.shape[0]
    out = np.empty((S, 5))
    for k in range(S):
        Lx, Ly, Lz = L[k, 0], L[k, 1], L[k, 2]
        LL = Lx * Lx + Ly * Ly + Lz * Lz
        out[k, 0] = 1.0 / LL if LL > 0 else 0.0
        wbx, wby, wbz = w_a[k, 0] + dw[k, 0], w_a[k, 1] + dw[k, 1], w_a[k, 2] + dw[k, 2]
        out[k, 1], out[k, 2], out[k, 3] = wbx, wby, wbz
        out[k, 4] = Lx * wbx + Ly * wby + Lz * wbz
    return out


@njit(**_OPT)
def _pair_geometry(
    k: int,
    r_a: NDArray[np.float64],
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    sc: NDArray[np.float64],
    pts: NDArray[np.float64],
    p: int,
) -> tuple[float, float]:
    """(D_min, a_max) of pair (k, p) by the operations of _kernel_solve._geometry, in its
    order, so that both give the same bits (sc: _segment_constants)."""
    Lx, Ly, Lz = L[k, 0], L[k, 1], L[k, 2]
    ex = pts[p, 0] - r_a[k, 0]
    ey = pts[p, 1] - r_a[k, 1]
    ez = pts[p, 2] - r_a[k, 2]
    t = (ex * Lx + ey * Ly + ez * Lz) * sc[k, 0]
    s_cl = min(max(t, 0.0), 1.0)
    cx = ex - s_cl * Lx
    cy = ey - s_cl * Ly
    cz = ez - s_cl * Lz
    D = cx * cx + cy * cy + cz * cz
    a = max(
        ex * w_a[k, 0] + ey * w_a[k, 1] + ez * w_a[k, 2],
        (ex * sc[k, 1] + ey * sc[k, 2] + ez * sc[k, 3]) - sc[k, 4],
    )
    return D, a
