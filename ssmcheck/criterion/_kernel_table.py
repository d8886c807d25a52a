"""Compiled (numba) per-cycle tables shared by both cycle kernels (_kernel_numba.cycle and
_kernel_cells.cycle_cells): input finiteness, the distinct m_H^-1 of the points, and pure PFL
per (segment, distinct m_H^-1)."""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ._kernel_pair import _OPT
from ._kernel_pfl import _pfl_max
from .types import MAX_DISTINCT_MH


@njit(**_OPT)
def _distinct(values: NDArray[np.float64], index: NDArray[np.int64]) -> tuple[NDArray[np.float64], bool]:
    """Distinct entries of values (first-seen order) and each entry's index; ok=False if too many."""
    out = np.empty(MAX_DISTINCT_MH)
    n = 0
    last = 0
    for p in range(values.shape[0]):
        x = values[p]
        if n > 0 and out[last] == x:
            index[p] = last
            continue
        found = -1
        for j in range(n):
            if out[j] == x:
                found = j
                break
        if found < 0:
            if n == MAX_DISTINCT_MH:
                return out[:0].copy(), False
            out[n] = x
            found = n
            n += 1
        index[p] = found
        last = found
    return out[:n].copy(), True


@njit(**_OPT)
def _pfl_ratio(u: float, C: float) -> float:
    if C > 0:
        return u / C
    return np.inf if u > 0 else 0.0


@njit(**_OPT)
def _finite_inputs(
    r_a: NDArray[np.float64],
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    Maa: NDArray[np.float64],
    Ms: NDArray[np.float64],
    Mdd: NDArray[np.float64],
    pts: NDArray[np.float64],
    C: NDArray[np.float64],
    mh: NDArray[np.float64],
) -> bool:
    """True when every input of the cycle is finite."""
    for p in range(pts.shape[0]):
        if not (
            np.isfinite(pts[p, 0])
            and np.isfinite(pts[p, 1])
            and np.isfinite(pts[p, 2])
            and np.isfinite(C[p])
            and np.isfinite(mh[p])
        ):
            return False
    return _finite_segments(r_a, L, w_a, dw, Maa, Ms, Mdd)


@njit(**_OPT)
def _finite_segments(
    r_a: NDArray[np.float64],
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    Maa: NDArray[np.float64],
    Ms: NDArray[np.float64],
    Mdd: NDArray[np.float64],
) -> bool:
    """True when every segment input of the cycle is finite (the points' part is known once per
    cloud: _kernel_mass_floor.cell_regions)."""
    for k in range(L.shape[0]):
        for i in range(3):
            if not (
                np.isfinite(r_a[k, i])
                and np.isfinite(L[k, i])
                and np.isfinite(w_a[k, i])
                and np.isfinite(dw[k, i])
            ):
                return False
            for j in range(3):
                if not (np.isfinite(Maa[k, i, j]) and np.isfinite(Ms[k, i, j]) and np.isfinite(Mdd[k, i, j])):
                    return False
    return True


@njit(**_OPT)
def _pfl_table(
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    Maa: NDArray[np.float64],
    Ms: NDArray[np.float64],
    Mdd: NDArray[np.float64],
    C: NDArray[np.float64],
    mh_vals: NDArray[np.float64],
    mh_idx: NDArray[np.int64],
    work: NDArray[np.float64],
    chain: NDArray[np.float64],
    b1: NDArray[np.float64],
    b2: NDArray[np.float64],
    roots: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], float, int]:
    """Pure PFL per (segment, distinct m_H^-1): (U_max, s_star, PFL-alone utilisation, n_fb)."""
    U, Us, umax, n_fb = _pfl_segments(w_a, dw, Maa, Ms, Mdd, mh_vals, work, chain, b1, b2, roots)
    u_pfl = -np.inf
    for p in range(C.shape[0]):
        u_pfl = max(u_pfl, _pfl_ratio(umax[mh_idx[p]], C[p]))
    return U, Us, u_pfl, n_fb


@njit(**_OPT)
def _pfl_table_grouped(
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    Maa: NDArray[np.float64],
    Ms: NDArray[np.float64],
    Mdd: NDArray[np.float64],
    group_c_min: NDArray[np.float64],
    mh_vals: NDArray[np.float64],
    work: NDArray[np.float64],
    chain: NDArray[np.float64],
    b1: NDArray[np.float64],
    b2: NDArray[np.float64],
    roots: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], float, int]:
    """_pfl_table with the smallest C of each m_H^-1 group known (once per cloud): the same
    PFL-alone utilisation, since u / C is largest at the smallest C (u >= 0; C <= 0 gives inf
    or 0 either way), without a pass over the points."""
    U, Us, umax, n_fb = _pfl_segments(w_a, dw, Maa, Ms, Mdd, mh_vals, work, chain, b1, b2, roots)
    u_pfl = -np.inf
    for m in range(mh_vals.shape[0]):
        u_pfl = max(u_pfl, _pfl_ratio(umax[m], group_c_min[m]))
    return U, Us, u_pfl, n_fb


@njit(**_OPT)
def _pfl_segments(
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    Maa: NDArray[np.float64],
    Ms: NDArray[np.float64],
    Mdd: NDArray[np.float64],
    mh_vals: NDArray[np.float64],
    work: NDArray[np.float64],
    chain: NDArray[np.float64],
    b1: NDArray[np.float64],
    b2: NDArray[np.float64],
    roots: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], int]:
    """Pure PFL per (segment, distinct m_H^-1): (U_max, s_star, the largest U_max of each
    m_H^-1, n_fb)."""
    S = w_a.shape[0]
    M = mh_vals.shape[0]
    U = np.empty((S, M))
    Us = np.empty((S, M))
    umax = np.full(M, -np.inf)
    n_fb = 0
    for k in range(S):
        for m in range(M):
            u, s, fb = _pfl_max(k, w_a, dw, Maa, Ms, Mdd, mh_vals[m], work, chain, b1, b2, roots)
            U[k, m] = u
            Us[k, m] = s
            n_fb += fb
            umax[m] = max(umax[m], u)
    return U, Us, umax, n_fb
