"""Exact per-pair geometry of a cycle (all (segment, point) pairs at once) and the one-sided
limits of the ratio where a point lies exactly on a segment (docs/method.md §6)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .terms import SegmentTerms


class PairGeometry:
    """Exact per-pair quantities for all (segment, point) pairs, as (S, P) arrays.

    e0 = p - r_a (three coordinate arrays), D_min the squared distance to the segment [m^2],
    dist [m], a_max = max(alpha(0), alpha(1)) [m^2/s] (alpha is linear: its max over [0, 1]).
    """

    __slots__ = ("ex", "ey", "ez", "D_min", "dist", "a_max", "on_segment")
    ex: NDArray[np.float64]
    ey: NDArray[np.float64]
    ez: NDArray[np.float64]
    D_min: NDArray[np.float64]
    dist: NDArray[np.float64]
    a_max: NDArray[np.float64]
    on_segment: NDArray[np.bool_]

    @classmethod
    def build(cls, seg: SegmentTerms, pts: np.ndarray) -> PairGeometry:
        self = cls()
        ra, L = seg.r_a, seg.L
        self.ex = pts[None, :, 0] - ra[:, 0:1]
        self.ey = pts[None, :, 1] - ra[:, 1:2]
        self.ez = pts[None, :, 2] - ra[:, 2:3]
        LL = np.sum(L * L, axis=1)
        inv_LL = np.where(LL > 0, 1.0 / np.where(LL > 0, LL, 1.0), 0.0)[:, None]
        eL = self.dot(L)
        s_cl = np.clip(eL * inv_LL, 0.0, 1.0)
        cx = self.ex - s_cl * L[:, 0:1]
        cy = self.ey - s_cl * L[:, 1:2]
        cz = self.ez - s_cl * L[:, 2:3]
        self.D_min = cx * cx + cy * cy + cz * cz
        self.dist = np.sqrt(self.D_min)
        w_b = seg.w_a + seg.dw
        alpha0 = self.dot(seg.w_a)
        alpha1 = self.dot(w_b) - np.sum(L * w_b, axis=1)[:, None]
        self.a_max = np.maximum(alpha0, alpha1)
        self.on_segment = self.D_min == 0.0
        return self

    def dot(self, v: np.ndarray) -> np.ndarray:
        """e0 . v[s] for a per-segment vector v (S, 3) -> (S, P)."""
        return self.ex * v[:, 0:1] + self.ey * v[:, 1:2] + self.ez * v[:, 2:3]

    def e0(self, si: np.ndarray, pj: np.ndarray) -> np.ndarray:
        """e0 of selected pairs, (K, 3)."""
        return np.stack([self.ex[si, pj], self.ey[si, pj], self.ez[si, pj]], axis=1)


def _on_segment_limits(
    seg: SegmentTerms, pairs: PairGeometry, C: NDArray[np.float64], mh: NDArray[np.float64], ssm: bool
) -> tuple[float, tuple[int, int, float] | None]:
    """One-sided limits of the ratio where a point lies exactly on a segment (d = 0).

    Rare (an exact zero distance), so a loop over those pairs only.
    """
    best, binding = -np.inf, None
    for si, pj in zip(*np.nonzero(pairs.on_segment)):
        e0 = pairs.e0(np.array([si]), np.array([pj]))[0]
        L = seg.L[si]
        norm_L = float(np.linalg.norm(L))
        s0 = float(np.dot(e0, L) / norm_L**2) if norm_L > 0 else 0.0
        w = seg.w_a[si] + s0 * seg.dw[si]
        speed = float(np.linalg.norm(w))
        if ssm or C[pj] == 0 or norm_L == 0:
            value = math.inf if (speed > 0 and (ssm or C[pj] == 0)) else 0.0
        else:
            Lh = L / norm_L
            M = seg.M_aa[si] + s0 * (seg.M_s[si] + s0 * seg.M_dd[si])
            den = C[pj] * math.sqrt(max(float(Lh @ M @ Lh) + mh[pj], 0.0))
            along = abs(float(Lh @ w))
            value = along / den if den > 0 else (math.inf if along > 0 else 0.0)
        if value > best:
            best, binding = value, (int(si), int(pj), s0)
    return best, binding
