"""The engine against the brute-force reference (CONTRACT §4 definitions, sampled + refined).

Done-when of issue 2: utilisation, delta, delta_ssm, delta_pfl and the binding (segment, point,
s*) match on >= 10,000 random pairs and >= 500 random whole cycles (quasi-static and transient,
with and without close-range pairs), delta to 1e-9 relative, and the engine's delta never
exceeds the sampled reference's delta (a sampled maximum can only underestimate utilisation).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ssmcheck.criterion import _kernel, evaluate_cycle

from .cases import random_cycle
from .reference import batch_ratio, batch_reference, cycle_reference

REL = 1e-9
PAIRS_PER_EXAMPLE = 500
PAIR_EXAMPLES = 20
CYCLES_PER_EXAMPLE = 50
CYCLE_EXAMPLES = 10
SEEDS = st.integers(0, 2**32 - 1)


def _delta(u: float) -> float:
    return 1.0 if not u > 1 else (0.0 if math.isinf(u) else 1.0 / u)


def _close(a: float, b: float, rel: float = REL, abs_: float = 1e-13) -> bool:
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= rel * max(abs(a), abs(b)) + abs_


def _pair_args(arrays: dict, k: int) -> tuple:
    a = arrays
    keys = ("r_a", "r_b", "J_a", "J_b", "B_inv", "qd", "p", "C", "mh", "T")
    return tuple(np.asarray(a[key][k : k + 1]) for key in keys)


def _value_at(kind: str, arrays: dict, k: int, s: float) -> float:
    v = batch_ratio(kind, np.array([[s]]), *_pair_args(arrays, k))[0, 0]
    return -math.inf if math.isnan(v) else float(v)


def check_cycle(ev, ref: dict, arrays: dict, P: int, offset: int = 0) -> dict:
    """Assert the engine's evaluation matches the reduced reference; return what was checked."""
    u = ref["u"]
    assert ev.delta <= _delta(u), (ev.delta, _delta(u))  # one-sided: never above the sampled delta
    assert ev.delta_ssm <= _delta(ref["u_ssm"]) and ev.delta_pfl <= _delta(ref["u_pfl"])
    assert _close(ev.utilisation, u), (ev.utilisation, u)
    assert _close(ev.delta, _delta(u)), (ev.delta, _delta(u))
    assert _close(ev.utilisation_ssm, ref["u_ssm"]) and _close(ev.delta_ssm, _delta(ref["u_ssm"]))
    assert _close(ev.utilisation_pfl, ref["u_pfl"]) and _close(ev.delta_pfl, _delta(ref["u_pfl"]))
    checked = {"binding": 0, "s_star": 0}
    if not u > 0:
        assert ev.segment == -1 and ev.point == -1 and math.isnan(ev.margin)
        return checked
    kind = "pfl" if ev.close_range else "combined"
    k = offset + ev.segment * P + ev.point
    assert _close(_value_at(kind, arrays, k, ev.s_star), u), "engine's binding does not attain u"
    assert _close(ev.approach_speed / ev.allowed_speed, ev.utilisation, 1e-8)
    assert _close(ev.margin, ev.allowed_speed - ev.approach_speed, 1e-12, 1e-12)
    if ref["gap"] > 1e-6:
        assert (ev.segment, ev.point, kind) == (ref["segment"], ref["point"], ref["kind"])
        checked["binding"] = 1
        kr = offset + ref["segment"] * P + ref["point"]
        nb = [_value_at(kind, arrays, kr, ref["s"] + h) for h in (-1e-3, 1e-3) if 0 <= ref["s"] + h <= 1]
        if max(nb) < u * (1 - 1e-7):  # a non-flat maximum: s* is well determined
            assert abs(ev.s_star - ref["s"]) <= 1e-4, (ev.s_star, ref["s"])
            checked["s_star"] = 1
    return checked


def _concat(dicts: list[dict]) -> dict:
    return {key: np.concatenate([np.asarray(d[key]) for d in dicts]) for key in dicts[0]}


