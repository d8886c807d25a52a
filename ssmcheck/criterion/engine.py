"""One cycle through the combined SSM+PFL criterion (CONTRACT §4): exact, vectorised, culled.

Steps: per-segment terms; for every (segment, point) pair cheap exact quantities (distance,
approach at both ends) and an upper bound of the ratio; pairs whose bound is below a proven
lower bound of the cycle's maximum are culled; the rest are maximised exactly (ratio.py).
Close-range pairs (d < d_min) also get pure PFL on the full point speed (pfl.py), the
stricter counting. SSM alone and PFL alone are computed the same way. The utilisation is
rounded up (delta down) by SAFETY_ROUNDING relative.

Two kernels compute this (_kernel.py selects; SSMCHECK_KERNEL=auto|numba|numpy): the compiled
one (_kernel_numba.py, same mathematics fused into loops, docs/performance.md) and the numpy
path below (its maxima over pairs in numpy_pairs.py), which also serves the rare cycles the
compiled kernel hands back (a point exactly on a segment, non-finite inputs).
"""

from __future__ import annotations

import math
from types import ModuleType
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from . import _kernel
from .cull import CULL_SLACK
from .numpy_pairs import _pairs_max, binding_speeds
from .pairs import PairGeometry
from .pfl import maximize_pfl
from .rounding import SAFETY_ROUNDING, delta_from_utilisation, round_up
from .terms import (
    RIGIDITY_TOLERANCE,
    CompiledTerms,
    NonRigidSegmentError,
    SegmentTerms,
    segment_terms,
)
from .types import CycleEvaluation, HumanPoints, RobotState

__all__ = ["SAFETY_ROUNDING", "delta_from_utilisation", "evaluate_paper", "round_up"]


def evaluate_paper(
    state: RobotState,
    qd: np.ndarray,
    humans: HumanPoints,
    stopping_time: float,
    d_min: float,
    *,
    cull: bool = True,
    compiled_terms: CompiledTerms | None = None,
) -> CycleEvaluation:
    """The paper's criterion (lucci2020, no budget) on one cycle: utilisation, exact delta,
    binding pair, SSM-alone and PFL-alone deltas. evaluate.evaluate_cycle is the public entry.

    stopping_time T_s [s] > 0; d_min [m] >= 0; qd (n,) the checked joint velocity [rad/s].
    With cull=False every approaching pair is maximised exactly (same result, slower).
    compiled_terms: what _compiled_segment_terms(state, qd) returns, when the caller has it
    (velocities.py shares a state's blocks between its velocities); used with the compiled kernel.
    """
    if not stopping_time > 0:
        raise ValueError("stopping_time must be > 0")
    compiled = _kernel.numba_kernel()
    fast = None
    if compiled is not None:
        fast = compiled_terms if compiled_terms is not None else _compiled_segment_terms(compiled, state, qd)
    seg = fast[0] if fast is not None else segment_terms(state, qd)
    S, P = seg.L.shape[0], humans.n_points
    if P == 0 or S == 0:
        return _nothing(math.inf)
    pts, C, mh = humans.arrays  # contiguous float64, cached per cloud
    if compiled is not None and pts.shape == (P, 3) and C.shape == mh.shape == (P,):
        M_s = fast[1] if fast is not None else np.ascontiguousarray(seg.M_s)
        result = _evaluate_compiled(compiled, seg, M_s, humans, float(stopping_time), float(d_min), cull)
        if result is not None:
            return result
    pairs = PairGeometry.build(seg, pts)
    close = (pairs.dist < d_min) | pairs.on_segment

    pfl_u, pfl_s, pfl_rows, fallbacks = _pfl_table(seg, mh)
    u_pfl, close_u, close_binding = _pfl_values(pfl_u, pfl_s, pfl_rows, C, mh, close, pairs.dist)

    comb, ssm, nfb = _pairs_max(seg, pairs, C, mh, stopping_time, cull)
    u_comb, kind, binding = comb
    if close_u > u_comb:
        u_comb, kind, binding = close_u, "pfl", close_binding
    speeds = None
    if binding is not None and u_comb > 0:
        si, pj, s = binding
        speeds = binding_speeds(seg, si, pts[pj], C[pj], mh[pj], stopping_time, s, kind)
    fields = _assemble(float(pairs.dist.min()), u_comb, kind, binding, ssm[0], u_pfl, fallbacks + nfb, speeds)
    return CycleEvaluation(*fields)


