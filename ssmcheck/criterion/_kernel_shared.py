"""Compiled helpers of velocities.py (numba): what one robot state's velocities share.

- state_summary: one pass over a state for the checks evaluate_cycle repeats per velocity (all
  inputs finite, the reach of the far-point test, the largest |J| for the overflow bound) and
  a rigidity proof with a margin that no rounding of numpy's own check can cross.
- pair_geometry: e, w and M at s* of the binding pair, binding.pair_at's elementwise numpy
  operations (one rounding each, in the same order: equal to the bit) in one call.
- velocity_arrays: w_a = J_a qd and dw = (J_b - J_a) qd of a further velocity of a state whose
  blocks _kernel_segments.segment_arrays already computed; the sums are segment_arrays' own,
  term by term in the same order (no fastmath: nothing is reassociated), equal to the bit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ._kernel_poly import _OPT

#: A segment counts as clearly rigid when its residual is below this fraction of the threshold
#: of terms.check_rigid: the roundings of two summation orders differ by ~1e-15 of the scale,
#: the threshold is 1e-6 of it, so numpy's check passes too.
RIGID_MARGIN = 0.5
#: Above this scale [m^2/rad] the margin argument is not used (numpy's check decides).
RIGID_SCALE_LIMIT = 1e150


@njit(**_OPT)
def _all_finite(a: NDArray[np.float64]) -> bool:
    for x in a.ravel():
        if not math.isfinite(x):
            return False
    return True


@njit(**_OPT)
def _largest(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    top = 0.0
    for x in a.ravel():
        top = max(top, abs(x))
    for x in b.ravel():
        top = max(top, abs(x))
    return top


@njit(**_OPT)
def _clearly_rigid(
    r_a: NDArray[np.float64],
    r_b: NDArray[np.float64],
    J_a: NDArray[np.float64],
    J_b: NDArray[np.float64],
    tolerance: float,
) -> bool:
    """Every segment's residual |(J_b - J_a)^T L| at most RIGID_MARGIN of check_rigid's bound."""
    n = J_a.shape[2]
    for k in range(r_a.shape[0]):
        L0, L1, L2 = r_b[k, 0] - r_a[k, 0], r_b[k, 1] - r_a[k, 1], r_b[k, 2] - r_a[k, 2]
        res2 = 0.0
        fro2 = 0.0
        for j in range(n):
            d0 = J_b[k, 0, j] - J_a[k, 0, j]
            d1 = J_b[k, 1, j] - J_a[k, 1, j]
            d2 = J_b[k, 2, j] - J_a[k, 2, j]
            r = d0 * L0 + d1 * L1 + d2 * L2
            res2 += r * r
            fro2 += d0 * d0 + d1 * d1 + d2 * d2
        scale = math.sqrt(L0 * L0 + L1 * L1 + L2 * L2) * (math.sqrt(fro2) + 1e-12)
        if not (scale < RIGID_SCALE_LIMIT and math.sqrt(res2) <= RIGID_MARGIN * (tolerance * scale + 1e-12)):
            return False
    return True


@njit(**_OPT)
def state_summary(
    r_a: NDArray[np.float64],
    r_b: NDArray[np.float64],
    J_a: NDArray[np.float64],
    J_b: NDArray[np.float64],
    B_inv: NDArray[np.float64],
    tolerance: float,
) -> tuple[bool, float, float, bool]:
    """(finite, reach [m], j_max, clearly_rigid): every value finite; max |coordinate| of the
    segment ends; max |J| [m/rad]; every segment clearly rigid (only meaningful when finite)."""
    finite = (
        _all_finite(r_a) and _all_finite(r_b) and _all_finite(J_a) and _all_finite(J_b) and _all_finite(B_inv)
    )
    if not finite:
        return False, 0.0, 0.0, False
    return True, _largest(r_a, r_b), _largest(J_a, J_b), _clearly_rigid(r_a, r_b, J_a, J_b, tolerance)


@njit(**_OPT)
def velocity_arrays(
    J_a: NDArray[np.float64], J_b: NDArray[np.float64], qd: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(w_a, dw), each (S, 3) [m/s]: segment_arrays' w_a and dw for J_a, J_b (S, 3, n), qd (n,)."""
    S = J_a.shape[0]
    n = qd.shape[0]
    w_a = np.empty((S, 3))
    dw = np.empty((S, 3))
    for k in range(S):
        for i in range(3):
            wa = 0.0
            wd = 0.0
            for j in range(n):
                wa += J_a[k, i, j] * qd[j]
                wd += (J_b[k, i, j] - J_a[k, i, j]) * qd[j]
            w_a[k, i] = wa
            dw[k, i] = wd
    return w_a, dw


@njit(**_OPT)
def pair_geometry(
    r_a: NDArray[np.float64],
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    M_aa: NDArray[np.float64],
    M_s: NDArray[np.float64],
    M_dd: NDArray[np.float64],
    p: NDArray[np.float64],
    s: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """binding.pair_at: e = p - (r_a + s L), w = w_a + s dw (3,), M = M_aa + s (M_s + s M_dd)."""
    e = np.empty(3)
    w = np.empty(3)
    M = np.empty((3, 3))
    for i in range(3):
        e[i] = p[i] - (r_a[i] + s * L[i])
        w[i] = w_a[i] + s * dw[i]
        for j in range(3):
            M[i, j] = M_aa[i, j] + s * (M_s[i, j] + s * M_dd[i, j])
    return e, w, M


def warm_up() -> None:
    """Compile (or load from the cache) on a tiny state, so a numba problem shows at load."""
    r = np.zeros((1, 3))
    J = np.zeros((1, 3, 2))
    state_summary(r, r.copy(), J, J.copy(), np.eye(2), 1e-6)
    velocity_arrays(J, J.copy(), np.ones(2))
    v = np.zeros(3)
    M = np.zeros((3, 3))
    pair_geometry(v, v, v, v, M, M, M, v, 0.5)
