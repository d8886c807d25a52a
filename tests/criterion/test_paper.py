"""The paper's closed form (ssmcheck.criterion.paper) against the engine, and its misprints.

Each misprinted variant and each of the two unsafe readings of Algorithm 1 (the unrestricted
argmin of line 4; returning after k_max iterations) gets a hard-coded case it gets wrong.
The cases were found by a seeded random search (2 joints, numbers rounded to 3 decimals);
the engine's delta is the truth (it matches the brute-force reference, test_engine_vs_reference).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ssmcheck.criterion import HumanPoints, RobotState, evaluate_cycle, paper
from ssmcheck.criterion.paper import Pair, algorithm1, feasible, pair_delta

from .reference import random_inverse_inertia, random_rigid_segment


def skew(L) -> np.ndarray:
    return np.array([[0, -L[2], L[1]], [L[2], 0, -L[0]], [-L[1], L[0], 0]])


def make_pair(r_a, L, J_a, J_w, A, qd, p, C, mh, T) -> Pair:
    """A rigid 2-joint pair: J_b = J_a - [L]x J_w; B^-1 = A A^T + 0.5 I."""
    r_a, L, J_a, J_w, A = (np.array(x, float) for x in (r_a, L, J_a, J_w, A))
    B_inv = A @ A.T + 0.5 * np.eye(A.shape[0])
    return Pair(
        r_a, r_a + L, J_a, J_a - skew(L) @ J_w, B_inv, np.array(qd, float), np.array(p, float), C, mh, T
    )


def engine(pair: Pair, d_min: float = 0.0):
    state = RobotState(pair.r_a[None], pair.r_b[None], pair.J_a[None], pair.J_b[None], pair.B_inv)
    humans = HumanPoints(pair.p[None], np.array([pair.C]), np.array([pair.mh]), np.array([0]))
    return evaluate_cycle(state, pair.qd, humans, pair.T, d_min)


#: gamma0 printed alpha0: the variant accepts 1.05 delta* (binding at the end s = 0).
CASE_GAMMA0 = make_pair(
    r_a=[0.322, -0.2, 0.136],
    L=[0.244, -0.226, -0.112],
    J_a=[[-0.307, -0.598], [0.385, 0.524], [0.32, 0.097]],
    J_w=[[-0.052, 0.239], [-0.732, 0.894], [1.045, 0.933]],
    A=[[-0.531, 0.078], [-0.166, 1.789]],
    qd=[0.359, -3.764],
    p=[0.554, -0.9, -0.419],
    C=0.565,
    mh=0.25,
    T=0.873,
)
#: 3 gamma2 s in eq. (17): wrong stationary points; the variant accepts 1.05 delta* and its
#: Algorithm 1 returns 0.907 for a true delta of 0.406 (interior binding, s* = 0.354).
CASE_DERIVATIVE = make_pair(
    r_a=[-0.181, 0.293, -0.181],
    L=[-0.71, -0.4, -0.107],
    J_a=[[0.115, -0.232], [-0.351, -0.923], [0.809, -0.44]],
    J_w=[[1.683, 1.561], [0.274, -0.573], [0.132, -1.153]],
    A=[[0.261, 0.003], [0.532, 0.95]],
    qd=[3.466, -0.777],
    p=[-0.414, 0.003, 0.052],
    C=0.366,
    mh=0.25,
    T=0.373,
)
#: gamma2 with 2(alpha1^2 + alpha0 alpha2): the variant rejects 0.9 delta* (a feasible delta);
#: its Algorithm 1 picks a wrong s* and returns 0.664 for a true delta of 0.287.
CASE_GAMMA2 = make_pair(
    r_a=[-0.458, 0.008, -0.293],
    L=[0.147, 0.304, -0.16],
    J_a=[[0.173, -0.199], [-0.055, -0.139], [-0.631, -0.197]],
    J_w=[[-1.585, 1.378], [1.039, 0.055], [0.287, 0.069]],
    A=[[0.208, 0.205], [-0.224, -0.152]],
    qd=[-2.621, -1.946],
    p=[-0.38, 0.175, -0.316],
    C=0.841,
    mh=0.0,
    T=0.437,
)
#: Line 4 as printed (argmin f over all of [0, 1]): s* lands where g is very negative, m < 0,
#: and delta = 1 is accepted for a true delta of 0.515.
CASE_UNRESTRICTED = make_pair(
    r_a=[-0.46, -0.065, 0.154],
    L=[-0.22, -0.116, -0.305],
    J_a=[[0.077, 0.077], [0.205, -0.388], [-0.456, 0.61]],
    J_w=[[0.182, 1.746], [0.439, -1.462], [0.805, 1.235]],
    A=[[-0.451, -1.925], [0.665, -0.14]],
    qd=[0.555, -5.373],
    p=[-1.121, -0.639, -0.243],
    C=0.344,
    mh=0.0,
    T=0.706,
)
#: 11 iterations to converge: with k_max = 5, Algorithm 1 returns 0.550 for a true 0.489.
CASE_KMAX = make_pair(
    r_a=[0.048, 0.413, -0.236],
    L=[0.59, -0.128, 0.088],
    J_a=[[-0.665, -0.651], [-0.066, 0.532], [0.049, -0.039]],
    J_w=[[0.694, -0.891], [0.77, 1.435], [-0.446, -0.381]],
    A=[[0.478, 1.338], [1.464, -0.869]],
    qd=[-3.112, 0.231],
    p=[0.463, 0.342, -0.153],
    C=0.737,
    mh=0.25,
    T=0.819,
)

CASES = {
    "gamma0": CASE_GAMMA0,
    "derivative": CASE_DERIVATIVE,
    "gamma2": CASE_GAMMA2,
    "unrestricted": CASE_UNRESTRICTED,
    "kmax": CASE_KMAX,
}
TRUE_DELTA = {
    "gamma0": 0.894789277,
    "derivative": 0.405751040,
    "gamma2": 0.286773646,
    "unrestricted": 0.514676039,
    "kmax": 0.489216293,
}


def brackets_delta(pair: Pair, delta: float, variant: str) -> bool:
    """The variant's check accepts delta and rejects delta (1 + 1e-6): it locates delta."""
    return feasible(delta, pair, variant) and not feasible(delta * (1 + 1e-6), pair, variant)