def _compiled_segment_terms(
    kernel: ModuleType, state: RobotState, qd: NDArray[np.float64]
) -> CompiledTerms | None:
    """(SegmentTerms, M_s) through the compiled kernel, or None when the shapes do not fit (the
    numpy path then reports the problem). Raises NonRigidSegmentError like segment_terms."""
    c = np.ascontiguousarray
    r_a, r_b = c(state.r_a, dtype=float), c(state.r_b, dtype=float)
    J_a, J_b = c(state.J_a, dtype=float), c(state.J_b, dtype=float)
    B_inv, qd = c(state.B_inv, dtype=float), c(qd, dtype=float)
    if (
        r_a.ndim != 2
        or r_a.shape[1:] != (3,)
        or r_b.shape != r_a.shape
        or qd.ndim != 1
        or J_a.shape != (r_a.shape[0], 3, qd.shape[0])
        or J_b.shape != J_a.shape
        or B_inv.shape != (qd.shape[0], qd.shape[0])
    ):
        return None
    return compiled_terms_of(kernel, r_a, r_b, J_a, J_b, B_inv, qd)


def compiled_terms_of(
    kernel: ModuleType,
    r_a: NDArray[np.float64],
    r_b: NDArray[np.float64],
    J_a: NDArray[np.float64],
    J_b: NDArray[np.float64],
    B_inv: NDArray[np.float64],
    qd: NDArray[np.float64],
) -> CompiledTerms:
    """_compiled_segment_terms of C-contiguous float64 arrays of the kernel's shapes (r_a, r_b
    (S, 3) [m], J_a, J_b (S, 3, n), B_inv (n, n) [1/kg], qd (n,) [rad/s]); raises
    NonRigidSegmentError like segment_terms."""
    L, w_a, dw, M_aa, M_ad, M_s, M_dd, bad = kernel.segment_arrays(
        r_a, r_b, J_a, J_b, B_inv, qd, RIGIDITY_TOLERANCE
    )
    if bad >= 0:
        raise NonRigidSegmentError(f"segment {int(bad)} is not rigid: (J_b - J_a)^T (r_b - r_a) != 0")
    return CompiledTerms(SegmentTerms(r_a=r_a, L=L, w_a=w_a, dw=dw, M_aa=M_aa, M_ad=M_ad, M_dd=M_dd), M_s)


#: cycle_cells' hint argument when no cycle on the cloud has bound yet.
_NO_HINT = (-1, -1)


class CycleFields(NamedTuple):
    """CycleEvaluation's fields up to n_fallback, in its order (CycleEvaluation(*fields,
    binding) adds the binding pair without building the evaluation twice)."""

    utilisation: float
    delta: float
    margin: float
    segment: int
    point: int
    s_star: float
    approach_speed: float
    allowed_speed: float
    min_distance: float
    utilisation_ssm: float
    delta_ssm: float
    utilisation_pfl: float
    delta_pfl: float
    close_range: bool
    n_fallback: int


def _evaluate_compiled(
    kernel: ModuleType,
    seg: SegmentTerms,
    M_s: NDArray[np.float64],
    humans: HumanPoints,
    T: float,
    d_min: float,
    cull: bool,
) -> CycleEvaluation | None:
    """The cycle through the compiled kernel (_kernel_numba.cycle); None: use the numpy path
    (a point exactly on a segment)."""
    fields = compiled_fields(kernel, seg, M_s, humans, T, d_min, cull)
    return None if fields is None else CycleEvaluation(*fields)


def compiled_fields(
    kernel: ModuleType,
    seg: SegmentTerms,
    M_s: NDArray[np.float64],
    humans: HumanPoints,
    T: float,
    d_min: float,
    cull: bool,
    slot: int = 0,
) -> CycleFields | None:
    """_evaluate_compiled's fields (T [s], d_min [m] floats), None for the numpy path. The
    points' arrays and m_H^-1 groups come cached with humans (once per cloud, not per cycle),
    and so does the binding pair of the last cycle on this cloud with the same velocity slot
    (0 checked, 1 measured), the kernel's threshold hint (work only, never a result)."""
    c = np.ascontiguousarray
    pts, C, mh = humans.arrays
    r_a, L, w_a, dw, M_aa, M_dd = c(seg.r_a), c(seg.L), c(seg.w_a), c(seg.dw), c(seg.M_aa), c(seg.M_dd)
    cells = humans.cells if cull else None
    regions = humans.cell_regions if cells is not None else None
    if cells is not None and regions is not None:  # a bound per (segment, cell) first: the
        # same results, fewer pairs
        hints = humans.binding_hints
        out = kernel.cycle_cells(
            r_a, L, w_a, dw, M_aa, M_s, M_dd, pts, C, mh, T, d_min, *humans.mh_groups, *cells, *regions,
            *hints.get(slot, _NO_HINT),
        )  # fmt: skip
        if out[3] >= 0:
            hints[slot] = (int(out[3]), int(out[4]))
    else:
        out = kernel.cycle(
            r_a, L, w_a, dw, M_aa, M_s, M_dd, pts, C, mh, T, d_min, bool(cull), *humans.mh_groups
        )
    status, min_d, u_c, ck, cp, cs, u_s, u_p, close_u, lk, lp, ls, n_fb, _n_exact = out
    if status != 0:
        return None
    u_comb, kind = float(u_c), "combined"
    binding = (int(ck), int(cp), float(cs)) if ck >= 0 else None
    if close_u > u_comb:
        u_comb, kind, binding = float(close_u), "pfl", (int(lk), int(lp), float(ls))
    speeds = None
    if binding is not None and u_comb > 0:
        si, pj, s = binding
        speeds = kernel.binding_speeds(
            r_a,
            L,
            w_a,
            dw,
            M_aa,
            M_s,
            M_dd,
            si,
            pts[pj, 0],
            pts[pj, 1],
            pts[pj, 2],
            C[pj],
            mh[pj],
            T,
            s,
            kind == "pfl",
        )
    return _assemble(float(min_d), u_comb, kind, binding, float(u_s), float(u_p), int(n_fb), speeds)


