"""evaluate_velocities (the checked and measured velocity of one state in one call) against the
previous composition, evaluate_cycle once per velocity: every CycleEvaluation field equal with
== (NaN equal to NaN, float and numpy float told apart), the same exception with the same text.

- real cycles: the engine tasks of sample logs (the paper's rule; an iso15066 rule with its
  distance budget), both velocities, cull=True, and a part with cull=False;
- the binding pair of those cycles against the previous binding formula, written out here
  (np.linalg.norm, replace of the speeds), so the refactor of binding.py is checked too;
- every path the shared state hands back to evaluate_cycle (non-finite input, rescaled or
  overflowing velocity, non-rigid state, far point, radius, numpy kernel, bad arguments);
- random rigid cycles (hypothesis), and the comparison itself fails on a one-ulp change.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ssmcheck.audit.evaluate import CycleTask, _HeldCloud
from ssmcheck.criterion import HumanPoints, RobotState, _kernel, evaluate_cycle
from ssmcheck.criterion.rules import RuleParams, paper_rule
from ssmcheck.criterion.terms import segment_terms
from ssmcheck.criterion.types import BindingPair, CycleEvaluation
from ssmcheck.criterion.velocities import SharedState, evaluate_velocities

from .cases import random_cycle

ROOT = Path(__file__).resolve().parents[2]


@functools.cache
def log_tasks(name: str) -> tuple[CycleTask, ...]:
    """The engine tasks of every checkable cycle of sample_logs/NAME (audited here)."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_paper import collect_tasks

    log = ROOT / "sample_logs" / name
    return tuple(collect_tasks(log, log.with_suffix(".toml")))


def differences(a: object, b: object, where: str = "") -> list[str]:
    """The fields (dotted names) where a and b differ: floats bit for bit by value (NaN == NaN,
    0.0 != -0.0 is not needed: == on floats), and by type (float vs numpy.float64)."""
    if dataclasses.is_dataclass(a) and dataclasses.is_dataclass(b):
        if type(a) is not type(b):
            return [where or "type"]
        out: list[str] = []
        for f in dataclasses.fields(a):
            out += differences(getattr(a, f.name), getattr(b, f.name), f"{where}{f.name}.")
        return out
    name = where.rstrip(".") or "value"
    if type(a) is not type(b):
        return [name]
    if isinstance(a, float) and math.isnan(a):
        return [] if math.isnan(b) else [name]
    return [] if a == b else [name]


def outcome(fn, *args, **kwargs) -> object:
    """fn's result, or (exception type, text) when it raises."""
    try:
        return fn(*args, **kwargs)
    except Exception as exc:  # the comparison covers every exception, not only the expected ones
        return (type(exc), str(exc))


def previous(state, velocities, humans, T, d_min, **kw) -> list[CycleEvaluation] | tuple:
    """The previous composition: evaluate_cycle per velocity, the first exception stops it."""
    out = []
    for qd in velocities:
        ev = outcome(evaluate_cycle, state, qd, humans, T, d_min, **kw)
        if isinstance(ev, tuple):
            return ev
        out.append(ev)
    return out


def assert_same(state, velocities, humans, T, d_min, **kw) -> object:
    new = outcome(evaluate_velocities, state, velocities, humans, T, d_min, **kw)
    old = previous(state, velocities, humans, T, d_min, **kw)
    if isinstance(old, tuple) or isinstance(new, tuple):
        assert new == old
        return new
    assert len(new) == len(old)
    for a, b in zip(new, old):
        assert differences(a, b) == []
    return new


def task_args(task: CycleTask, cull: bool | None = None) -> tuple[tuple, dict]:
    k = task.constants
    humans = _HeldCloud.of(task)
    kw = dict(cull=k.cull if cull is None else cull, rule=k.rule, cloud_age=task.cloud_age)
    return (task.state, [task.checked, task.measured], humans, k.stopping_time, k.d_min), kw


# ----------------------------------------------------------------------------- real cycles


