"""The compiled (numba) kernel against the pure-numpy path, and both against the brute force.

Both kernels must give the same cycle evaluation: utilisation, deltas (SSM, PFL, combined) to
1e-12 relative, the same binding segment and point, the same close-range flag, s* to 1e-6 (a
flat maximum locates s* only to ~sqrt(eps)), on random cycles and on every degenerate case.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ssmcheck.criterion import HumanPoints, NonFiniteError, RobotState, _kernel, evaluate_cycle
from ssmcheck.criterion.regions import ISO_TS_15066_TABLE, region_constant

from .reference import random_inverse_inertia, random_rigid_segment, reference_cycle

pytestmark = pytest.mark.skipif(_kernel._load_numba() is None, reason="numba not importable")

REL = 1e-12
N_JOINTS = 7


@pytest.fixture
def use_kernel():
    """Switch kernels inside a test; restores the previous selection."""
    before = _kernel._requested
    yield _kernel.set_kernel
    _kernel.set_kernel(before)


def _both(use_kernel, state, qd, humans, T, d_min, cull=True):
    use_kernel("numpy")
    a = evaluate_cycle(state, qd, humans, T, d_min, cull=cull)
    use_kernel("numba")
    assert _kernel.active_kernel() == "numba"
    b = evaluate_cycle(state, qd, humans, T, d_min, cull=cull)
    return a, b


def _close(x: float, y: float, rel: float = REL, abs_: float = 1e-15) -> bool:
    if math.isnan(x) or math.isnan(y):
        return math.isnan(x) and math.isnan(y)
    if math.isinf(x) or math.isinf(y):
        return x == y
    return abs(x - y) <= rel * max(abs(x), abs(y)) + abs_


def assert_same(a, b, fallback_rel: float = 1e-8):
    """Same evaluation from both kernels (looser only where a bracketing fallback ran)."""
    rel = REL if (a.n_fallback == 0 and b.n_fallback == 0) else fallback_rel
    for name in ("utilisation", "delta", "utilisation_ssm", "delta_ssm", "utilisation_pfl", "delta_pfl"):
        assert _close(getattr(a, name), getattr(b, name), rel), (name, getattr(a, name), getattr(b, name))
    assert a.min_distance == b.min_distance
    assert (a.segment, a.point, a.close_range) == (b.segment, b.point, b.close_range)
    if a.segment >= 0:
        assert abs(a.s_star - b.s_star) <= 1e-6, (a.s_star, b.s_star)
        for name in ("approach_speed", "allowed_speed", "margin"):
            assert _close(getattr(a, name), getattr(b, name), 1e-9, 1e-12), name
    else:
        assert math.isnan(b.margin) and math.isnan(b.s_star)


def random_state(rng, S: int, lengths=None) -> tuple[RobotState, list]:
    segs = [random_rigid_segment(rng, N_JOINTS, None if lengths is None else lengths[i]) for i in range(S)]
    state = RobotState(
        np.array([s[0] for s in segs]),
        np.array([s[1] for s in segs]),
        np.array([s[2] for s in segs]),
        np.array([s[3] for s in segs]),
        random_inverse_inertia(rng, N_JOINTS),
    )
    return state, segs


def random_humans(rng, P: int, transient: bool, centre=None, spread=0.6) -> HumanPoints:
    names = sorted(ISO_TS_15066_TABLE)
    region = rng.integers(0, len(names), P)
    contact = "transient" if transient else "quasi-static"
    C = (
        np.array([region_constant(ISO_TS_15066_TABLE[names[r]], contact, 1.0) for r in region])
        if P
        else np.zeros(0)
    )
    mh = rng.choice([0.0, 0.25, 1.0 / 3.0, 1.0 / 40.0], P) if transient else np.zeros(P)
    centre = np.zeros(3) if centre is None else centre
    pts = centre + rng.uniform(-spread, spread, (P, 3))
    return HumanPoints(pts, C, mh, region)


@pytest.mark.parametrize("seed", range(40))
def test_random_cycles_match(use_kernel, seed):
    rng = np.random.default_rng(1000 + seed)
    state, _ = random_state(rng, int(rng.integers(1, 7)))
    humans = random_humans(rng, int(rng.integers(1, 60)), bool(seed % 2))
    qd = rng.normal(size=N_JOINTS) * rng.choice([0.1, 1.0, 3.0])
    T = float(rng.uniform(0.05, 1.0))
    d_min = float(rng.choice([0.0, 0.05, 0.3, 2.0]))
    a, b = _both(use_kernel, state, qd, humans, T, d_min)
    assert_same(a, b)
    assert b.n_fallback == 0  # the exact path alone found every maximum
    use_kernel("numba")
    assert_same(b, evaluate_cycle(state, qd, humans, T, d_min, cull=False))


def test_many_points_and_many_inverse_masses(use_kernel):
    """More than the kernel's distinct-m_H^-1 table: the engine groups them itself."""
    rng = np.random.default_rng(7)
    state, _ = random_state(rng, 4)
    h = random_humans(rng, 400, True)
    h = HumanPoints(h.points, h.C, rng.uniform(0.0, 0.5, 400), h.region)
    a, b = _both(use_kernel, state, rng.normal(size=N_JOINTS), h, 0.3, 0.1)
    assert_same(a, b)


