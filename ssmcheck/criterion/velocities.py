"""Several joint velocities of one robot state through the criterion: a cycle's checked and
measured velocity (CONTRACT §4), with what depends on the state alone checked and computed once.

evaluate_velocities(state, [qd1, qd2], ...) is [evaluate_cycle(state, qd, ...) for qd in ...]
bit for bit: every CycleEvaluation field, and the exception (type and text) of the first
velocity that raises. The shared path covers the usual cycle: the paper's rule (no budget, no
radius), the compiled kernel, finite inputs of ordinary size, no far point. It computes the
same floats as evaluate_cycle by calling the same functions in the same order, skipping only
checks it has proven to pass (finite state once per cycle, J qd finite from a bound). Whatever it
cannot prove (a non-finite value, a velocity to rescale, a J qd that might overflow, a NaN
result, an unusual dtype or shape) goes to evaluate_cycle itself, which computes or raises
exactly as before.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from types import ModuleType
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from . import _kernel
from .binding import PairAt, PairKey, PairRule, SegmentRow, budgets, compiled_pair, pair_rule, pair_terms
from .engine import CycleFields, compiled_fields, compiled_terms_of, evaluate_paper
from .evaluate import FAR_DISTANCE, MASS_LIMIT, VELOCITY_LIMIT, evaluate_cycle, mass_bound
from .rules import RuleParams, paper_rule
from .terms import RIGIDITY_TOLERANCE, CompiledTerms, SegmentTerms, segment_terms
from .types import BindingPair, CycleEvaluation, HumanPoints, RobotState

Array = NDArray[np.float64]
#: n max|J| max|qd| below this bounds every partial sum of J qd far from overflow (~1.8e308).
SAFE_SUM = 1e300


def evaluate_velocities(
    state: RobotState,
    velocities: Sequence[Array],
    humans: HumanPoints,
    stopping_time: float,
    d_min: float,
    *,
    cull: bool = True,
    rule: RuleParams | None = None,
    cloud_age: float = 0.0,
) -> list[CycleEvaluation]:
    """evaluate_cycle of each joint velocity qd (n,) [rad/s] of one state, in order (same
    arguments, same results, same exceptions); the state's checks and blocks are shared."""
    shared = SharedState.of(state, humans, stopping_time, rule, cloud_age)
    out = []
    for slot, qd in enumerate(velocities):
        ev = None if shared is None else shared.evaluate(qd, d_min, cull, slot)
        if ev is None:
            ev = evaluate_cycle(
                state, qd, humans, stopping_time, d_min, cull=cull, rule=rule, cloud_age=cloud_age
            )
        out.append(ev)
    return out


