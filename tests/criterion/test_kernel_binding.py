"""The compiled helpers of velocities.py (_kernel_binding) against the numpy they replace, bit
for bit (the sign of a zero included: a CSV prints -0.0):

- binding.compiled_pair (pair_floats) against binding.pair_terms(pair_at(...)) on random rows,
  with exact zeros and signed zeros among the values (hypothesis), every rule kind;
- state_bounds against state_summary and np.max(np.abs(B_inv), initial=0.0);
- evaluate.mass_bound (plain floats) against its numpy formula, overflow included;
- velocities._Row (the binding segment's numpy rows) against segment_terms of a one-segment
  state, non-contiguous arrays included;
- real cycles through evaluate_velocities against evaluate_cycle with that strict comparison;
- the comparison itself fails on a one-ulp change and on a zero of the other sign.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ssmcheck.criterion import RobotState, _kernel, evaluate_cycle
from ssmcheck.criterion.binding import (
    PairKey,
    SegmentRow,
    budgets,
    compiled_pair,
    pair_at,
    pair_rule,
    pair_terms,
)
from ssmcheck.criterion.evaluate import mass_bound
from ssmcheck.criterion.rules import RuleParams, paper_rule
from ssmcheck.criterion.terms import RIGIDITY_TOLERANCE, segment_terms
from ssmcheck.criterion.velocities import _helpers_kernel, _Row, evaluate_velocities

from .test_velocities import log_tasks, task_args

pytestmark = pytest.mark.skipif(_kernel.numba_kernel() is None, reason="numba kernel unavailable")


def strict_differences(a: object, b: object, where: str = "") -> list[str]:
    """Fields where a and b differ: type, and floats by their bits (NaN equal to NaN)."""
    if dataclasses.is_dataclass(a) and dataclasses.is_dataclass(b):
        if type(a) is not type(b):
            return [where or "type"]
        out: list[str] = []
        for f in dataclasses.fields(a):
            out += strict_differences(getattr(a, f.name), getattr(b, f.name), f"{where}{f.name}.")
        return out
    name = where.rstrip(".") or "value"
    if type(a) is not type(b):
        return [name]
    if isinstance(a, float):
        if math.isnan(a) or math.isnan(b):
            return [] if math.isnan(a) and math.isnan(b) else [name]
        return [] if a == b and math.copysign(1.0, a) == math.copysign(1.0, b) else [name]
    if isinstance(a, np.ndarray):
        same = a.shape == b.shape and a.tobytes() == b.tobytes()
        return [] if same else [name]
    return [] if a == b else [name]


def helpers():
    module = _helpers_kernel()
    assert module is not None
    return module


#: Values where a wrong order or start of a sum shows: zeros of both signs, exact small numbers.
SPECIAL = [0.0, -0.0, 1.0, -1.0, 0.5, -2.0, 3.0]


def draw(rng: np.random.Generator, shape: tuple[int, ...], special: float) -> np.ndarray:
    """Random normal values of mixed magnitude, a fraction `special` of them from SPECIAL."""
    x = rng.normal(size=shape) * 10.0 ** rng.uniform(-3, 2, size=shape)
    mask = rng.random(shape) < special
    x[mask] = rng.choice(SPECIAL, size=int(mask.sum()))
    return x


def random_rows(rng: np.random.Generator, special: float) -> SegmentRow:
    vec = [draw(rng, (3,), special) for _ in range(4)]
    mat = [draw(rng, (3, 3), special) for _ in range(3)]
    return SegmentRow(*vec, *mat)


RULES = [
    paper_rule(0.25),
    RuleParams(stopping_time=0.4),
    RuleParams(
        rule="iso15066-combined",
        stopping_time=0.2,
        reaction_time=0.1,
        human_speed_near=2.0,
        human_speed_far=1.6,
        human_speed_iso13855=True,
        sensor_uncertainty=0.01,
    ),
    RuleParams(
        rule="iso15066-ssm", stopping_time=0.3, reaction_time=0.05, human_speed_near=1.6, human_speed_far=1.6
    ),
    RuleParams(stopping_time=0.3, stopping="linear"),
]


@settings(max_examples=400, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    special=st.sampled_from([0.0, 0.3, 0.8, 1.0]),
    close=st.booleans(),
    rule_index=st.integers(0, len(RULES) - 1),
    s_kind=st.sampled_from(["random", "0", "1", "half"]),
    on_point=st.booleans(),
)
def test_compiled_pair_equals_pair_terms(seed, special, close, rule_index, s_kind, on_point) -> None:
    rng = np.random.default_rng(seed)
    rows = random_rows(rng, special)
    s = {"random": float(rng.uniform()), "0": 0.0, "1": 1.0, "half": 0.5}[s_kind]
    p = draw(rng, (3,), special)
    if on_point:  # d = 0: the axis of L stands in for n
        p = rows.r_a + s * rows.L
    C = float(rng.choice([0.0, 1.3, float(rng.uniform(0.1, 20.0))]))
    mh = float(rng.choice([0.0, 0.2, float(rng.uniform(0.0, 1.0))]))
    key = PairKey(int(rng.integers(0, 9)), int(rng.integers(0, 5000)), s, close, C, mh)
    rule = RULES[rule_index]
    cloud_age = float(rng.choice([0.0, 0.05, float(rng.uniform(0.0, 0.3))]))
    reported = (float(rng.normal()), float(rng.normal()))
    expected = pair_terms(pair_at(rows, p, s), key, rule, 0.0, cloud_age, reported)
    fast_rule, budget = pair_rule(rule), budgets(rule, cloud_age)
    assert fast_rule is not None and budget is not None
    got = compiled_pair(helpers(), rows, p, key, fast_rule, budget, reported)
    assert strict_differences(got, expected) == []


ZEROS = [0.0, -0.0, 1.0, -1.0]


@settings(max_examples=300, deadline=None, derandomize=True)
@given(
    values=st.lists(st.sampled_from(ZEROS), min_size=48, max_size=48),
    close=st.booleans(),
    s=st.sampled_from([0.0, 0.5, 1.0]),
)
def test_sums_of_signed_zeros_equal_numpy(values: list[float], close: bool, s: float) -> None:
    # rows and point made of 0.0, -0.0 and +-1 only: a sum of products that are all -0.0 is
    # 0.0 in numpy (its dot starts at 0.0), -0.0 in a sum started at its first term
    x = np.array(values)
    rows = SegmentRow(
        x[0:3],
        x[3:6],
        x[6:9],
        x[9:12],
        x[12:21].reshape(3, 3),
        x[21:30].reshape(3, 3),
        x[30:39].reshape(3, 3),
    )
    p = x[39:42]
    key = PairKey(0, 0, s, close, 1.3, 0.0)
    rule = RuleParams(stopping_time=0.25, reaction_time=0.1)
    reported = (0.0, 0.0)
    expected = pair_terms(pair_at(rows, p, s), key, rule, 0.0, 0.0, reported)
    got = compiled_pair(helpers(), rows, p, key, pair_rule(rule), budgets(rule, 0.0), reported)
    assert strict_differences(got, expected) == []


def test_an_all_negative_zero_dot_is_positive_zero() -> None:
    # e = (2, -0, -0), n = (1, -0, -0), w = (-0, 1, 1): every product of n . w is -0.0
    zero3, zero33 = np.zeros(3), np.zeros((3, 3))
    minus = np.array([-0.0, 0.0, 0.0])  # w = w_a + 0 dw: -0.0 + 0.0 * -0.0 = -0.0
    rows = SegmentRow(zero3, zero3, np.array([-0.0, 1.0, 1.0]), minus, zero33, zero33, zero33)
    key = PairKey(0, 0, 0.0, False, 1.3, 0.0)
    rule = RuleParams(stopping_time=0.25, reaction_time=0.1)
    p = np.array([2.0, -0.0, -0.0])
    got = compiled_pair(helpers(), rows, p, key, pair_rule(rule), budgets(rule, 0.0), (0.0, 0.0))
    assert math.copysign(1.0, got.S_s) == 1.0 and math.copysign(1.0, got.S_r) == 1.0
    expected = pair_terms(pair_at(rows, p, 0.0), key, rule, 0.0, 0.0, (0.0, 0.0))
    assert strict_differences(got, expected) == []


def test_the_comparison_sees_one_ulp_and_a_signed_zero() -> None:
    rng = np.random.default_rng(3)
    rows = random_rows(rng, 0.0)
    key = PairKey(1, 2, 0.25, False, 1.3, 0.2)
    rule = paper_rule(0.25)
    got = compiled_pair(
        helpers(), rows, rng.normal(size=3), key, pair_rule(rule), budgets(rule, 0.0), (0.1, 0.2)
    )
    up = dataclasses.replace(got, mr_inv=math.nextafter(got.mr_inv, math.inf))
    assert strict_differences(got, up) == ["mr_inv"]
    zero = dataclasses.replace(got, S_r=0.0)
    assert strict_differences(zero, dataclasses.replace(got, S_r=-0.0)) == ["S_r"]
    assert strict_differences(got, dataclasses.replace(got, distance=np.float64(got.distance))) == [
        "distance"
    ]


def test_a_perturbed_row_changes_the_pair() -> None:
    # the compiled pair follows its inputs (an equality test that cannot fail would pass here
    # too): a small change of M_aa changes m_R^-1, in both computations alike
    rng = np.random.default_rng(5)
    rows = random_rows(rng, 0.0)
    rule = paper_rule(0.25)
    key = PairKey(0, 0, 0.4, False, 1.3, 0.2)
    p = rng.normal(size=3)
    args = (pair_rule(rule), budgets(rule, 0.0), (0.1, 0.2))
    base = compiled_pair(helpers(), rows, p, key, *args)
    M = rows.M_aa * (1.0 + 2.0**-30)
    bumped_rows = rows._replace(M_aa=M)
    bumped = compiled_pair(helpers(), bumped_rows, p, key, *args)
    assert "mr_inv" in strict_differences(base, bumped)
    expected = pair_terms(pair_at(bumped_rows, p, 0.4), key, rule, 0.0, 0.0, (0.1, 0.2))
    assert strict_differences(bumped, expected) == []


@pytest.mark.parametrize(
    "rule",
    [
        RuleParams(stopping_time=np.float64(0.25)),  # numpy T_s: pair_terms keeps numpy floats
        RuleParams(stopping_time=0.25, human_speed_near=0, human_speed_far=0),  # int v_h
    ],
)
def test_rules_of_other_types_stay_with_pair_terms(rule: RuleParams) -> None:
    assert pair_rule(rule) is None


def test_a_numpy_cloud_age_stays_with_pair_terms() -> None:
    assert budgets(paper_rule(0.25), np.float64(0.1)) is None
    assert budgets(paper_rule(0.25), 0.1) == (0.0, 0.0)


@settings(max_examples=100, deadline=None, derandomize=True)
@given(
    seed=st.integers(0, 2**32 - 1),
    S=st.integers(1, 5),
    n=st.integers(1, 9),
    scale=st.sampled_from([1e-3, 1.0, 1e150]),
)
def test_state_bounds_equal_state_summary_and_numpy(seed, S, n, scale) -> None:
    rng = np.random.default_rng(seed)
    r_a, r_b = rng.normal(size=(S, 3)), rng.normal(size=(S, 3))
    J_a, J_b = rng.normal(size=(S, 3, n)) * scale, rng.normal(size=(S, 3, n)) * scale
    B_inv = draw(rng, (n, n), 0.3) * scale
    h = helpers()
    finite, reach, j_max, rigid, b_max = h.state_bounds(r_a, r_b, J_a, J_b, B_inv, RIGIDITY_TOLERANCE)
    assert (finite, reach, j_max, rigid) == h.state_summary(r_a, r_b, J_a, J_b, B_inv, RIGIDITY_TOLERANCE)
    assert strict_differences(b_max, float(np.max(np.abs(B_inv), initial=0.0))) == []
    B_inv[0, 0] = math.nan
    assert h.state_bounds(r_a, r_b, J_a, J_b, B_inv, RIGIDITY_TOLERANCE)[0] is False


def numpy_mass_bound(n: int, j_max: float, b_max: float) -> float:
    """evaluate.mass_bound as it was written in numpy (inf * 0 is NaN in both)."""
    with np.errstate(over="ignore", invalid="ignore"):
        return float(4.0 * n * n * np.float64(j_max) * j_max * b_max)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(
    n=st.integers(1, 64),
    j_max=st.floats(0.0, 1e300, allow_nan=False),
    b_max=st.floats(0.0, 1e300, allow_nan=False),
)
def test_mass_bound_equals_its_numpy_formula(n: int, j_max: float, b_max: float) -> None:
    assert strict_differences(mass_bound(n, j_max, b_max), numpy_mass_bound(n, j_max, b_max)) == []


def test_mass_bound_overflows_to_inf() -> None:
    assert mass_bound(7, 1e200, 1e100) == math.inf == numpy_mass_bound(7, 1e200, 1e100)


def expected_rows(state: RobotState, k: int, qd: np.ndarray) -> SegmentRow:
    one = RobotState(
        state.r_a[k : k + 1], state.r_b[k : k + 1], state.J_a[k : k + 1], state.J_b[k : k + 1], state.B_inv
    )
    seg = segment_terms(one, qd, rigid=True)  # the random states are not rigid
    return SegmentRow(seg.r_a[0], seg.L[0], seg.w_a[0], seg.dw[0], seg.M_aa[0], seg.M_s[0], seg.M_dd[0])


@settings(max_examples=60, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), S=st.integers(1, 7), n=st.integers(1, 9), strided=st.booleans())
def test_rows_equal_segment_terms_of_one_segment(seed, S, n, strided) -> None:
    rng = np.random.default_rng(seed)
    arrays = [draw(rng, shape, 0.2) for shape in ((S, 3), (S, 3), (S, 3, n), (S, 3, n), (n, n))]
    if strided:  # the audit's states are views into a batch (not C-contiguous)
        arrays = [np.repeat(a, 2, axis=-1)[..., ::2] for a in arrays]
    state = RobotState(*arrays)
    qd, qd2 = draw(rng, (n,), 0.2), draw(rng, (n,), 0.2)
    k = int(rng.integers(0, S))
    row = _Row.of(state, k, qd, True)
    for got, want in zip(row.terms, expected_rows(state, k, qd)):
        assert strict_differences(got, want) == []
    for got, want in zip(row.with_velocity(qd2), expected_rows(state, k, qd2)):
        assert strict_differences(got, want) == []


@pytest.mark.parametrize(("log", "every"), [("handover_mixed.mcap", 9), ("ur5_intrusion_mixed.mcap", 7)])
def test_real_cycles_equal_evaluate_cycle_to_the_bit(log: str, every: int) -> None:
    compared = 0
    for task in log_tasks(log)[::every]:
        args, kw = task_args(task)
        state, velocities, humans, T, d_min = args
        for qd, ev in zip(velocities, evaluate_velocities(*args, **kw)):
            assert strict_differences(ev, evaluate_cycle(state, qd, humans, T, d_min, **kw)) == []
            compared += ev.binding is not None
    assert compared > 50


def test_cycle_fields_are_the_evaluations_fields_in_order() -> None:
    """CycleEvaluation(*fields, binding) relies on CycleFields naming CycleEvaluation's fields
    up to n_fallback, in its order, with the same types: a field added to one and not the other
    would shift every later value silently."""
    import dataclasses
    import typing

    from ssmcheck.criterion.engine import CycleFields
    from ssmcheck.criterion.types import CycleEvaluation

    names = [f.name for f in dataclasses.fields(CycleEvaluation)]
    fields = names[: names.index("binding")]
    assert CycleFields._fields == tuple(fields)
    hints = typing.get_type_hints(CycleEvaluation)
    assert typing.get_type_hints(CycleFields) == {name: hints[name] for name in fields}
