"""Compiled per-segment terms (numba): L, w_a, dw and the blocks of M(s) = J_s B^-1 J_s^T with the
rigidity check (as terms.segment_terms), and the speeds at the binding pair (as
engine.binding_speeds).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ._kernel_poly import _OPT

# ----------------------------------------------------------------------------- per-cycle setup


@njit(**_OPT)
def segment_arrays(
    r_a: NDArray[np.float64],
    r_b: NDArray[np.float64],
    J_a: NDArray[np.float64],
    J_b: NDArray[np.float64],
    B_inv: NDArray[np.float64],
    qd: NDArray[np.float64],
    rigidity_tolerance: float,
) -> tuple[
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    int,
]:
    """terms.segment_terms without numpy overhead: (L, w_a, dw, M_aa, M_s, M_dd, bad), bad the
    first segment failing the rigidity check (J_b - J_a)^T L = 0 (terms.check_rigid), or -1."""
    S = r_a.shape[0]
    n = qd.shape[0]
    L = np.empty((S, 3))
    w_a = np.empty((S, 3))
    dw = np.empty((S, 3))
    Maa = np.empty((S, 3, 3))
    Mad = np.empty((S, 3, 3))
    Mdd = np.empty((S, 3, 3))
    Ms = np.empty((S, 3, 3))
    dJ = np.empty((3, n))
    JaB = np.empty((3, n))
    dJB = np.empty((3, n))
    bad = -1
    for k in range(S):
        for i in range(3):
            L[k, i] = r_b[k, i] - r_a[k, i]
            wa = 0.0
            wd = 0.0
            for j in range(n):
                dJ[i, j] = J_b[k, i, j] - J_a[k, i, j]
                wa += J_a[k, i, j] * qd[j]
                wd += dJ[i, j] * qd[j]
            w_a[k, i] = wa
            dw[k, i] = wd
        for i in range(3):
            for j in range(n):
                xa = 0.0
                xd = 0.0
                for m in range(n):
                    xa += J_a[k, i, m] * B_inv[m, j]
                    xd += dJ[i, m] * B_inv[m, j]
                JaB[i, j] = xa
                dJB[i, j] = xd
        for i in range(3):
            for j in range(3):
                aa = 0.0
                ad = 0.0
                dd = 0.0
                for m in range(n):
                    aa += JaB[i, m] * J_a[k, j, m]
                    ad += JaB[i, m] * dJ[j, m]
                    dd += dJB[i, m] * dJ[j, m]
                Maa[k, i, j] = aa
                Mad[k, i, j] = ad
                Mdd[k, i, j] = dd
        for i in range(3):
            for j in range(3):
                Ms[k, i, j] = Mad[k, i, j] + Mad[k, j, i]
        res2 = 0.0
        fro2 = 0.0
        for j in range(n):
            r = dJ[0, j] * L[k, 0] + dJ[1, j] * L[k, 1] + dJ[2, j] * L[k, 2]
            res2 += r * r
            for i in range(3):
                fro2 += dJ[i, j] * dJ[i, j]
        scale = math.sqrt(L[k, 0] ** 2 + L[k, 1] ** 2 + L[k, 2] ** 2) * (math.sqrt(fro2) + 1e-12)
        if bad < 0 and math.sqrt(res2) > rigidity_tolerance * scale + 1e-12:
            bad = k
    return L, w_a, dw, Maa, Mad, Ms, Mdd, bad


@njit(**_OPT)
def binding_speeds(
    r_a: NDArray[np.float64],
    L: NDArray[np.float64],
    w_a: NDArray[np.float64],
    dw: NDArray[np.float64],
    Maa: NDArray[np.float64],
    Ms: NDArray[np.float64],
    Mdd: NDArray[np.float64],
    k: int,
    px: float,
    py: float,
    pz: float,
    C: float,
    mh: float,
    T: float,
    s: float,
    pfl: bool,
) -> tuple[float, float]:
    """engine.binding_speeds: (v, allowed) [m/s] at the binding pair."""
    w0 = w_a[k, 0] + s * dw[k, 0]
    w1 = w_a[k, 1] + s * dw[k, 1]
    w2 = w_a[k, 2] + s * dw[k, 2]
    M = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            M[i, j] = Maa[k, i, j] + s * (Ms[k, i, j] + s * Mdd[k, i, j])
    if pfl:
        speed = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
        if speed == 0:
            return 0.0, np.nan
        u0, u1, u2 = w0 / speed, w1 / speed, w2 / speed
        return speed, C * math.sqrt(max(_form(M, u0, u1, u2) + mh, 0.0))
    e0 = px - (r_a[k, 0] + s * L[k, 0])
    e1 = py - (r_a[k, 1] + s * L[k, 1])
    e2 = pz - (r_a[k, 2] + s * L[k, 2])
    d = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    if d == 0:
        nl = math.sqrt(L[k, 0] ** 2 + L[k, 1] ** 2 + L[k, 2] ** 2)
        if nl > 0:
            n0, n1, n2 = L[k, 0] / nl, L[k, 1] / nl, L[k, 2] / nl
        else:
            n0, n1, n2 = 0.0, 0.0, 0.0
        v = abs(n0 * w0 + n1 * w1 + n2 * w2)
        return v, C * math.sqrt(max(_form(M, n0, n1, n2) + mh, 0.0))
    n0, n1, n2 = e0 / d, e1 / d, e2 / d
    v = n0 * w0 + n1 * w1 + n2 * w2
    return v, d / T + C * math.sqrt(max(_form(M, n0, n1, n2) + mh, 0.0))


@njit(**_OPT)
def _form(M: NDArray[np.float64], x0: float, x1: float, x2: float) -> float:
    return (
        x0 * (M[0, 0] * x0 + M[0, 1] * x1 + M[0, 2] * x2)
        + x1 * (M[1, 0] * x0 + M[1, 1] * x1 + M[1, 2] * x2)
        + x2 * (M[2, 0] * x0 + M[2, 1] * x1 + M[2, 2] * x2)
    )
