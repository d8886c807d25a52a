"""Compiled helpers of velocities.py (numba) for the per-cycle Python around the engine kernel.

- state_bounds: _kernel_shared.state_summary and max |B^-1| in one call (the checks and bounds
  SharedState.of needs of one robot state).
- pair_floats: binding.pair_at then the floats of binding.pair_terms (distance, side of the
  split, d_eff, approach speed, m_R^-1, SSM and PFL terms) in one call, from the binding
  segment's numpy rows. The operations are numpy's, in numpy's order, one rounding each: a dot
  product of 3-vectors is the sum 0.0 + x0 y0 + x1 y1 + x2 y2 from left to right (the start at
  0.0 decides the sign of a zero sum), u @ M @ u the dot of u with the column dots u . M[:, j];
  no fastmath, so nothing is reassociated or fused. tests/criterion/test_kernel_binding.py
  checks them against binding.pair_terms bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ._kernel_poly import _OPT
from ._kernel_shared import pair_geometry, state_summary, velocity_arrays
from ._kernel_shared import warm_up as _warm_up_shared

__all__ = ["pair_floats", "pair_geometry", "state_bounds", "velocity_arrays", "warm_up"]


@njit(**_OPT)
def state_bounds(
    r_a: NDArray[np.float64],
    r_b: NDArray[np.float64],
    J_a: NDArray[np.float64],
    J_b: NDArray[np.float64],
    B_inv: NDArray[np.float64],
    tolerance: float,
) -> tuple[bool, float, float, bool, float]:
    """(finite, reach [m], j_max, clearly_rigid, b_max): state_summary, and max |B^-1| [1/kg]
    (np.max(np.abs(B_inv), initial=0.0): a maximum has no rounding; only meaningful when finite)."""
    finite, reach, j_max, rigid = state_summary(r_a, r_b, J_a, J_b, B_inv, tolerance)
    b_max = 0.0
    if finite:
        for x in B_inv.ravel():
            b_max = max(b_max, abs(x))
    return finite, reach, j_max, rigid, b_max


@njit(**_OPT)
def _dot3(x0: float, x1: float, x2: float, y0: float, y1: float, y2: float) -> float:
    """numpy's dot of two 3-vectors: from 0.0, left to right."""
    acc = 0.0
    acc += x0 * y0
    acc += x1 * y1
    acc += x2 * y2
    return acc


@njit(**_OPT)
def _form(M: NDArray[np.float64], x0: float, x1: float, x2: float) -> float:
    """float(x @ M @ x) as numpy computes it: the row vector x @ M, then its dot with x."""
    c0 = _dot3(x0, x1, x2, M[0, 0], M[1, 0], M[2, 0])
    c1 = _dot3(x0, x1, x2, M[0, 1], M[1, 1], M[2, 1])
    c2 = _dot3(x0, x1, x2, M[0, 2], M[1, 2], M[2, 2])
    return _dot3(c0, c1, c2, x0, x1, x2)


@njit(**_OPT)
def _floor0(x: float) -> float:
    """Python's max(x, 0.0): x unless 0.0 > x (so -0.0 and NaN stay as they are)."""
    return 0.0 if 0.0 > x else x


@njit(**_OPT)
def pair_floats(
    r_a: NDArray[np.float64],
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    M_aa: NDArray[np.float64],
    M_s: NDArray[np.float64],
    M_dd: NDArray[np.float64],
    p: NDArray[np.float64],
    s: float,
    close_range: bool,
    C: float,
    mh: float,
    split: float,
    budget_near: float,
    budget_far: float,
    ssm_time: float,
) -> tuple[float, bool, float, float, float, float, float]:
    """binding.pair_terms' floats of the pair of point p (3,) [m] at s on one segment's rows
    (SegmentRow, each (3,) or (3, 3)): (d [m], near, d_eff [m], v [m/s], m_R^-1 [1/kg], ssm
    [m/s], pfl [m/s]). C: the rule's region constant (0 without PFL); budget_near/far: the
    rule's budget [m] on each side of split [m]; ssm_time [s]."""
    e, w, M = pair_geometry(r_a, L, w_a, dw, M_aa, M_s, M_dd, p, s)  # binding.pair_at
    e0, e1, e2 = e[0], e[1], e[2]
    w0, w1, w2 = w[0], w[1], w[2]
    d = math.sqrt(_dot3(e0, e1, e2, e0, e1, e2))
    near = d <= split
    d_eff = d - (budget_near if near else budget_far)
    if close_range:
        speed = math.sqrt(_dot3(w0, w1, w2, w0, w1, w2))
        if speed > 0:
            u0, u1, u2 = w0 / speed, w1 / speed, w2 / speed
        else:
            u0, u1, u2 = 0.0, 0.0, 0.0
        mr_inv = _form(M, u0, u1, u2)
        v, ssm = speed, 0.0
    else:
        if d > 0:
            n0, n1, n2 = e0 / d, e1 / d, e2 / d
        else:  # binding._axis: L / |L| (np.linalg.norm: the square root of L . L)
            norm = math.sqrt(_dot3(L[0], L[1], L[2], L[0], L[1], L[2]))
            if norm > 0:
                n0, n1, n2 = L[0] / norm, L[1] / norm, L[2] / norm
            else:
                n0, n1, n2 = 0.0, 0.0, 0.0
        mr_inv = _form(M, n0, n1, n2)
        v = _dot3(n0, n1, n2, w0, w1, w2)
        if d == 0:
            v = abs(v)
        ssm = _floor0(d_eff) / ssm_time
    pfl = C * math.sqrt(_floor0(mr_inv + mh))
    return d, near, d_eff, v, mr_inv, ssm, pfl


def warm_up() -> None:
    """Compile (or load from the cache) on a tiny state, so a numba problem shows at load."""
    _warm_up_shared()
    r = np.zeros((1, 3))
    J = np.zeros((1, 3, 2))
    state_bounds(r, r.copy(), J, J.copy(), np.eye(2), 1e-6)
    v = np.zeros(3)
    M = np.zeros((3, 3))
    for close in (True, False):
        pair_floats(v, v, v, v, M, M, M, v, 0.5, close, 1.0, 0.0, 0.5, 0.0, 0.0, 0.25)