@pytest.mark.parametrize(
    ("log", "every", "cull"),
    [
        ("handover_mixed.mcap", 4, True),  # lucci2020: the shared path
        ("handover_mixed.mcap", 60, False),
        ("ur5_intrusion_mixed.mcap", 5, True),
    ],
)
def test_real_cycles_equal_evaluate_cycle_per_velocity(log: str, every: int, cull: bool) -> None:
    tasks = log_tasks(log)[::every]
    assert len(tasks) >= 25
    bound = 0
    for task in tasks:
        args, kw = task_args(task, cull)
        evs = assert_same(*args, **kw)
        assert route(*args, **kw) == "SS"  # the shared path, not evaluate_cycle again
        bound += sum(ev.binding is not None for ev in evs)
    assert bound > len(tasks)  # most cycles have a binding pair on both velocities


ISO_COMBINED = RuleParams(
    rule="iso15066-combined",
    reaction_time=0.1,
    human_speed_near=2.0,
    human_speed_far=1.6,
    human_speed_iso13855=True,
)


def test_real_cycles_under_a_budget_rule_equal_evaluate_cycle() -> None:
    # the budget's numpy path is slow on a 5,700-point cloud: a few cycles of the paper log
    # under iso15066-combined (evaluate_cycle takes them; the shared state must hand them back)
    for task in log_tasks("handover_mixed.mcap")[::300]:
        args, kw = task_args(task)
        assert_same(*args, **{**kw, "rule": ISO_COMBINED})


def previous_binding_pair(seg, p, C: float, mh: float, ev: CycleEvaluation, rule: RuleParams) -> BindingPair:
    """The binding pair as evaluate._evaluate built it before (row 0 of a one-segment state,
    the paper's rule, radius 0, cloud age 0): written out with np.linalg.norm."""
    s = ev.s_star
    r_s = seg.r_a[0] + s * seg.L[0]
    w = seg.w_a[0] + s * seg.dw[0]
    M = seg.M_aa[0] + s * (seg.M_s[0] + s * seg.M_dd[0])
    e = p - r_s
    d = float(np.linalg.norm(e))
    if ev.close_range:
        speed = float(np.linalg.norm(w))
        u = w / speed if speed > 0 else np.zeros(3)
        mr_inv, v, ssm = float(u @ M @ u), speed, 0.0
    else:
        n = e / d
        mr_inv, v = float(n @ M @ n), float(n @ w)
        ssm = max(d, 0.0) / rule.stopping_time
    pfl = float(C) * math.sqrt(max(mr_inv + mh, 0.0))
    bp = BindingPair(
        ev.segment,
        ev.point,
        float(s),
        "close-range" if ev.close_range else "combined",
        d,
        d - 0.0,
        0.0,
        v,
        ssm + pfl,
        ssm,
        pfl,
        float(C),
        mr_inv,
        float(mh),
        0.0,
        0.0 * (0.0 + rule.stopping_time),
        v * 0.0,
        1.0 * v * rule.stopping_time,
    )
    return dataclasses.replace(bp, approach_speed=ev.approach_speed, allowed_speed=ev.allowed_speed)


def test_binding_pairs_equal_the_previous_formula() -> None:
    checked = 0
    for task in log_tasks("handover_mixed.mcap")[::7]:
        (state, velocities, humans, T, d_min), kw = task_args(task)
        rule = paper_rule(T) if kw["rule"] is None else dataclasses.replace(kw["rule"], stopping_time=T)
        for qd, ev in zip(velocities, evaluate_velocities(state, velocities, humans, T, d_min, **kw)):
            if ev.binding is None:
                continue
            k, j = ev.segment, ev.point
            one = RobotState(
                state.r_a[k : k + 1],
                state.r_b[k : k + 1],
                state.J_a[k : k + 1],
                state.J_b[k : k + 1],
                state.B_inv,
            )
            seg = segment_terms(one, qd)
            expected = previous_binding_pair(
                seg, np.asarray(humans.points)[j], humans.C[j], humans.mh_inv[j], ev, rule
            )
            assert differences(ev.binding, expected) == []
            checked += 1
    assert checked > 100


def test_the_comparison_fails_on_one_ulp() -> None:
    task = log_tasks("handover_mixed.mcap")[100]
    args, kw = task_args(task)
    ev = evaluate_velocities(*args, **kw)[1]
    assert ev.binding is not None
    up = math.nextafter(ev.binding.mr_inv, math.inf)
    changed = dataclasses.replace(ev, binding=dataclasses.replace(ev.binding, mr_inv=up))
    assert differences(ev, changed) == ["binding.mr_inv"]
    flat = dataclasses.replace(ev, utilisation=math.nextafter(ev.utilisation, 0.0))
    assert differences(ev, flat) == ["utilisation"]
    typed = dataclasses.replace(ev, margin=np.float64(ev.margin))
    assert differences(ev, typed) == ["margin"]
    assert (
        differences(dataclasses.replace(ev, s_star=math.nan), dataclasses.replace(ev, s_star=math.nan)) == []
    )


