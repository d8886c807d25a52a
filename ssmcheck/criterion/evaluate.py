"""The public entry of the criterion: one cycle under a rule, numerically safe (CONTRACT §4).

Numerical safety (docs/method.md §12), so that no finite input can produce a NaN or hide a
violation:

- non-finite inputs, or a non-finite intermediate anywhere, raise NonFiniteError (a
  FloatingPointError): the cycle is unverifiable, never ok;
- a huge joint velocity is scaled by an exact power of two before the engine and the
  utilisation scaled back (the ratio is linear in qd), so 1e308 rad/s gives utilisation inf;
- a Jacobian or inverse inertia so large that the inverse reflected mass could overflow
  (bound 4 n^2 |J|^2 |B^-1| > MASS_LIMIT) is unverifiable: an infinite PFL term would make the
  ratio 0 and hide the violation;
- a point farther than FAR_DISTANCE from every segment cannot be squared safely; it is bounded
  instead: its ratio is at most |w|_max T / (d_far - b_max) (allowed >= d_eff / T, v <= |w|), a
  conservative value that can only raise the utilisation, and it still counts for PFL alone.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from .binding import binding_pair, scaled
from .budget_cycle import evaluate_budget
from .engine import _pfl_table, _pfl_values, delta_from_utilisation, evaluate_paper, round_up
from .rules import RuleParams, paper_rule
from .terms import segment_terms
from .types import CycleEvaluation, HumanPoints, NonFiniteError, RobotState

Array = NDArray[np.float64]
#: Points farther than this from the robot's segment ends [m] are bounded, not squared.
FAR_DISTANCE = 1e6
#: Joint velocities above this [rad/s or m/s] are scaled down by a power of two first.
VELOCITY_LIMIT = 2.0**20
#: Bound of the inverse reflected mass blocks [1/kg] above which the cycle is unverifiable:
#: Q = e^T M e must stay finite for every point within FAR_DISTANCE (|e|^2 <= ~1e12). A robot's
#: inverse masses are below about 1e3 1/kg.
MASS_LIMIT = 1e280


def evaluate_cycle(
    state: RobotState,
    qd: Array,
    humans: HumanPoints,
    stopping_time: float,
    d_min: float,
    *,
    cull: bool = True,
    rule: RuleParams | None = None,
    cloud_age: float = 0.0,
) -> CycleEvaluation:
    """Evaluate one cycle: utilisation, exact delta, the binding pair's terms, SSM/PFL alone.

    stopping_time T_s [s] > 0; d_min [m] >= 0; qd (n,) the checked joint velocity [rad/s];
    rule: the rule and its budget (None: lucci2020, no budget: the paper's criterion, bit for
    bit); cloud_age [s] >= 0 enters the budget through v_h. With cull=False every approaching
    pair is maximised exactly (same result, slower). Raises NonFiniteError (unverifiable).
    """
    if not stopping_time > 0:
        raise ValueError("stopping_time must be > 0")
    if not (math.isfinite(cloud_age) and cloud_age >= 0):
        raise ValueError(f"cloud_age must be finite and >= 0, got {cloud_age}")
    rule = paper_rule(stopping_time) if rule is None else replace(rule, stopping_time=float(stopping_time))
    qd = np.asarray(qd, dtype=float)
    _require_finite(state, qd, humans)
    exponent = _velocity_exponent(qd)
    qd_s = np.ldexp(qd, -exponent) if exponent else qd
    for J in (state.J_a, state.J_b):
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow is reported below
            w = np.asarray(J, dtype=float) @ qd_s
        if not np.all(np.isfinite(w)):
            raise NonFiniteError("non-finite segment velocity J qd (Jacobian or velocity too large)")
    _require_evaluable_mass(state)
    radius = _radius(state)
    far = _far_points(state, humans)
    sub = humans if far is None else _subset(humans, far.near)
    ev = _evaluate(state, qd_s, sub, stopping_time, d_min, cull, rule, radius, cloud_age)
    if far is not None:
        ev = _with_far_points(ev, state, qd_s, humans, far.near, far.bound, rule, radius, cloud_age)
    if exponent:
        ev = _rescaled(ev, exponent)
    _check_finite(ev)
    return ev


def _evaluate(
    state: RobotState,
    qd: Array,
    humans: HumanPoints,
    T: float,
    d_min: float,
    cull: bool,
    rule: RuleParams,
    radius: Array,
    cloud_age: float,
) -> CycleEvaluation:
    if not (rule.is_paper_default() and not np.any(radius)):
        return evaluate_budget(state, qd, humans, rule, radius, d_min, cloud_age, cull)
    ev = evaluate_paper(state, qd, humans, T, d_min, cull=cull)
    if ev.segment < 0:
        return ev
    k = ev.segment  # the binding segment's terms only (the compiled kernel computed the rest)
    one = RobotState(
        state.r_a[k : k + 1], state.r_b[k : k + 1], state.J_a[k : k + 1], state.J_b[k : k + 1], state.B_inv
    )
    seg = segment_terms(one, qd)
    p = np.asarray(humans.points, dtype=float)[ev.point]
    bp = binding_pair(
        seg,
        ev.segment,
        ev.point,
        p,
        float(humans.C[ev.point]),
        float(humans.mh_inv[ev.point]),
        ev.s_star,
        ev.close_range,
        rule,
        0.0,
        cloud_age,
        row=0,
    )
    # the engine's own v and allowed, so the flat fields and the pair agree bit for bit
    bp = replace(bp, approach_speed=ev.approach_speed, allowed_speed=ev.allowed_speed)
    return replace(ev, binding=bp)


def _require_finite(state: RobotState, qd: Array, humans: HumanPoints) -> None:
    for name, value in (
        ("r_a", state.r_a),
        ("r_b", state.r_b),
        ("J_a", state.J_a),
        ("J_b", state.J_b),
        ("B_inv", state.B_inv),
        ("qd", qd),
    ):
        if not np.all(np.isfinite(np.asarray(value, dtype=float))):
            raise NonFiniteError(f"non-finite input {name}")
    if humans.nonfinite_field is not None:  # checked once per cloud (cached)
        raise NonFiniteError(f"non-finite input {humans.nonfinite_field}")
    if state.radius is not None:
        r = np.asarray(state.radius, dtype=float)
        if not (np.all(np.isfinite(r)) and np.all(r >= 0)):
            raise NonFiniteError("segment radius must be finite and >= 0")


def mass_bound(n: int, j_max: float, b_max: float) -> float:
    """An upper bound [1/kg] of every entry of the blocks of M(s) = J(s) B^-1 J(s)^T (M_aa, M_s,
    M_dd; dJ = J_b - J_a is at most 2 j_max): 4 n^2 j_max^2 b_max, inf when it overflows."""
    # Python floats: the same roundings as numpy's, and an overflow is inf without a warning
    m, j, b = float(n), float(j_max), float(b_max)
    return 4.0 * m * m * j * j * b


def _require_evaluable_mass(state: RobotState) -> None:
    """Raise NonFiniteError when the inverse reflected mass could overflow in Q = e^T M e (its
    overflow to inf would make the PFL term infinite and the ratio 0: a violation hidden)."""
    j_max = max(
        float(np.max(np.abs(np.asarray(state.J_a, dtype=float)), initial=0.0)),
        float(np.max(np.abs(np.asarray(state.J_b, dtype=float)), initial=0.0)),
    )
    B_inv = np.asarray(state.B_inv, dtype=float)
    bound = mass_bound(int(B_inv.shape[0]), j_max, float(np.max(np.abs(B_inv), initial=0.0)))
    if not bound <= MASS_LIMIT:
        raise NonFiniteError(
            f"reflected inverse mass out of range: 4 n^2 |J|^2 |B^-1| = {bound:.3g} 1/kg exceeds "
            f"{MASS_LIMIT:g} 1/kg (a Jacobian or inverse inertia far outside any robot's)"
        )


def _velocity_exponent(qd: Array) -> int:
    """k >= 0 such that qd 2^-k stays below VELOCITY_LIMIT (0 for ordinary velocities)."""
    top = float(np.max(np.abs(qd))) if qd.size else 0.0
    if top <= VELOCITY_LIMIT:
        return 0
    return max(math.frexp(top)[1] - math.frexp(VELOCITY_LIMIT)[1] + 1, 0)


def _radius(state: RobotState) -> Array:
    S = int(np.asarray(state.r_a).shape[0])
    return np.zeros(S) if state.radius is None else np.asarray(state.radius, dtype=float).reshape(S)


class FarPoints(NamedTuple):
    """Which points are near (P,) and, per point, a lower bound of its distance to every
    segment [m]."""

    near: NDArray[np.bool_]
    bound: Array


def _far_points(state: RobotState, humans: HumanPoints) -> FarPoints | None:
    """The points farther than FAR_DISTANCE from every segment end, or None when there are
    none (the usual case, decided per cycle from one number cached per cloud)."""
    ends = np.concatenate([np.asarray(state.r_a, dtype=float), np.asarray(state.r_b, dtype=float)])
    reach = float(np.max(np.abs(ends))) if ends.size else 0.0
    # |p - r|_2 >= |p|_inf - |r|_inf, computed without squaring; rounding is monotone, so the
    # largest coordinate minus reach is the largest per-point bound
    if not humans.largest_coordinate - reach > FAR_DISTANCE:
        return None
    bound = np.max(np.abs(np.asarray(humans.points, dtype=float)), axis=1) - reach
    return FarPoints(~(bound > FAR_DISTANCE), bound)


def _subset(humans: HumanPoints, keep: NDArray[np.bool_]) -> HumanPoints:
    return HumanPoints(
        points=np.asarray(humans.points)[keep],
        C=np.asarray(humans.C)[keep],
        mh_inv=np.asarray(humans.mh_inv)[keep],
        region=np.asarray(humans.region)[keep],
    )


def _with_far_points(
    ev: CycleEvaluation,
    state: RobotState,
    qd: Array,
    humans: HumanPoints,
    near: NDArray[np.bool_],
    d_far: Array,
    rule: RuleParams,
    radius: Array,
    cloud_age: float,
) -> CycleEvaluation:
    """Merge the conservative bound of the far points into the near points' evaluation."""
    index = np.nonzero(near)[0]
    if ev.segment >= 0:
        ev = replace(ev, point=int(index[ev.point]))
        if ev.binding is not None:
            ev = replace(ev, binding=replace(ev.binding, point=int(index[ev.binding.point])))
    seg = segment_terms(state, qd)
    speeds = np.maximum(np.linalg.norm(seg.w_a, axis=1), np.linalg.norm(seg.w_a + seg.dw, axis=1))
    w_max = float(np.max(speeds)) if speeds.size else 0.0
    b_max = max(float(np.max(radius, initial=0.0)) + rule.budget(0.0, cloud_age, True), 0.0)
    b_max = max(b_max, float(np.max(radius, initial=0.0)) + rule.budget(0.0, cloud_age, False))
    far = np.nonzero(~near)[0]
    nearest = int(far[np.argmin(d_far[far])])
    room = float(d_far[nearest]) - b_max
    if w_max == 0:
        u_far = 0.0
    else:
        u_far = w_max * rule.ssm_time / room if room > 0 else math.inf
    u_far = round_up(u_far)
    C, mh = np.asarray(humans.C, dtype=float), np.asarray(humans.mh_inv, dtype=float)
    pfl_u, pfl_s, rows, _ = _pfl_table(seg, mh)
    no_close = np.zeros((seg.L.shape[0], mh.size), dtype=bool)
    u_pfl, _, _ = _pfl_values(pfl_u, pfl_s, rows, C, mh, no_close, np.ones_like(no_close, dtype=float))
    u_pfl = max(round_up(u_pfl), ev.utilisation_pfl)
    ev = replace(ev, utilisation_pfl=u_pfl, delta_pfl=delta_from_utilisation(u_pfl))
    ev = replace(ev, min_distance=min(ev.min_distance, float(d_far[nearest])))
    if u_far > ev.utilisation_ssm:
        ev = replace(ev, utilisation_ssm=u_far, delta_ssm=delta_from_utilisation(u_far))
    if u_far > ev.utilisation:
        nan = math.nan
        ev = replace(
            ev,
            utilisation=u_far,
            delta=delta_from_utilisation(u_far),
            margin=nan,
            segment=int(np.argmax(speeds)),
            point=nearest,
            s_star=nan,
            approach_speed=nan,
            allowed_speed=nan,
            close_range=False,
            binding=None,
        )
    return ev