class SharedState:
    """One state (and cloud) whose evaluate_cycle preconditions hold for every velocity: the
    resolved rule, the bounds the per-velocity checks need, and the blocks computed with the
    first velocity (compiled arrays; numpy rows of each binding segment)."""

    __slots__ = (
        "state",
        "humans",
        "stopping_time",
        "T",
        "rule",
        "pair_rule",
        "budgets",
        "kernel",
        "helpers",
        "cloud_age",
        "n",
        "j_max",
        "rigid",
        "arrays",
        "first",
        "rows",
    )

    def __init__(
        self,
        state: RobotState,
        humans: HumanPoints,
        stopping_time: float,
        rule: _Rule,
        kernels: tuple[ModuleType, ModuleType],
    ) -> None:
        self.state, self.humans, self.stopping_time = state, humans, stopping_time
        self.T = float(stopping_time)  # evaluate_paper hands the kernel float(T_s)
        self.rule, self.pair_rule = rule.params, rule.pair
        self.budgets: tuple[float, float] | None = None
        self.kernel, self.helpers = kernels  # _kernel_numba, _kernel_binding
        self.cloud_age = 0.0
        self.n = int(state.B_inv.shape[0])
        self.j_max, self.rigid = 0.0, False
        c = np.ascontiguousarray
        self.arrays = _StateArrays(c(state.r_a), c(state.r_b), c(state.J_a), c(state.J_b), c(state.B_inv))
        self.first: CompiledTerms | None = None
        self.rows: dict[int, _Row] = {}

    @classmethod
    def of(
        cls,
        state: RobotState,
        humans: HumanPoints,
        stopping_time: float,
        rule: RuleParams | None,
        cloud_age: float,
    ) -> SharedState | None:
        """The shared state, or None when evaluate_cycle must take every velocity itself."""
        kernel = _kernel.numba_kernel()
        if kernel is None or not _plain_scalars(stopping_time, cloud_age):
            return None
        resolved = _resolved_rule(rule, stopping_time)
        helpers = _helpers_kernel()
        if resolved is None or helpers is None or not _plain_state(state) or not _plain_cloud(humans):
            return None
        out = cls(state, humans, stopping_time, resolved, (kernel, helpers))
        finite, reach, out.j_max, out.rigid, b_max = helpers.state_bounds(*out.arrays, RIGIDITY_TOLERANCE)
        # evaluate.py raises on non-finite input or a mass that could overflow, and bounds far
        # points: its own paths
        if not finite or humans.largest_coordinate - reach > FAR_DISTANCE:
            return None
        if not mass_bound(out.n, out.j_max, b_max) <= MASS_LIMIT:
            return None
        out.cloud_age = cloud_age
        if out.pair_rule is not None:
            out.budgets = budgets(out.rule, cloud_age)
        return out

    def evaluate(self, qd: Array, d_min: float, cull: bool, slot: int = 0) -> CycleEvaluation | None:
        """evaluate_cycle(state, qd, ...), or None when it must decide itself (slot: the
        velocity's place in the list, which keeps its own threshold hint on the cloud)."""
        if not (isinstance(qd, np.ndarray) and qd.dtype == np.float64 and qd.shape == (self.n,)):
            return None
        values = qd.tolist()
        if not all(map(math.isfinite, values)):
            return None
        top = max(map(abs, values))
        # no rescaling (evaluate.py's power of two), and J qd finite in any summation order
        if not (top <= VELOCITY_LIMIT and self.n * self.j_max * top <= SAFE_SUM):
            return None
        terms = self._terms(qd)
        fields = compiled_fields(
            self.kernel, terms.seg, terms.M_s, self.humans, self.T, float(d_min), cull, slot
        )
        if fields is None:  # a point on a segment: evaluate_paper's numpy path
            ev = evaluate_paper(
                self.state, qd, self.humans, self.stopping_time, d_min, cull=cull, compiled_terms=terms
            )
            if ev.segment >= 0:
                ev = CycleEvaluation(**{**ev.__dict__, "binding": self._binding(ev, qd)})
        else:
            ev = CycleEvaluation(*fields, self._binding(fields, qd) if fields.segment >= 0 else None)
        if _has_nan(ev):  # evaluate_cycle raises NonFiniteError with its text
            return None
        return ev

    def _terms(self, qd: Array) -> CompiledTerms:
        """engine._compiled_segment_terms(state, qd): the first velocity computes every block
        (raising NonRigidSegmentError as there); the next ones only w_a and dw."""
        first = self.first
        a = self.arrays
        qd = np.ascontiguousarray(qd)
        if first is None:
            self.first = compiled_terms_of(self.kernel, *a, qd)
            return self.first
        w_a, dw = self.helpers.velocity_arrays(a.J_a, a.J_b, qd)
        s = first.seg
        return CompiledTerms(SegmentTerms(s.r_a, s.L, w_a, dw, s.M_aa, s.M_ad, s.M_dd), first.M_s)

    def _binding(self, ev: CycleEvaluation | CycleFields, qd: Array) -> BindingPair:
        """evaluate._evaluate's binding pair: the binding segment's terms in numpy (segment_terms
        of that segment, its state-only rows kept for the next velocity), the engine's speeds."""
        k = ev.segment
        row = self.rows.get(k)
        if row is None:
            row = self.rows[k] = _Row.of(self.state, k, qd, self.rigid)
            terms = row.terms
        else:
            terms = row.with_velocity(qd)
        h, j = self.humans, ev.point
        p = h.arrays[0][j]
        key = PairKey(k, j, ev.s_star, ev.close_range, float(h.C[j]), float(h.mh_inv[j]))
        speeds = (ev.approach_speed, ev.allowed_speed)
        if self.pair_rule is not None and self.budgets is not None:
            return compiled_pair(self.helpers, terms, p, key, self.pair_rule, self.budgets, speeds)
        e, w, M = self.helpers.pair_geometry(*terms, p, ev.s_star)  # binding.pair_at
        return pair_terms(PairAt(e, w, M, terms.L), key, self.rule, 0.0, self.cloud_age, speeds)