def _pfl_values(
    pfl_u: NDArray[np.float64],
    pfl_s: NDArray[np.float64],
    pfl_rows: NDArray[np.int64],
    C: NDArray[np.float64],
    mh: NDArray[np.float64],
    close: NDArray[np.bool_],
    dist: NDArray[np.float64],
) -> tuple[float, float, tuple[int, int, float] | None]:
    """PFL-alone utilisation, and the close-range PFL candidate with its binding.

    PFL does not depend on the point, only on its segment and region (C, m_H^-1): the
    PFL-alone maximum is taken over distinct (C, m_H^-1) of the cycle.
    """
    combos, first = np.unique(np.stack([C, mh], axis=1), axis=0, return_index=True)
    cols = pfl_rows[first]
    u = pfl_u[:, cols]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(
            combos[:, 0] > 0, u / np.where(combos[:, 0] > 0, combos[:, 0], 1.0), np.where(u > 0, np.inf, 0.0)
        )
    u_pfl = float(np.max(ratio))
    if not np.any(close):
        return u_pfl, -np.inf, None
    si, pj = np.nonzero(close)
    pu = pfl_u[si, pfl_rows[pj]]
    with np.errstate(divide="ignore", invalid="ignore"):
        pr = np.where(C[pj] > 0, pu / np.where(C[pj] > 0, C[pj], 1.0), np.where(pu > 0, np.inf, 0.0))
    best = float(np.max(pr))
    tie = np.nonzero(pr == best)[0]
    k = tie[int(np.argmin(dist[si[tie], pj[tie]]))]
    return u_pfl, best, (int(si[k]), int(pj[k]), float(pfl_s[si[k], pfl_rows[pj[k]]]))


def _nothing(min_distance: float) -> CycleEvaluation:
    nan = math.nan
    return CycleEvaluation(0.0, 1.0, nan, -1, -1, nan, nan, nan, min_distance, 0.0, 1.0, 0.0, 1.0)


def _pfl_table(
    seg: SegmentTerms, mh: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64], int]:
    """U_max per (segment, distinct m_H^-1); rows maps each point to its m_H^-1 column."""
    values, rows = np.unique(mh, return_inverse=True)
    S, M = seg.L.shape[0], values.size
    si = np.repeat(np.arange(S), M)
    mhv = np.tile(values, S)
    u, s_star, nfb = maximize_pfl(seg, si, mhv)
    return u.reshape(S, M), s_star.reshape(S, M), rows.reshape(-1), nfb


def _assemble(
    min_distance: float,
    u: float,
    kind: str,
    binding: tuple[int, int, float] | None,
    u_ssm: float,
    u_pfl: float,
    fallbacks: int,
    speeds: tuple[float, float] | None,
) -> CycleFields:
    """The cycle's fields from its maxima; speeds: (v, allowed) [m/s] at the binding pair
    (binding_speeds), given whenever binding is not None and u > 0."""
    u_r, u_ssm_r, u_pfl_r = round_up(u), round_up(u_ssm), round_up(u_pfl)
    if binding is None or not u > 0 or speeds is None:
        nan = math.nan
        return CycleFields(
            0.0,
            1.0,
            nan,
            -1,
            -1,
            nan,
            nan,
            nan,
            min_distance,
            u_ssm_r,
            delta_from_utilisation(u_ssm_r),
            u_pfl_r,
            delta_from_utilisation(u_pfl_r),
            False,
            fallbacks,
        )
    si, pj, s = binding
    v, allowed = float(speeds[0]), float(speeds[1])
    return CycleFields(
        u_r,
        delta_from_utilisation(u_r),
        allowed - v,
        si,
        pj,
        s,
        v,
        allowed,
        min_distance,
        u_ssm_r,
        delta_from_utilisation(u_ssm_r),
        u_pfl_r,
        delta_from_utilisation(u_pfl_r),
        kind == "pfl",
        fallbacks,
    )


__all__ = ["CULL_SLACK", "PairGeometry", "delta_from_utilisation", "evaluate_paper", "round_up"]