# ----------------------------------------------------------------------------- handed back


#: How each case goes, per velocity: S the shared path, - evaluate_cycle, ! the shared path raised.
ROUTES = {
    "plain": "SS",
    "one velocity": "S",
    "non-finite J_a": "--",
    "non-finite B_inv": "--",
    "non-finite measured": "S-",
    "non-finite checked": "-S",
    "rescaled": "-S",
    "J qd overflows": "--",
    "large J qd": "SS",
    "non-rigid": "!",
    "far point": "--",
    "no point": "--",
    "non-finite point": "--",
    "radius": "--",
    "zero radius": "SS",
    "integer zero radius": "--",
    "object radius": "--",
    "wrong length": "S-",
    "integer velocity": "-S",
    "on the segment": "SS",
    "at rest": "SS",
}


def route(state, velocities, humans, T, d_min, cull: bool = True, rule=None, cloud_age: float = 0.0) -> str:
    """Which path each velocity takes (see ROUTES)."""
    shared = SharedState.of(state, humans, T, rule, cloud_age)
    if shared is None:
        return "-" * len(velocities)
    out = ""
    for qd in velocities:
        try:
            out += "-" if shared.evaluate(qd, d_min, cull) is None else "S"
        except Exception:  # the same exception as evaluate_cycle's (assert_same checks it)
            return out + "!"
    return out


def beam(J_scale: float = 1.0) -> RobotState:
    """Two rigid segments, two joints (a revolute-like column and a prismatic one)."""
    r_a = np.array([[0.0, 0.0, 0.3], [0.4, 0.0, 0.3]])
    r_b = np.array([[0.4, 0.0, 0.3], [0.7, 0.0, 0.3]])
    J_a = np.zeros((2, 3, 2))
    J_a[0, 1, 1] = 1.0
    J_a[1, :, 0] = [0.0, 0.4, 0.0]
    J_a[1, 1, 1] = 1.0
    J_b = J_a.copy()
    J_b[0, :, 0] = [0.0, 0.4, 0.0]
    J_b[1, :, 0] = [0.0, 0.7, 0.0]
    return RobotState(r_a, r_b, J_a * J_scale, J_b * J_scale, np.array([[0.5, 0.1], [0.1, 0.2]]))


def cloud(points: np.ndarray) -> HumanPoints:
    P = points.shape[0]
    return HumanPoints(points, np.full(P, 1.3), np.full(P, 0.2), np.zeros(P, dtype=np.int64))


POINTS = np.array([[0.5, 0.4, 0.3], [0.2, -0.5, 0.4], [0.65, 0.02, 0.31]])
QD = np.array([0.6, -0.3])


def with_value(a: np.ndarray, index: tuple, value: float) -> np.ndarray:
    b = a.copy()
    b[index] = value
    return b


