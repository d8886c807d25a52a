"""The numpy path of the paper's criterion (engine.py): the combined and SSM-alone maxima over
every (segment, point) pair, culled and solved exactly in one batch (ratio.py), and the speeds at
the binding pair. The compiled kernel computes the same in loops (_kernel_numba.py); this path
serves the cycles it hands back and SSMCHECK_KERNEL=numpy.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .cull import _cull
from .pairs import PairGeometry, _on_segment_limits
from .ratio import maximize_pairs
from .terms import SegmentTerms


def _pairs_max(
    seg: SegmentTerms,
    pairs: PairGeometry,
    C: NDArray[np.float64],
    mh: NDArray[np.float64],
    T: float,
    cull: bool,
) -> tuple[
    tuple[float, str, tuple[int, int, float] | None], tuple[float, str, tuple[int, int, float] | None], int
]:
    """Combined and SSM-alone maxima over all pairs, culled, solved in one exact batch.

    Returns ((u, "combined", binding), (u_ssm, "ssm", binding_ssm), n_fallback); binding is
    (segment, point, s) or None when nothing approaches.
    """
    zeros = np.zeros_like(C)
    limits: list[tuple[float, tuple[int, int, float] | None]] = [(-np.inf, None), (-np.inf, None)]
    if np.any(pairs.on_segment):
        limits = [
            _on_segment_limits(seg, pairs, C, mh, False),
            _on_segment_limits(seg, pairs, zeros, zeros, True),
        ]
    approaching = pairs.a_max > 0
    if not np.any(approaching):
        return (
            (max(0.0, limits[0][0]), "combined", limits[0][1] if limits[0][0] > 0 else None),
            (max(0.0, limits[1][0]), "ssm", limits[1][1] if limits[1][0] > 0 else None),
            0,
        )
    cand = approaching & ~pairs.on_segment
    with np.errstate(divide="ignore", invalid="ignore"):
        ub1 = np.where(cand, T * pairs.a_max / pairs.D_min, -np.inf)
    if cull:
        si_c, pj_c = _cull(seg, pairs, C, mh, T, cand, ub1, False)
        si_s, pj_s = _cull(seg, pairs, zeros, zeros, T, cand, ub1, True)
    else:
        si_c, pj_c = np.nonzero(cand)
        si_s, pj_s = si_c, pj_c
    si = np.concatenate([si_c, si_s])
    pj = np.concatenate([pj_c, pj_s])
    C_k = np.concatenate([C[pj_c], np.zeros(pj_s.size)])
    mh_k = np.concatenate([mh[pj_c], np.zeros(pj_s.size)])
    u, s_star, nfb = maximize_pairs(seg, si, pairs.e0(si, pj), C_k, mh_k, T)
    out = []
    for part, kind, (limit_u, limit_b) in (
        (slice(0, si_c.size), "combined", limits[0]),
        (slice(si_c.size, si.size), "ssm", limits[1]),
    ):
        best_u, binding = 0.0, None
        uu = u[part]
        if uu.size:
            i = int(np.argmax(uu))
            if uu[i] > 0:
                best_u = float(uu[i])
                binding = (int(si[part][i]), int(pj[part][i]), float(s_star[part][i]))
        if limit_u > best_u:
            best_u, binding = float(limit_u), limit_b
        out.append((best_u, kind, binding))
    return out[0], out[1], nfb


def binding_speeds(
    seg: SegmentTerms, si: int, p: NDArray[np.float64], C: float, mh: float, T: float, s: float, kind: str
) -> tuple[float, float]:
    """(v, allowed) [m/s] at the binding pair: approach speed and combined bound, or PFL speeds."""
    e = p - (seg.r_a[si] + s * seg.L[si])
    w = seg.w_a[si] + s * seg.dw[si]
    M = seg.M_aa[si] + s * (seg.M_s[si] + s * seg.M_dd[si])
    if kind == "pfl":
        speed = float(np.linalg.norm(w))
        if speed == 0:
            return 0.0, math.nan
        u = w / speed
        return speed, float(C * math.sqrt(max(float(u @ M @ u) + mh, 0.0)))
    d = float(np.linalg.norm(e))
    if d == 0:
        L = seg.L[si]
        n = L / np.linalg.norm(L) if np.linalg.norm(L) > 0 else np.zeros(3)
        v = abs(float(n @ w))
        return v, float(C * math.sqrt(max(float(n @ M @ n) + mh, 0.0)))
    n = e / d
    v = float(n @ w)
    return v, float(d / T + C * math.sqrt(max(float(n @ M @ n) + mh, 0.0)))
