"""A faithful, scalar (one pair at a time) transcription of Lucci et al. (RA-L 2020), Sec. III.

Independent cross-check of the engine and a demonstration of the paper's misprints. Nothing
in the audit path calls it; it is slow (numpy scalars, numpy.roots) on purpose: it follows the
text equation by equation (docs/method.md):

    beta(s) = J_s^T r_os = y0 + y1 s,  y0 = J_a^T r_oa,  y1 = J_ba^T r_oa - J_a^T r_ba
    g(s)    = qd^T beta - |r_os|^2 / T_s = alpha2 s^2 + alpha1 s + alpha0           (11)
    (12)    g(s) <= C sqrt(Q(s)),  Q = beta^T B^-1 beta + m_H^-1 |r_os|^2 (transient contact)
    f(s)    = Q - g^2 / C^2 = gamma4 s^4 + ... + gamma0 >= 0 where g >= 0            (14)
    f'(s)   = 4 gamma4 s^3 + 3 gamma3 s^2 + 2 gamma2 s + gamma1 = 0                  (17)

with the case analysis of Sec. III-A (g <= 0 on [0, 1]: safe; otherwise check f on the one
connected sub-interval where g >= 0) and the delta-search of Algorithm 1.

``variant`` selects the printed misprints (../shared/paper/README.md):
  "corrected"           the correct formulas;
  "misprint_gamma0"     the constant term of f printed alpha0 instead of gamma0 (eq. 14);
  "misprint_gamma2"     gamma2 = y1^T B^-1 y1 - 2 (alpha1^2 + alpha0 alpha2) / C^2;
  "misprint_derivative" 3 gamma2 s instead of 2 gamma2 s in eq. (17).
Units: positions [m], velocities [m/s], T_s [s], B^-1 [1/kg], C [sqrt(N m)], m_H^-1 [1/kg].
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

VARIANTS = ("corrected", "misprint_gamma0", "misprint_gamma2", "misprint_derivative")


@dataclass(frozen=True)
class Pair:
    """One (segment, human point) pair with its robot state and limits.

    r_a, r_b: (3,) segment ends [m]; J_a, J_b: (3, n) positional Jacobians; B_inv: (n, n)
    [1/kg-ish]; qd: (n,) nominal joint velocity; p: (3,) the point r_obst [m]; C: region
    constant [sqrt(N m)]; mh: m_H^-1 [1/kg] (0: quasi-static); T: stopping time T_s [s].
    """

    r_a: np.ndarray
    r_b: np.ndarray
    J_a: np.ndarray
    J_b: np.ndarray
    B_inv: np.ndarray
    qd: np.ndarray
    p: np.ndarray
    C: float
    mh: float = 0.0
    T: float = 0.5


@dataclass(frozen=True)
class Terms:
    """y0, y1 (n,), the quadratics g and Q (ascending coefficients) for a scaled velocity."""

    y0: np.ndarray
    y1: np.ndarray
    alpha: tuple[float, float, float]  # alpha0, alpha1, alpha2
    q: tuple[float, float, float]  # Q(s) = q0 + q1 s + q2 s^2


@dataclass(frozen=True)
class SearchResult:
    """Algorithm 1's outcome: delta, iterations run, converged (m <= 0 seen)."""

    delta: float
    iterations: int
    converged: bool


def terms(pair: Pair, delta: float = 1.0) -> Terms:
    """The paper's y0, y1, alpha_i (eq. 9-11) for qd = delta * qd_n, and Q's coefficients."""
    r_oa = np.asarray(pair.p, float) - np.asarray(pair.r_a, float)
    r_ba = np.asarray(pair.r_b, float) - np.asarray(pair.r_a, float)
    J_a = np.asarray(pair.J_a, float)
    J_ba = np.asarray(pair.J_b, float) - J_a
    qd = delta * np.asarray(pair.qd, float)
    y0 = J_a.T @ r_oa
    y1 = J_ba.T @ r_oa - J_a.T @ r_ba
    a0, a1 = float(qd @ y0), float(qd @ y1)
    T = pair.T
    alpha = (a0 - float(r_oa @ r_oa) / T, a1 + 2.0 * float(r_oa @ r_ba) / T, -float(r_ba @ r_ba) / T)
    Bi = np.asarray(pair.B_inv, float)
    mh = pair.mh
    q = (
        float(y0 @ Bi @ y0) + mh * float(r_oa @ r_oa),
        2.0 * float(y0 @ Bi @ y1) - 2.0 * mh * float(r_oa @ r_ba),
        float(y1 @ Bi @ y1) + mh * float(r_ba @ r_ba),
    )
    return Terms(y0, y1, alpha, q)


