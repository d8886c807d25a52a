"""The segment's mass floor (_kernel_mass_floor): lam never above the smallest eigenvalue of
M(s) = J(s) B^-1 J(s)^T along the segment, computed here from J_a, J_b and B^-1 by numpy; close
to it when M(s) is well conditioned; none for a segment that cannot move in every direction. The
combined cell bound it gives holds for every point of the cell against the ratio from its
definition, and the cells' regions (smallest C and m_H^-1) equal numpy's."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ssmcheck.criterion import _kernel
from ssmcheck.criterion.cells import point_cells

from .reference import pair_ratio, random_inverse_inertia, random_rigid_segment

SEEDS = st.integers(0, 2**32 - 1)
#: Nodes of s where the reference takes lambda_min of M(s) (its minimum over them is at least
#: the true minimum, so lam <= it is a necessary condition).
REFERENCE_NODES = 2001


@pytest.fixture(scope="module")
def kernel():
    k = _kernel.numba_kernel()
    if k is None:
        pytest.skip(f"numba kernel unavailable: {_kernel.unavailable_reason()}")
    return k


@pytest.fixture(scope="module")
def floors(kernel):
    from ssmcheck.criterion import _kernel_mass_floor

    return _kernel_mass_floor


def smallest_eigenvalue_along(J_a, J_b, B_inv) -> float:
    """min over s of lambda_min(J(s) B^-1 J(s)^T), J(s) = J_a + s (J_b - J_a), from definitions."""
    s = np.linspace(0.0, 1.0, REFERENCE_NODES)
    J = J_a[None] + s[:, None, None] * (J_b - J_a)[None]
    M = np.einsum("kin,nm,kjm->kij", J, B_inv, J)
    return float(np.linalg.eigvalsh(0.5 * (M + np.transpose(M, (0, 2, 1))))[:, 0].min())


def random_segment(seed: int, n: int):
    rng = np.random.default_rng(seed)
    r_a, r_b, J_a, J_b = random_rigid_segment(rng, n)
    B_inv = random_inverse_inertia(rng, n) * rng.choice([0.01, 1.0, 30.0])
    return r_a, r_b, J_a, J_b, B_inv, rng.normal(size=n)


def mass_terms(kernel, r_a, r_b, J_a, J_b, B_inv, qd):
    L, w_a, dw, Maa, _Mad, Ms, Mdd, bad = kernel.segment_arrays(
        r_a[None], r_b[None], J_a[None], J_b[None], B_inv, qd, 1e-6
    )
    assert bad < 0
    return Maa, Ms, Mdd


@settings(max_examples=300, deadline=None)
@given(seed=SEEDS, n=st.integers(1, 7))
def test_the_floor_is_never_above_the_smallest_eigenvalue(kernel, floors, seed, n):
    r_a, r_b, J_a, J_b, B_inv, qd = random_segment(seed, n)
    lam = floors.segment_mass_floors(*mass_terms(kernel, r_a, r_b, J_a, J_b, B_inv, qd))[0]
    assert lam <= smallest_eigenvalue_along(J_a, J_b, B_inv)
    assert lam == -np.inf or lam > 0


def test_the_floor_is_close_when_the_segment_can_move_every_way(kernel, floors):
    # a floor of -inf or 0 everywhere would pass the test above and cull nothing
    ratios = []
    for seed in range(200):
        r_a, r_b, J_a, J_b, B_inv, qd = random_segment(seed, 6)
        lam = floors.segment_mass_floors(*mass_terms(kernel, r_a, r_b, J_a, J_b, B_inv, qd))[0]
        ratios.append(lam / smallest_eigenvalue_along(J_a, J_b, B_inv))
    assert np.median(ratios) > 0.9
    assert np.mean(np.asarray(ratios) > 0.5) > 0.8


def test_a_segment_that_cannot_move_every_way_gets_no_floor(kernel, floors):
    for n in (1, 2):  # M(s) has rank n < 3: lambda_min is 0
        r_a, r_b, J_a, J_b, B_inv, qd = random_segment(n, n)
        assert floors.segment_mass_floors(*mass_terms(kernel, r_a, r_b, J_a, J_b, B_inv, qd))[0] == -np.inf


@settings(max_examples=500, deadline=None)
@given(seed=SEEDS)
def test_the_eigenvalue_floor_of_one_matrix(floors, seed):
    # clustered, spread, near-singular and indefinite symmetric 3 x 3 matrices
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    kind = rng.integers(0, 4)
    if kind == 0:
        eig = 1.0 + rng.normal(scale=1e-7, size=3)
    elif kind == 1:
        eig = 10.0 ** rng.uniform(-8, 2, 3)
    elif kind == 2:
        eig = np.array([1.0, 1.0, 10.0 ** rng.uniform(-16, -6)])
    else:
        eig = rng.normal(size=3)
    M = Q @ np.diag(eig) @ Q.T
    M = 0.5 * (M + M.T)
    got = floors._lambda_min_floor(M[0, 0], M[1, 1], M[2, 2], M[0, 1], M[0, 2], M[1, 2])
    true = np.linalg.eigvalsh(M)[0]
    assert got <= true
    if true < -1e-12 * np.abs(eig).max():
        assert got == -np.inf
    if kind in (0, 1) and eig.max() < 1e4 * eig.min():
        # Newton's iterates, proved, lose almost nothing; worse conditioned matrices may not be
        # proved positive definite at all (-inf: no floor, which is safe)
        assert got >= 0.99 * true


@settings(max_examples=150, deadline=None)
@given(seed=SEEDS)
def test_the_combined_cell_bound_holds_for_every_point(kernel, floors, seed):
    from ssmcheck.criterion._kernel_cell_bounds import _cell_bounds

    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 7))
    S = int(rng.integers(1, 4))
    parts = [random_rigid_segment(rng, n) for _ in range(S)]
    r_a, r_b, J_a, J_b = (np.array([p[i] for p in parts]) for i in range(4))
    B_inv = random_inverse_inertia(rng, n)
    qd = rng.normal(scale=1.5, size=n)
    pts = np.ascontiguousarray(
        rng.uniform(-1.0, 1.0, 3) + rng.normal(scale=0.3, size=(int(rng.integers(1, 200)), 3))
    )
    regions = rng.integers(0, 3, size=pts.shape[0])
    C = np.array([0.3, 0.8, 1.1])[regions]
    mh = np.array([0.0, 0.1, 0.25])[regions]
    T = float(rng.uniform(0.05, 1.0))
    L, w_a, dw, Maa, _Mad, Ms, Mdd, bad = kernel.segment_arrays(r_a, r_b, J_a, J_b, B_inv, qd, 1e-6)
    assert bad < 0
    cells = point_cells(pts)
    values, index = np.unique(mh, return_inverse=True)
    finite, minima, _ = kernel.cell_regions(
        C, mh, index.astype(np.int64), values.size, cells.order, cells.starts
    )
    assert finite
    G = cells.radii.size
    Dlow, Dup, A = np.empty((S, G)), np.empty((S, G)), np.empty((S, G))
    _cell_bounds(np.ascontiguousarray(r_a), L, w_a, dw, cells.centres, cells.radii, Dlow, Dup, A)
    low_c = floors.combined_cell_low(Dlow, floors.segment_mass_floors(Maa, Ms, Mdd), minima, T)
    s = np.linspace(0.0, 1.0, 257)
    for k in range(S):
        for g in range(G):
            if not (A[k, g] > 0 and low_c[k, g] > 0):
                continue
            bound = T * A[k, g] / low_c[k, g]
            for p in cells.order[cells.starts[g] : cells.starts[g + 1]]:
                u = pair_ratio(s, r_a[k], r_b[k], J_a[k], J_b[k], B_inv, qd, pts[p], C[p], mh[p], T)
                assert np.nanmax(u) <= bound


def test_cell_regions_equal_numpy(kernel):
    rng = np.random.default_rng(7)
    pts = rng.normal(scale=0.4, size=(3000, 3))
    C = rng.choice([0.0, 0.4, 0.9, 1.3], size=3000)
    mh = rng.choice([0.0, 0.05, 0.2], size=3000)
    cells = point_cells(pts)
    values, index = np.unique(mh, return_inverse=True)
    index = index.astype(np.int64)
    finite, minima, group_c_min = kernel.cell_regions(C, mh, index, values.size, cells.order, cells.starts)
    assert finite
    for g in range(cells.radii.size):
        members = cells.order[cells.starts[g] : cells.starts[g + 1]]
        assert minima[g, 0] == C[members].min() and minima[g, 1] == mh[members].min()
    assert np.array_equal(group_c_min, [C[index == m].min() for m in range(values.size)])
    for bad in (np.nan, np.inf, -np.inf):
        for field in ("C", "mh"):
            C2, mh2 = C.copy(), mh.copy()
            (C2 if field == "C" else mh2)[1234] = bad
            assert not kernel.cell_regions(C2, mh2, index, values.size, cells.order, cells.starts)[0]