def _rescaled(ev: CycleEvaluation, exponent: int) -> CycleEvaluation:
    """The evaluation of qd 2^-k turned into that of qd: every speed and utilisation times 2^k."""

    def up(x: float) -> float:
        with np.errstate(over="ignore"):
            return float(np.ldexp(x, exponent))  # inf on overflow: a violation, not an error

    u, u_ssm, u_pfl = up(ev.utilisation), up(ev.utilisation_ssm), up(ev.utilisation_pfl)
    v = up(ev.approach_speed)
    return replace(
        ev,
        utilisation=u,
        delta=delta_from_utilisation(u),
        margin=ev.allowed_speed - v,
        approach_speed=v,
        utilisation_ssm=u_ssm,
        delta_ssm=delta_from_utilisation(u_ssm),
        utilisation_pfl=u_pfl,
        delta_pfl=delta_from_utilisation(u_pfl),
        binding=None if ev.binding is None else scaled(ev.binding, up(1.0)),
    )


def _check_finite(ev: CycleEvaluation) -> None:
    for name in ("utilisation", "utilisation_ssm", "utilisation_pfl", "delta", "delta_ssm", "delta_pfl"):
        if math.isnan(getattr(ev, name)):
            raise NonFiniteError(f"non-finite intermediate in the criterion ({name} is NaN)")
    if math.isnan(ev.min_distance):
        raise NonFiniteError("non-finite intermediate in the criterion (min_distance is NaN)")