def gammas(t: Terms, C: float, variant: str = "corrected") -> np.ndarray:
    """(gamma0, ..., gamma4) of f(s) = Q - g^2/C^2 (eq. 14), as printed for a misprint variant."""
    _check_variant(variant)
    a0, a1, a2 = t.alpha
    q0, q1, q2 = t.q
    c2 = C * C
    g4 = -a2 * a2 / c2
    g3 = -2.0 * a1 * a2 / c2
    if variant == "misprint_gamma2":
        g2 = q2 - 2.0 * (a1 * a1 + a0 * a2) / c2
    else:
        g2 = q2 - (a1 * a1 + 2.0 * a0 * a2) / c2
    g1 = q1 - 2.0 * a0 * a1 / c2
    g0 = a0 if variant == "misprint_gamma0" else q0 - a0 * a0 / c2
    return np.array([g0, g1, g2, g3, g4])


def derivative(gam: np.ndarray, variant: str = "corrected") -> np.ndarray:
    """Coefficients (ascending) of df/ds, eq. (17); the misprint writes 3 gamma2 s."""
    k2 = 3.0 if variant == "misprint_derivative" else 2.0
    return np.array([gam[1], k2 * gam[2], 3.0 * gam[3], 4.0 * gam[4]])


def positive_interval(alpha: tuple[float, float, float]) -> tuple[float, float] | None:
    """The connected sub-interval [lo, hi] of [0, 1] where g >= 0 (None: g < 0 on all of it).

    alpha2 = -|r_ba|^2/T_s <= 0, so {g >= 0} is one interval (Fig. 3) bounded by the roots of
    g, clipped to [0, 1]. None is case 1 (the link is safe); [0, 1] with g >= 0 is case 3;
    anything else is case 2, the "truncated" link.
    """
    a0, a1, a2 = alpha
    if a2 == 0.0:
        if a1 == 0.0:
            return (0.0, 1.0) if a0 >= 0 else None
        r = -a0 / a1
        lo, hi = (max(r, 0.0), 1.0) if a1 > 0 else (0.0, min(r, 1.0))
    else:
        disc = a1 * a1 - 4.0 * a2 * a0
        if disc < 0:
            return None
        r1, r2 = sorted(float(x.real) for x in np.roots([a2, a1, a0]))
        lo, hi = max(r1, 0.0), min(r2, 1.0)
    return (lo, hi) if lo <= hi else None


def stationary_points(gam: np.ndarray, lo: float, hi: float, variant: str = "corrected") -> list[float]:
    """Real roots of eq. (17) in [lo, hi] (numpy.roots on the cubic)."""
    d = derivative(gam, variant)
    if not np.any(d):
        return []
    coeffs = np.trim_zeros(d[::-1], "f")
    if coeffs.size < 2:
        return []
    out = []
    for r in np.roots(coeffs):
        if abs(r.imag) <= 1e-9 * (1 + abs(r.real)) and lo <= r.real <= hi:
            out.append(float(r.real))
    return out


def f_min(pair: Pair, delta: float, lo: float, hi: float, variant: str = "corrected") -> tuple[float, float]:
    """(min f, argmin s) over M = {lo, hi} U SP (eq. 16) on [lo, hi]."""
    t = terms(pair, delta)
    gam = gammas(t, pair.C, variant)
    cands = [lo, hi, *stationary_points(gam, lo, hi, variant)]
    vals = [_poly(gam, s) for s in cands]
    i = int(np.argmin(vals))
    return float(vals[i]), float(cands[i])