def search_agrees(pair: Pair, delta: float, variant: str) -> bool:
    """Algorithm 1 (restricted, iterated to convergence) with this variant finds delta."""
    res = algorithm1(pair, restrict=True, k_max=200, variant=variant)
    return res.converged and abs(res.delta - delta) <= 1e-9 * delta


@pytest.mark.req("SSM-REQ-007")
@pytest.mark.parametrize("name", sorted(CASES))
def test_cases_true_delta(name):
    """The hard-coded numbers still mean what the comments say (engine = corrected paper)."""
    ev = engine(CASES[name])
    assert ev.delta == pytest.approx(TRUE_DELTA[name], rel=1e-8)
    assert brackets_delta(CASES[name], ev.delta, "corrected")
    assert search_agrees(CASES[name], ev.delta, "corrected")


@pytest.mark.parametrize(
    "name, variant, expected",
    [
        ("gamma0", "corrected", True),
        ("gamma0", "misprint_gamma0", False),
        ("derivative", "corrected", True),
        ("derivative", "misprint_derivative", False),
        ("gamma2", "corrected", True),
        ("gamma2", "misprint_gamma2", False),
    ],
)
def test_feasibility_check_locates_delta(name, variant, expected):
    """The check accepts the engine's delta and rejects delta (1 + 1e-6); each misprint fails."""
    assert brackets_delta(CASES[name], engine(CASES[name]).delta, variant) is expected


def test_misprints_are_unsafe_or_conservative():
    """How each misprint fails: gamma0 and the derivative accept an unsafe delta, gamma2
    rejects a safe one; and Algorithm 1 run with the derivative or gamma2 misprint returns
    an unsafe delta."""
    d0, dd, d2 = (engine(CASES[k]).delta for k in ("gamma0", "derivative", "gamma2"))
    assert feasible(1.05 * d0, CASE_GAMMA0, "misprint_gamma0") and not feasible(1.05 * d0, CASE_GAMMA0)
    assert feasible(1.05 * dd, CASE_DERIVATIVE, "misprint_derivative")
    assert not feasible(1.05 * dd, CASE_DERIVATIVE)
    assert not feasible(0.9 * d2, CASE_GAMMA2, "misprint_gamma2") and feasible(0.9 * d2, CASE_GAMMA2)
    for pair, variant, true in (
        (CASE_DERIVATIVE, "misprint_derivative", dd),
        (CASE_GAMMA2, "misprint_gamma2", d2),
    ):
        got = algorithm1(pair, k_max=200, variant=variant).delta
        assert got > 1.5 * true and not feasible(got, pair)