def _one_segment(rng, r_a, r_b, J_a, J_b):
    return RobotState(r_a[None], r_b[None], J_a[None], J_b[None], random_inverse_inertia(rng, N_JOINTS))


def test_zero_length_segment(use_kernel):
    rng = np.random.default_rng(3)
    state, _ = random_state(rng, 3, lengths=[0.3, 0.0, 0.2])
    h = random_humans(rng, 30, False, spread=0.8)
    a, b = _both(use_kernel, state, rng.normal(size=N_JOINTS), h, 0.25, 0.05)
    assert_same(a, b)


def test_point_on_segment(use_kernel):
    rng = np.random.default_rng(4)
    state, _ = random_state(rng, 2)
    h = random_humans(rng, 10, False)
    pts = h.points.copy()
    pts[3] = state.r_a[1] + 0.5 * (state.r_b[1] - state.r_a[1])  # exactly representable midpoint
    pts[4] = state.r_a[0]
    h = HumanPoints(pts, h.C, h.mh_inv, h.region)
    a, b = _both(use_kernel, state, rng.normal(size=N_JOINTS), h, 0.25, 0.05)
    assert b.min_distance == 0.0
    assert_same(a, b)


def test_non_moving_segment_and_no_motion(use_kernel):
    rng = np.random.default_rng(5)
    state, _ = random_state(rng, 3)
    J_a, J_b = state.J_a.copy(), state.J_b.copy()
    J_a[1] = 0.0
    J_b[1] = 0.0
    state = RobotState(state.r_a, state.r_b, J_a, J_b, state.B_inv)
    h = random_humans(rng, 40, True)
    a, b = _both(use_kernel, state, rng.normal(size=N_JOINTS), h, 0.25, 0.3)
    assert_same(a, b)
    a, b = _both(use_kernel, state, np.zeros(N_JOINTS), h, 0.25, 0.3)
    assert_same(a, b)
    assert b.utilisation == 0.0 and b.delta == 1.0 and b.segment == -1


def test_zero_C_huge_T_and_close_range(use_kernel):
    rng = np.random.default_rng(6)
    state, _ = random_state(rng, 3)
    h = random_humans(rng, 50, False, spread=0.5)
    C = h.C.copy()
    C[::3] = 0.0
    h = HumanPoints(h.points, C, h.mh_inv, h.region)
    qd = rng.normal(size=N_JOINTS)
    for T, d_min in ((0.25, 0.0), (1e6, 0.05), (0.25, 10.0), (1e-3, 0.2)):
        a, b = _both(use_kernel, state, qd, h, T, d_min)
        assert_same(a, b)


@pytest.mark.req("SSM-REQ-056")
def test_empty_cloud(use_kernel):
    rng = np.random.default_rng(8)
    state, _ = random_state(rng, 2)
    a, b = _both(use_kernel, state, rng.normal(size=N_JOINTS), random_humans(rng, 0, False), 0.25, 0.05)
    assert b.utilisation == 0.0 and b.min_distance == math.inf
    assert a == b or (a.delta == b.delta and a.min_distance == b.min_distance)


