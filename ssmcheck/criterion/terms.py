"""Per-segment and per-pair terms of the bound, and the ratio v/allowed evaluated directly.

Notation (docs/method.md): segment ends r_a, r_b, L = r_b - r_a; a human point p,
e0 = p - r_a, e(s) = e0 - s L; point velocity w(s) = w_a + s dw with w_a = J_a qd,
dw = (J_b - J_a) qd; M(s) = J_s B^-1 J_s^T = M_aa + s (M_ad + M_ad^T) + s^2 M_dd.

For a pair, with d(s) = |e(s)|:
    v(s) * d(s)       = alpha(s) = e . w                  (linear in s for a rigid segment)
    allowed(s) * d(s) = D(s)/T_s + C sqrt(Q(s))           D = e . e, Q = e^T M e + m_H^-1 D
    ratio(s)          = v / allowed = alpha / (D/T_s + C sqrt(Q))
The distance d cancels, so the ratio is finite everywhere except where d = 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .types import RobotState

#: Relative tolerance of the rigid-segment identity (J_b - J_a)^T (r_b - r_a) = 0.
RIGIDITY_TOLERANCE = 1e-6


class NonRigidSegmentError(ValueError):
    """A segment whose far end is not fixed in the body of its near end."""


@dataclass(frozen=True)
class SegmentTerms:
    """Quantities of every segment that do not depend on the human point.

    L, w_a, dw: (S, 3) [m], [m/s], [m/s]. M_aa, M_ad, M_dd: (S, 3, 3) blocks of J B^-1 J^T [1/kg].
    """

    r_a: np.ndarray
    L: np.ndarray
    w_a: np.ndarray
    dw: np.ndarray
    M_aa: np.ndarray
    M_ad: np.ndarray
    M_dd: np.ndarray

    @property
    def M_s(self) -> np.ndarray:
        """M_ad + M_ad^T: the linear coefficient of M(s)."""
        return self.M_ad + np.swapaxes(self.M_ad, 1, 2)


class CompiledTerms(NamedTuple):
    """The SegmentTerms of one (state, qd) from the compiled kernel, with its M_s (S, 3, 3) [1/kg]."""

    seg: SegmentTerms
    M_s: np.ndarray


def segment_terms(state: RobotState, qd: np.ndarray, *, rigid: bool = False) -> SegmentTerms:
    """Build SegmentTerms for a configuration and a joint velocity qd (n,) [rad/s].

    rigid=True skips check_rigid, for a state whose rigidity the caller has already proven
    (velocities.py: the compiled check, with a margin that rounding cannot cross).
    """
    qd = np.asarray(qd, dtype=float)
    J_a = np.asarray(state.J_a, dtype=float)
    dJ = np.asarray(state.J_b, dtype=float) - J_a
    L = np.asarray(state.r_b, dtype=float) - np.asarray(state.r_a, dtype=float)
    if not rigid:
        check_rigid(L, dJ)
    B_inv = np.asarray(state.B_inv, dtype=float)
    JaB = J_a @ B_inv
    dJB = dJ @ B_inv
    return SegmentTerms(
        r_a=np.asarray(state.r_a, dtype=float),
        L=L,
        w_a=J_a @ qd,
        dw=dJ @ qd,
        M_aa=JaB @ np.swapaxes(J_a, 1, 2),
        M_ad=JaB @ np.swapaxes(dJ, 1, 2),
        M_dd=dJB @ np.swapaxes(dJ, 1, 2),
    )


def check_rigid(L: np.ndarray, dJ: np.ndarray) -> None:
    """Raise NonRigidSegmentError unless (J_b - J_a)^T L vanishes for every segment."""
    residual = np.linalg.norm(np.einsum("sij,si->sj", dJ, L), axis=1)
    scale = np.linalg.norm(L, axis=1) * (np.linalg.norm(dJ, axis=(1, 2)) + 1e-12)
    bad = residual > RIGIDITY_TOLERANCE * scale + 1e-12
    if np.any(bad):
        raise NonRigidSegmentError(
            f"segment {int(np.argmax(bad))} is not rigid: (J_b - J_a)^T (r_b - r_a) != 0"
        )


def closest_parameter(e0: np.ndarray, L: np.ndarray) -> np.ndarray:
    """s in [0, 1] of the segment point closest to each point: e0 (..., 3), L broadcastable."""
    LL = np.sum(L * L, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(LL > 0, np.sum(e0 * L, axis=-1) / np.where(LL > 0, LL, 1.0), 0.0)
    return np.clip(s, 0.0, 1.0)


def ratio_at(
    seg: SegmentTerms,
    si: np.ndarray,
    e0: np.ndarray,
    C: np.ndarray,
    mh: np.ndarray,
    s: np.ndarray,
    stopping_time: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Evaluate the combined ratio directly at parameters s (K, J) for K pairs.

    si: (K,) segment index of each pair; e0: (K, 3); C, mh: (K,). Returns (ratio, alpha, D, Q),
    each (K, J). Where d = 0 the ratio is NaN (handled by the caller's limit candidates).
    With C = 0 this is the SSM-alone ratio T_s alpha / D.
    """
    L = seg.L[si][:, None, :]
    e = e0[:, None, :] - s[..., None] * L
    w = seg.w_a[si][:, None, :] + s[..., None] * seg.dw[si][:, None, :]
    alpha = np.sum(e * w, axis=-1)
    D = np.sum(e * e, axis=-1)
    Q = quad_form_M(seg, si, e, s) + mh[:, None] * D
    np.maximum(Q, 0.0, out=Q)
    den = D / stopping_time + C[:, None] * np.sqrt(Q)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(den > 0, alpha / np.where(den > 0, den, 1.0), np.where(alpha > 0, np.inf, np.nan))
    ratio = np.where((den <= 0) & (D <= 0), np.nan, ratio)
    return ratio, alpha, D, Q


def quad_form_M(seg: SegmentTerms, si: np.ndarray, e: np.ndarray, s: np.ndarray) -> np.ndarray:
    """e^T M(s) e for e (K, J, 3) at s (K, J), M(s) of segment si[k]."""
    Maa = seg.M_aa[si]
    Ms = seg.M_s[si]
    Mdd = seg.M_dd[si]
    qa = np.einsum("kji,kil,kjl->kj", e, Maa, e)
    qs = np.einsum("kji,kil,kjl->kj", e, Ms, e)
    qd = np.einsum("kji,kil,kjl->kj", e, Mdd, e)
    return qa + s * (qs + s * qd)