@pytest.mark.parametrize("variant, expected", [(v, v == "corrected") for v in paper.VARIANTS])
def test_each_variant_fails_somewhere(variant, expected):
    """Over the three misprint cases, only the corrected formulas locate every delta."""
    ok = all(
        brackets_delta(CASES[k], engine(CASES[k]).delta, variant)
        and search_agrees(CASES[k], engine(CASES[k]).delta, variant)
        for k in ("gamma0", "derivative", "gamma2")
    )
    assert ok is expected


@pytest.mark.req("SSM-REQ-005")
@pytest.mark.parametrize("restrict, expected", [(True, True), (False, False)])
def test_unrestricted_argmin_accepts_unsafe_delta(restrict, expected):
    pair = CASE_UNRESTRICTED
    true = engine(pair).delta
    res = algorithm1(pair, restrict=restrict, k_max=200)
    assert (abs(res.delta - true) <= 1e-9 * true) is expected
    if not restrict:
        assert res.delta == 1.0 and res.iterations == 1 and not feasible(1.0, pair)
        t = paper.terms(pair)
        _, s = paper.f_min(pair, 1.0, 0.0, 1.0)
        assert paper._poly(t.alpha, s) < 0  # s* where g < 0: the "safe" side


@pytest.mark.parametrize("k_max, expected", [(5, False), (11, True), (200, True)])
def test_k_max_five_returns_unsafe_delta(k_max, expected):
    pair = CASE_KMAX
    true = engine(pair).delta
    res = algorithm1(pair, restrict=True, k_max=k_max)
    assert res.converged is expected
    assert feasible(res.delta, pair) is expected
    if not expected:
        assert res.delta > 1.1 * true  # the printed line 11 hands back a violating delta
    else:
        assert abs(res.delta - true) <= 1e-9 * true


def test_algorithm1_iterates_never_below_true_delta():
    """delta_{k+1} = 1/ratio(s*_k) >= 1/max ratio: every iterate errs on the unsafe side."""
    pair = CASE_KMAX
    true = engine(pair).delta
    for k in range(1, 12):
        assert algorithm1(pair, k_max=k).delta >= true * (1 - 1e-12)


def test_variant_name_checked():
    with pytest.raises(ValueError):
        feasible(1.0, CASE_KMAX, "misprint_gamma7")


@settings(max_examples=25, deadline=None, derandomize=True, database=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_random_pairs_paper_equals_engine(seed):
    """Corrected + restricted Algorithm 1 to convergence = engine's per-pair delta (1e-9), and the
    paper's check accepts the engine's delta and rejects delta (1 + 1e-6)."""
    rng = np.random.default_rng(seed)
    checked = 0
    for _ in range(80):
        n = int(rng.integers(1, 8))
        r_a, r_b, J_a, J_b = random_rigid_segment(rng, n)
        p = r_a + rng.uniform(-0.2, 1.2) * (r_b - r_a) + rng.normal(size=3) * 0.3
        pair = Pair(
            r_a,
            r_b,
            J_a,
            J_b,
            random_inverse_inertia(rng, n),
            rng.normal(size=n) * 2,
            p,
            float(rng.uniform(0.02, 1.5)),
            float(rng.choice([0.0, 1 / 3, 1 / 0.6])),
            float(np.exp(rng.uniform(np.log(0.02), np.log(5.0)))),
        )
        ev = engine(pair)
        assert abs(pair_delta(pair) - ev.delta) <= 1e-9 * ev.delta
        if ev.delta < 1:
            assert brackets_delta(pair, ev.delta, "corrected")
            checked += 1
            if checked == 5:
                break
    assert checked >= 3