def feasible(delta: float, pair: Pair, variant: str = "corrected") -> bool:
    """Whether qd = delta qd_n satisfies (12) for all s in [0, 1], by the case analysis + (15).

    C = 0 (no PFL allowance): (12) reads g <= 0, so feasible iff g <= 0 on [0, 1].
    """
    t = terms(pair, delta)
    interval = positive_interval(t.alpha)
    if interval is None:
        return True  # case 1: g <= 0 on [0, 1]
    lo, hi = interval
    if pair.C == 0:
        return max(_poly(t.alpha, s) for s in _g_candidates(t.alpha, lo, hi)) <= 0
    fmin, _ = f_min(pair, delta, lo, hi, variant)
    return fmin >= 0


def algorithm1(pair: Pair, restrict: bool = True, k_max: int = 5, variant: str = "corrected") -> SearchResult:
    """Algorithm 1 (delta-SEARCH). restrict=False: line 4 as printed (argmin f over all [0, 1]).

    restrict=True: line 4 takes the argmin over the sub-interval where g >= 0, and a delta
    with g < 0 everywhere is accepted (case 1). Beyond the printed text, the loop also stops
    when delta no longer decreases in floating point (converged=True then: the iterate is a
    fixed point). Line 11 returns whatever delta it has after k_max iterations, as printed.
    """
    if pair.C == 0:
        raise ValueError("Algorithm 1 needs C > 0 (f divides by C^2)")
    delta = 1.0
    for k in range(1, k_max + 1):
        t = terms(pair, delta)
        if restrict:
            interval = positive_interval(t.alpha)
            if interval is None:
                return SearchResult(delta, k, True)
            lo, hi = interval
        else:
            lo, hi = 0.0, 1.0
        _, s = f_min(pair, delta, lo, hi, variant)
        A, m = _slack(pair, t, delta, s)
        if m <= 0:
            return SearchResult(delta, k, True)
        new = A / (A + m) * delta
        if not new < delta:
            return SearchResult(delta, k, True)
        delta = new
    return SearchResult(delta, k_max, False)


def pair_delta(pair: Pair, k_max: int = 200) -> float:
    """The corrected, restricted Algorithm 1 iterated to convergence (raises if it does not)."""
    res = algorithm1(pair, restrict=True, k_max=k_max)
    if not res.converged:
        raise RuntimeError(f"Algorithm 1 did not converge in {k_max} iterations")
    return res.delta


def _slack(pair: Pair, t: Terms, delta: float, s: float) -> tuple[float, float]:
    """A(s*) = |r_os|^2/T + C sqrt(beta^T B^-1 beta + m_H^-1 |r_os|^2) and m = qd^T beta - A."""
    r_os = np.asarray(pair.p, float) - (
        np.asarray(pair.r_a, float) + s * (np.asarray(pair.r_b, float) - np.asarray(pair.r_a, float))
    )
    beta = t.y0 + s * t.y1
    Q = float(beta @ np.asarray(pair.B_inv, float) @ beta) + pair.mh * float(r_os @ r_os)
    A = float(r_os @ r_os) / pair.T + pair.C * math.sqrt(max(Q, 0.0))
    m = float(delta * np.asarray(pair.qd, float) @ beta) - A
    return A, m


def _g_candidates(alpha: Sequence[float], lo: float, hi: float) -> list[float]:
    a0, a1, a2 = alpha
    out = [lo, hi]
    if a2 != 0:
        v = -a1 / (2.0 * a2)
        if lo <= v <= hi:
            out.append(v)
    return out


def _poly(c: Sequence[float] | NDArray[np.float64], s: float) -> float:
    """Ascending-coefficient polynomial at s (Horner)."""
    out = 0.0
    for x in reversed(list(c)):
        out = out * s + float(x)
    return out


def _check_variant(variant: str) -> None:
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}; expected one of {VARIANTS}")