def _run(seed: int, count: int, shape, tally: dict) -> None:
    rng = np.random.default_rng(seed)
    cycles = []
    n = int(rng.integers(2, 8))
    for _ in range(count):
        S, P = shape(rng)
        contact = "transient" if rng.random() < 0.5 else "quasi-static"
        cycles.append(random_cycle(rng, S, P, close=bool(rng.random() < 0.5), contact=contact, n=n))
    pair_sets = [c.pair_arrays() for c in cycles]
    arrays = _concat([ps[2] for ps in pair_sets])
    d_min = np.concatenate([np.full(ps[0].size, c.d_min) for c, ps in zip(cycles, pair_sets)])
    ref_pairs = batch_reference(arrays, d_min)
    offset = 0
    for c, (si, _, _) in zip(cycles, pair_sets):
        sl = slice(offset, offset + si.size)
        ref = cycle_reference(ref_pairs, sl, c.humans.n_points)
        ev = evaluate_cycle(c.state, c.qd, c.humans, c.T, c.d_min)
        got = check_cycle(ev, ref, arrays, c.humans.n_points, offset)
        tally["cycles"] += 1
        tally["pairs"] += si.size
        tally["close"] += int(np.any(ref_pairs["close"][sl]))
        tally["transient"] += int(c.contact == "transient")
        tally["binding"] += got["binding"]
        tally["s_star"] += got["s_star"]
        tally["fallback"] += int(ev.n_fallback > 0)
        offset += si.size


def _tally() -> dict:
    return dict(cycles=0, pairs=0, close=0, transient=0, binding=0, s_star=0, fallback=0)


@pytest.fixture(params=["numba", "numpy"])
def kernel(request):
    """Both engine kernels (the compiled one falls back to numpy if numba is unavailable)."""
    _kernel.set_kernel(request.param)
    yield _kernel.active_kernel()
    _kernel.set_kernel("auto")


@pytest.mark.req("SSM-REQ-001", "SSM-REQ-009")
def test_random_pairs_match_reference(kernel):
    """10,000 single pairs on the compiled kernel (the production path); 2,000 on numpy."""
    tally = _tally()
    examples = PAIR_EXAMPLES if kernel == "numba" else PAIR_EXAMPLES // 5

    @settings(max_examples=examples, deadline=None, derandomize=True, database=None)
    @given(seed=SEEDS)
    def one_batch(seed):
        _run(seed, PAIRS_PER_EXAMPLE, lambda rng: (1, 1), tally)

    one_batch()
    want = PAIRS_PER_EXAMPLE * examples
    assert want >= (10_000 if kernel == "numba" else 2_000)
    assert tally["pairs"] >= want, tally
    assert tally["close"] >= want // 10 and tally["transient"] >= want // 10, tally
    assert tally["binding"] >= 0.4 * want and tally["s_star"] >= 0.3 * want, tally
    assert tally["fallback"] <= 0.01 * want, tally  # the exact path, not the safety net, decides


@pytest.mark.req("SSM-REQ-005", "SSM-REQ-010")
def test_random_cycles_match_reference(kernel):
    tally = _tally()

    @settings(max_examples=CYCLE_EXAMPLES, deadline=None, derandomize=True, database=None)
    @given(seed=SEEDS)
    def one_batch(seed):
        _run(seed, CYCLES_PER_EXAMPLE, lambda rng: (int(rng.integers(1, 7)), int(rng.integers(1, 13))), tally)

    one_batch()
    assert tally["cycles"] >= 500, tally
    assert tally["close"] >= 100 and tally["transient"] >= 100, tally
    assert tally["binding"] >= 250, tally
    assert tally["fallback"] <= 5, tally


def test_checker_can_fail():
    """The comparison rejects an evaluation that is off by 1e-8 in delta or binds elsewhere."""
    import dataclasses

    rng = np.random.default_rng(4)
    bad = 0
    for _ in range(40):
        c = random_cycle(rng, 3, 6, close=False, contact="quasi-static", n=5)
        _, _, arrays = c.pair_arrays()
        ref = cycle_reference(batch_reference(arrays, c.d_min), slice(None), c.humans.n_points)
        ev = evaluate_cycle(c.state, c.qd, c.humans, c.T, c.d_min)
        check_cycle(ev, ref, arrays, c.humans.n_points)
        if not (ev.delta < 1 and ref["gap"] > 1e-6):
            continue
        worse = [
            dataclasses.replace(ev, delta=ev.delta * (1 + 1e-8)),
            dataclasses.replace(ev, utilisation=ev.utilisation * (1 - 1e-8)),
            dataclasses.replace(ev, s_star=min(ev.s_star + 0.01, 1.0) if ev.s_star < 1 else 0.99),
            dataclasses.replace(ev, point=(ev.point + 1) % c.humans.n_points),
        ]
        for w in worse:
            with pytest.raises(AssertionError):
                check_cycle(w, ref, arrays, c.humans.n_points)
        bad += 1
    assert bad >= 5
