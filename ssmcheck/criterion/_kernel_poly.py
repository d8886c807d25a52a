"""Compiled real-root isolation of small polynomials on an interval (numba), for the kernel.

Used by _kernel_pair.py to find every stationary point of the ratio in [0, 1]: the roots of
each derivative split the interval into monotone pieces of the one below, and a piece with a
sign change holds exactly one root (safeguarded Newton / bisection). Any candidate that is not a
true root only adds an evaluation point, which can never overestimate a maximum.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

_OPT: dict[str, Any] = dict(cache=True, fastmath=False, nogil=True, error_model="numpy")


@njit(**_OPT)
def _horner(c: NDArray[np.float64], n: int, x: float) -> float:
    """c[0] + c[1] x + ... + c[n] x^n."""
    v = c[n]
    for i in range(n - 1, -1, -1):
        v = v * x + c[i]
    return v


@njit(**_OPT)
def _bracket_root(c: NDArray[np.float64], n: int, a: float, b: float, fa: float) -> float:
    """Root of c (degree n) in [a, b], f(a) = fa and f(b) of opposite sign: safeguarded Newton."""
    x = 0.5 * (a + b)
    for _ in range(200):
        f = c[n]
        df = 0.0
        for i in range(n - 1, -1, -1):
            df = df * x + f
            f = f * x + c[i]
        if f == 0.0:
            return x
        if (f < 0.0) == (fa < 0.0):
            a = x
            fa = f
        else:
            b = x
        if b - a <= 4.5e-16 * max(abs(a), abs(b)) + 1e-300:
            return x
        xn = x - f / df if df != 0.0 else 0.5 * (a + b)
        if not (xn > a and xn < b):
            xn = 0.5 * (a + b)
        elif abs(xn - x) <= 4.5e-16 * (abs(x) + 1.0):
            return xn
        x = xn
    return x


@njit(**_OPT)
def _push(buf: NDArray[np.float64], count: int, x: float) -> int:
    if count > 0 and buf[count - 1] == x:
        return count
    if count < buf.shape[0]:
        buf[count] = x
        count += 1
    return count


@njit(**_OPT)
def _interval_roots(
    c: NDArray[np.float64],
    n: int,
    lo: float,
    hi: float,
    chain: NDArray[np.float64],
    prev: NDArray[np.float64],
    cur: NDArray[np.float64],
    out: NDArray[np.float64],
) -> int:
    """Real roots of c (degree <= n) in [lo, hi] and of its derivative, into out; returns count.

    The k-th derivative's roots split [lo, hi] into monotone pieces of the (k-1)-th; a piece
    with a sign change holds exactly one root. Identically-zero levels add only lo and hi.
    """
    if n <= 0:
        return 0
    for j in range(n + 1):
        chain[0, j] = c[j]
    for k in range(1, n + 1):
        for j in range(n - k + 1):
            chain[k, j] = chain[k - 1, j + 1] * (j + 1)
    nprev = 0
    a1, b1 = chain[n - 1, 0], chain[n - 1, 1]
    if b1 != 0.0:
        r = -a1 / b1
        if r >= lo and r <= hi:
            prev[0] = r
            nprev = 1
    nout = 0
    if n == 1:
        for i in range(nprev):
            out[nout] = prev[i]
            nout += 1
        return nout
    for k in range(n - 2, -1, -1):
        deg = n - k
        poly = chain[k]
        if k == 0:  # roots of F' are candidates too
            for i in range(nprev):
                nout = _push(out, nout, prev[i])
        ncur = 0
        xl = lo
        fl = _horner(poly, deg, lo)
        for i in range(nprev + 1):
            xr = prev[i] if i < nprev else hi
            fr = _horner(poly, deg, xr)
            if fl == 0.0:
                ncur = _push(cur, ncur, xl)
            elif fr != 0.0 and ((fl < 0.0) != (fr < 0.0)) and xr > xl:
                ncur = _push(cur, ncur, _bracket_root(poly, deg, xl, xr, fl))
            xl, fl = xr, fr
        if fl == 0.0:
            ncur = _push(cur, ncur, hi)
        for i in range(ncur):
            prev[i] = cur[i]
        nprev = ncur
    for i in range(nprev):
        if nout < out.shape[0]:
            out[nout] = prev[i]
            nout += 1
    return nout