@pytest.mark.req("SSM-REQ-005")
@pytest.mark.parametrize("seed", range(25))
def test_numba_against_brute_force(use_kernel, seed):
    """The compiled kernel against the sampled reference (as /tmp/t1.py, fewer trials)."""
    rng = np.random.default_rng(50_000 + seed)
    n = 6
    segs = [random_rigid_segment(rng, n) for _ in range(2)]
    B_inv = random_inverse_inertia(rng, n)
    qd = rng.normal(size=n)
    pts = rng.uniform(-0.8, 0.8, (3, 3))
    C = rng.uniform(0.2, 1.2, 3)
    mh = rng.choice([0.0, 0.3], 3)
    T = float(rng.uniform(0.1, 1.0))
    d_min = float(rng.choice([0.0, 0.05, 0.3]))
    state = RobotState(
        np.array([s[0] for s in segs]),
        np.array([s[1] for s in segs]),
        np.array([s[2] for s in segs]),
        np.array([s[3] for s in segs]),
        B_inv,
    )
    use_kernel("numba")
    ev = evaluate_cycle(state, qd, HumanPoints(pts, C, mh, np.zeros(3, int)), T, d_min)
    ref = reference_cycle(segs, B_inv, qd, pts, C, mh, T, d_min)
    for got, want in (
        (ev.utilisation, ref["u"]),
        (ev.utilisation_ssm, ref["u_ssm"]),
        (ev.utilisation_pfl, ref["u_pfl"]),
    ):
        assert got >= want * (1 - 1e-12)  # a sampled maximum can only underestimate
        assert abs(got - want) <= 1e-9 * max(abs(want), 1e-300) or want == got == 0.0


def test_kernel_selection():
    with pytest.raises(ValueError):
        _kernel.set_kernel("fortran")
    before = _kernel._requested
    try:
        _kernel.set_kernel("numpy")
        assert _kernel.active_kernel() == "numpy" and _kernel.numba_kernel() is None
        _kernel.set_kernel("numba")
        assert _kernel.active_kernel() == "numba"
    finally:
        _kernel.set_kernel(before)


def test_non_rigid_segment_rejected_by_both(use_kernel):
    from ssmcheck.criterion.terms import NonRigidSegmentError

    rng = np.random.default_rng(9)
    state, _ = random_state(rng, 2)
    J_b = state.J_b.copy()
    J_b[1] += rng.normal(size=J_b[1].shape)  # far end no longer moves with the near end's body
    bent = RobotState(state.r_a, state.r_b, state.J_a, J_b, state.B_inv)
    h = random_humans(rng, 5, False)
    for kernel in ("numpy", "numba"):
        use_kernel(kernel)
        with pytest.raises(NonRigidSegmentError, match="segment 1"):
            evaluate_cycle(bent, rng.normal(size=N_JOINTS), h, 0.25, 0.05)


def test_non_finite_inputs_are_unverifiable_on_both_kernels(use_kernel):
    """A NaN point (the log layer drops them): never ok on either kernel, NonFiniteError."""
    rng = np.random.default_rng(10)
    state, _ = random_state(rng, 2)
    h = random_humans(rng, 8, False)
    pts = h.points.copy()
    pts[2, 1] = np.nan
    h = HumanPoints(pts, h.C, h.mh_inv, h.region)
    qd = rng.normal(size=N_JOINTS)
    for kernel in ("numpy", "numba"):
        use_kernel(kernel)
        with pytest.raises(NonFiniteError, match="non-finite input points"):
            evaluate_cycle(state, qd, h, 0.25, 0.05)


def test_unusable_numba_falls_back_to_numpy(monkeypatch):
    """If the compiled kernel cannot be built (e.g. no cache directory), numpy runs instead."""
    from ssmcheck.criterion import _kernel_numba

    def broken() -> None:
        raise RuntimeError("cannot cache function: no locator available")

    monkeypatch.setattr(_kernel, "_numba_module", None)
    monkeypatch.setattr(_kernel, "_numba_error", None)
    monkeypatch.setattr(_kernel, "_requested", "auto")
    monkeypatch.setattr(_kernel_numba, "warm_up", broken)
    assert _kernel.active_kernel() == "numpy"
    assert "no locator" in (_kernel.unavailable_reason() or "")
    rng = np.random.default_rng(11)
    state, _ = random_state(rng, 2)
    ev = evaluate_cycle(state, rng.normal(size=N_JOINTS), random_humans(rng, 5, False), 0.25, 0.05)
    assert 0.0 <= ev.delta <= 1.0