class _StateArrays(NamedTuple):
    """A state's arrays, C-contiguous float64: r_a, r_b (S, 3) [m], J_a, J_b (S, 3, n), B_inv (n, n)."""

    r_a: Array
    r_b: Array
    J_a: Array
    J_b: Array
    B_inv: Array


class _Rule(NamedTuple):
    """The resolved rule (the paper's criterion) and its PairRule (None: binding.pair_terms)."""

    params: RuleParams
    pair: PairRule | None


class _Row:
    """segment_terms of one segment (evaluate._evaluate's one-segment state): its rows for the
    velocity it was built with, and J_a, J_b - J_a to redo w_a, dw for another velocity."""

    __slots__ = ("terms", "J_a", "dJ")

    def __init__(self, terms: SegmentRow, J_a: Array, dJ: Array) -> None:
        self.terms, self.J_a, self.dJ = terms, J_a, dJ

    @classmethod
    def of(cls, state: RobotState, k: int, qd: Array, rigid: bool) -> _Row:
        """rigid: the state's rigidity proven (else segment_terms checks it, and raises
        NonRigidSegmentError as evaluate._evaluate does). The float64 arrays of a plain state
        (_plain_state) are their own np.asarray(..., dtype=float): segment_terms' operations on
        the same operands, without its RobotState and SegmentTerms."""
        if not rigid:
            return cls._checked(state, k, qd)
        J_a = state.J_a[k : k + 1]
        dJ = state.J_b[k : k + 1] - J_a
        L = state.r_b[k : k + 1] - state.r_a[k : k + 1]
        B_inv = state.B_inv
        JaB = J_a @ B_inv
        dJB = dJ @ B_inv
        dJ_t = dJ.swapaxes(1, 2)  # np.swapaxes(dJ, 1, 2): the same view
        M_ad = JaB @ dJ_t
        rows = SegmentRow(
            state.r_a[k],
            L[0],
            (J_a @ qd)[0],
            (dJ @ qd)[0],
            (JaB @ J_a.swapaxes(1, 2))[0],
            (M_ad + M_ad.swapaxes(1, 2))[0],
            (dJB @ dJ_t)[0],
        )
        return cls(rows, J_a, dJ)

    @classmethod
    def _checked(cls, state: RobotState, k: int, qd: Array) -> _Row:
        one = RobotState(
            state.r_a[k : k + 1],
            state.r_b[k : k + 1],
            state.J_a[k : k + 1],
            state.J_b[k : k + 1],
            state.B_inv,
        )
        seg = segment_terms(one, qd)
        rows = SegmentRow(seg.r_a[0], seg.L[0], seg.w_a[0], seg.dw[0], seg.M_aa[0], seg.M_s[0], seg.M_dd[0])
        J_a = np.asarray(one.J_a, dtype=float)  # the operands of segment_terms' J_a @ qd, dJ @ qd
        return cls(rows, J_a, np.asarray(one.J_b, dtype=float) - J_a)

    def with_velocity(self, qd: Array) -> SegmentRow:
        """The rows for another joint velocity (only w_a and dw depend on it)."""
        t = self.terms
        return SegmentRow(t.r_a, t.L, (self.J_a @ qd)[0], (self.dJ @ qd)[0], t.M_aa, t.M_s, t.M_dd)