@pytest.mark.parametrize(
    ("name", "state", "velocities", "points"),
    [
        ("plain", beam(), [QD, QD * 0.7], POINTS),
        ("one velocity", beam(), [QD], POINTS),
        (
            "non-finite J_a",
            dataclasses.replace(beam(), J_a=with_value(beam().J_a, (0, 1, 1), math.nan)),
            [QD, QD],
            POINTS,
        ),
        ("non-finite B_inv", dataclasses.replace(beam(), B_inv=np.full((2, 2), math.inf)), [QD, QD], POINTS),
        ("non-finite measured", beam(), [QD, np.array([math.nan, 0.0])], POINTS),
        ("non-finite checked", beam(), [np.array([0.0, math.inf]), QD], POINTS),
        ("rescaled", beam(), [QD * 1e300, QD], POINTS),
        ("J qd overflows", beam(1e305), [QD * 1e4, QD], POINTS),
        ("large J qd", beam(1e100), [QD * 1e4, QD], POINTS),
        (
            "non-rigid",
            dataclasses.replace(beam(), J_b=with_value(beam().J_b, (1, 0, 0), 0.3)),
            [QD, QD],
            POINTS,
        ),
        ("far point", beam(), [QD, QD], np.vstack([POINTS, [[2e6, 0.0, 0.0]]])),
        ("no point", beam(), [QD, QD], np.zeros((0, 3))),
        ("non-finite point", beam(), [QD, QD], with_value(POINTS, (1, 2), math.nan)),
        ("radius", dataclasses.replace(beam(), radius=np.array([0.05, 0.0])), [QD, QD], POINTS),
        ("zero radius", dataclasses.replace(beam(), radius=np.zeros(2)), [QD, QD], POINTS),
        ("integer zero radius", dataclasses.replace(beam(), radius=np.zeros(2, dtype=int)), [QD, QD], POINTS),
        ("object radius", dataclasses.replace(beam(), radius=np.array([None, None])), [QD, QD], POINTS),
        ("wrong length", beam(), [QD, np.ones(3)], POINTS),
        ("integer velocity", beam(), [np.array([1, 0]), QD], POINTS),
        ("on the segment", beam(), [QD, QD], np.array([[0.2, 0.0, 0.3], [0.5, 0.4, 0.3]])),
        ("at rest", beam(), [np.zeros(2), QD], POINTS),
    ],
)
def test_every_path_equals_evaluate_cycle(name: str, state, velocities, points) -> None:
    assert_same(state, velocities, cloud(points), 0.25, 0.05, cloud_age=0.1)
    assert route(state, velocities, cloud(points), 0.25, 0.05, cloud_age=0.1) == ROUTES[name]


@pytest.mark.parametrize(
    ("T", "kw"),
    [
        (0.25, dict(cull=False)),
        (0.0, {}),  # ValueError: stopping_time
        (1, {}),  # an int T_s: the pair's times stay as evaluate_cycle makes them
        (np.float64(0.25), {}),
        (0.25, dict(cloud_age=-1.0)),
        (0.25, dict(cloud_age=math.inf)),
        (0.25, dict(rule=RuleParams(stopping_time=9.0))),
        (
            0.25,
            dict(
                rule=RuleParams(
                    rule="iso15066-ssm", reaction_time=0.1, human_speed_near=1.6, human_speed_far=1.6
                )
            ),
        ),
        (0.25, dict(rule=RuleParams(human_speed_near=0.5, human_speed_far=0.5))),
    ],
)
def test_arguments_equal_evaluate_cycle(T, kw) -> None:
    assert_same(beam(), [QD, QD * 0.5], cloud(POINTS), T, 0.05, **kw)


def test_the_numpy_kernel_equals_evaluate_cycle() -> None:
    before = _kernel.active_kernel()
    _kernel.set_kernel("numpy")
    try:
        assert_same(beam(), [QD, QD * 0.5], cloud(POINTS), 0.25, 0.05)
    finally:
        _kernel.set_kernel(before)


def test_the_rule_of_another_stopping_time_is_not_reused() -> None:
    # the resolved rule is kept for the next cycle of the same rule object: another T_s (or a T_s
    # of another type) must resolve anew
    rule = RuleParams(stopping_time=1.0)
    for T in (0.25, 0.5, np.float64(0.5), 0.25):
        new = evaluate_velocities(beam(), [QD], cloud(POINTS), T, 0.05, rule=rule)[0]
        assert new.binding is not None
        assert new.binding.S_s == pytest.approx(new.binding.approach_speed * float(T), rel=1e-12)
        assert differences(new, evaluate_cycle(beam(), QD, cloud(POINTS), T, 0.05, rule=rule)) == []
    for T in (0.25, 0.5, np.float64(0.5), 0.25):
        new = evaluate_velocities(beam(), [QD], cloud(POINTS), T, 0.05)[0]
        assert differences(new, evaluate_cycle(beam(), QD, cloud(POINTS), T, 0.05)) == []


# ----------------------------------------------------------------------------- properties


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), S=st.integers(1, 4), P=st.integers(1, 30), close=st.booleans())
def test_random_cycles_equal_evaluate_cycle(seed: int, S: int, P: int, close: bool) -> None:
    rng = np.random.default_rng(seed)
    c = random_cycle(rng, S, P, close, "quasi-static")
    measured = c.qd * rng.uniform(-1.5, 1.5) + rng.normal(size=c.qd.size) * 0.1
    assert_same(c.state, [c.qd, measured], c.humans, c.T, c.d_min, cloud_age=float(rng.uniform(0, 0.2)))