def _plain_scalars(stopping_time: float, cloud_age: float) -> bool:
    """T_s and cloud_age of evaluate_cycle's accepted kind (its ValueErrors are its own)."""
    return (
        isinstance(stopping_time, float)
        and math.isfinite(stopping_time)
        and stopping_time > 0
        and isinstance(cloud_age, float)
        and math.isfinite(cloud_age)
        and cloud_age >= 0
    )


def _plain_state(state: RobotState) -> bool:
    """Float64 arrays of the shapes the compiled kernel takes (finiteness: state_summary), no radius."""
    arrays = (state.r_a, state.r_b, state.J_a, state.J_b, state.B_inv)
    if not all(isinstance(a, np.ndarray) and a.dtype == np.float64 for a in arrays):
        return False
    r_a, r_b, J_a, J_b, B_inv = arrays
    S = r_a.shape[0] if r_a.ndim == 2 else 0
    n = B_inv.shape[0] if B_inv.ndim == 2 else 0
    shapes = (
        r_a.shape == r_b.shape == (S, 3) and J_a.shape == J_b.shape == (S, 3, n) and B_inv.shape == (n, n)
    )
    if not (S > 0 and n > 0 and shapes):
        return False
    radius = state.radius
    if radius is None:
        return True
    return (
        isinstance(radius, np.ndarray)
        and radius.dtype == np.float64
        and radius.size == S
        and not radius.any()
    )


def _plain_cloud(humans: HumanPoints) -> bool:
    """At least one point, finite (cached per cloud), arrays of the kernel's shapes."""
    P = humans.n_points
    if P == 0 or humans.nonfinite_field is not None:
        return False
    pts, C, mh = humans.arrays
    return bool(pts.shape == (P, 3) and C.shape == mh.shape == (P,))


_last_rule: tuple[RuleParams | None, float, _Rule | None] | None = None


def _resolved_rule(rule: RuleParams | None, stopping_time: float) -> _Rule | None:
    """evaluate_cycle's rule with T_s and its PairRule (kept for the next cycle of the same
    rule and T_s), or None when it is not the paper's criterion (budget_cycle.py then takes
    the cycle)."""
    global _last_rule
    last = _last_rule  # one read: another thread may replace the slot, never half of it
    if (
        last is not None
        and last[0] is rule
        and type(last[1]) is type(stopping_time)
        and last[1] == stopping_time
    ):
        return last[2]
    resolved = (
        paper_rule(stopping_time) if rule is None else replace(rule, stopping_time=float(stopping_time))
    )
    result = _Rule(resolved, pair_rule(resolved)) if resolved.is_paper_default() else None
    _last_rule = (rule, stopping_time, result)
    return result


def _has_nan(ev: CycleEvaluation) -> bool:
    """A NaN where evaluate._check_finite raises (x != x: NaN only)."""
    u, u_ssm, u_pfl = ev.utilisation, ev.utilisation_ssm, ev.utilisation_pfl
    d, d_ssm, d_pfl, d_min = ev.delta, ev.delta_ssm, ev.delta_pfl, ev.min_distance
    return (
        u != u
        or u_ssm != u_ssm
        or u_pfl != u_pfl
        or d != d
        or d_ssm != d_ssm
        or d_pfl != d_pfl
        or d_min != d_min
    )


_helpers_module: ModuleType | None = None
_helpers_failed = False


def _helpers_kernel() -> ModuleType | None:
    """The compiled _kernel_binding (None if it cannot compile: evaluate_cycle then takes every
    velocity), imported after _kernel pointed numba's cache at this tree's kernel directory."""
    global _helpers_module, _helpers_failed
    if _helpers_module is None and not _helpers_failed and _kernel.numba_kernel() is not None:
        try:
            from . import _kernel_binding

            _kernel_binding.warm_up()
        except Exception:  # numba unusable here: the unshared path stays exact
            _helpers_failed = True
        else:
            _helpers_module = _kernel_binding
    return _helpers_module
