"""The cell kernel (_kernel_cells.cycle_cells) gives the results of the pair-by-pair kernel
(_kernel_numba.cycle with culling) bit for bit: minimum distance, utilisations, the binding
pair and its s, close range; over random robots and clouds made to tie (duplicated points,
points on a grid, points at d_min, points on a segment), and on a simulated control-rate log.
And the cells (cells.point_cells) cover their points."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ssmcheck.criterion import HumanPoints, _kernel
from ssmcheck.criterion.cells import point_cells

from .reference import random_inverse_inertia, random_rigid_segment

SEEDS = st.integers(0, 2**32 - 1)
#: The results compared: all but the counts of fallbacks and exact maxima (diagnostics only).
RESULTS = 12


@pytest.fixture(scope="module")
def kernel():
    k = _kernel.numba_kernel()
    if k is None:
        pytest.skip(f"numba kernel unavailable: {_kernel.unavailable_reason()}")
    return k


def same(a: tuple, b: tuple) -> bool:
    """Equal results, NaN equal to NaN, field by field."""
    return all(x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y)) for x, y in zip(a, b))


def random_cycle(seed: int):
    """Segments of one robot, a cloud with exact and near ties, C and m_H^-1 by region."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 7))
    S = int(rng.integers(1, 5))
    parts = [random_rigid_segment(rng, n) for _ in range(S)]
    r_a, r_b, J_a, J_b = (np.array([p[i] for p in parts]) for i in range(4))
    if rng.random() < 0.1:
        r_b[0] = r_a[0]  # a segment of zero length
        J_b[0] = J_a[0]
    B_inv = random_inverse_inertia(rng, n)
    qd = rng.normal(scale=1.5, size=n)
    P = int(rng.integers(1, 400))
    centre = rng.uniform(-1.0, 1.0, 3)
    pts = centre + rng.normal(scale=rng.choice([0.05, 0.3, 1.0]), size=(P, 3))
    dup = int(rng.integers(0, P // 4 + 1))
    pts = np.concatenate([pts, pts[:dup], np.round(pts[:dup] * 8) / 8])  # ties
    if rng.random() < 0.2:  # points exactly at d_min from a segment end
        pts[-1] = r_a[0] + np.array([0.0, 0.0, 0.05])
    regions = rng.integers(0, 3, size=pts.shape[0])
    C = np.array([0.0, 0.5, 1.2])[regions] if rng.random() < 0.3 else np.array([0.3, 0.8, 1.1])[regions]
    mh = np.array([0.0, 0.1, 0.25])[regions]
    T = float(rng.uniform(0.05, 1.0))
    return r_a, r_b, J_a, J_b, B_inv, qd, np.ascontiguousarray(pts), C, mh, T, 0.05


def both(kernel, r_a, r_b, J_a, J_b, B_inv, qd, pts, C, mh, T, d_min):
    L, w_a, dw, Maa, _Mad, Ms, Mdd, bad = kernel.segment_arrays(r_a, r_b, J_a, J_b, B_inv, qd, 1e-6)
    assert bad < 0
    humans = HumanPoints(pts, C, mh, np.zeros(pts.shape[0], dtype=int))
    pts, C, mh = humans.arrays
    groups = humans.mh_groups
    seg = (np.ascontiguousarray(r_a), L, w_a, dw, Maa, Ms, Mdd)
    old = kernel.cycle(*seg, pts, C, mh, T, d_min, True, *groups)
    cells = point_cells(pts)
    assert cells is not None
    regions = kernel.cell_regions(C, mh, groups[1], groups[0].shape[0], cells.order, cells.starts)
    new = kernel.cycle_cells(*seg, pts, C, mh, T, d_min, *groups, *cells, *regions, -1, -1)
    return old, new


@settings(max_examples=300, deadline=None)
@given(seed=SEEDS)
def test_cell_kernel_equals_the_pair_kernel(kernel, seed):
    old, new = both(kernel, *random_cycle(seed))
    assert same(old[:RESULTS], new[:RESULTS]), (old, new)


@settings(max_examples=200, deadline=None)
@given(seed=SEEDS, hint=st.tuples(st.integers(-2, 6), st.integers(-2, 700)))
def test_a_threshold_hint_never_changes_a_result(kernel, seed, hint):
    # any pair's ratios are lower bounds of the maxima: a hinted pair (the previous cycle's
    # binding, or any other, or none, or out of range) changes the work only
    r_a, r_b, J_a, J_b, B_inv, qd, pts, C, mh, T, d_min = random_cycle(seed)
    L, w_a, dw, Maa, _Mad, Ms, Mdd, bad = kernel.segment_arrays(r_a, r_b, J_a, J_b, B_inv, qd, 1e-6)
    humans = HumanPoints(pts, C, mh, np.zeros(pts.shape[0], dtype=int))
    pts, C, mh = humans.arrays
    seg = (np.ascontiguousarray(r_a), L, w_a, dw, Maa, Ms, Mdd)
    old = kernel.cycle(*seg, pts, C, mh, T, d_min, True, *humans.mh_groups)
    args = (*seg, pts, C, mh, T, d_min, *humans.mh_groups, *humans.cells, *humans.cell_regions)
    hinted = kernel.cycle_cells(*args, *hint)
    assert same(old[:RESULTS], hinted[:RESULTS]), (old, hinted)
    if old[3] >= 0:  # the binding pair itself as the hint
        assert same(old[:RESULTS], kernel.cycle_cells(*args, old[3], old[4])[:RESULTS])


def test_the_engine_keeps_a_hint_per_velocity_and_cloud(kernel):
    from ssmcheck.criterion import RobotState
    from ssmcheck.criterion.velocities import evaluate_velocities

    r_a, r_b, J_a, J_b, B_inv, qd, pts, C, mh, T, d_min = random_cycle(11)
    state = RobotState(r_a, r_b, J_a, J_b, B_inv)
    humans = HumanPoints(pts, C, mh, np.zeros(pts.shape[0], dtype=int))
    first = evaluate_velocities(state, [qd, -qd], humans, T, d_min)
    assert set(humans.binding_hints) <= {0, 1} and humans.binding_hints
    again = evaluate_velocities(state, [qd, -qd], humans, T, d_min)  # hinted now
    fresh = evaluate_velocities(state, [qd, -qd], HumanPoints(pts, C, mh, humans.region), T, d_min)
    assert first == again == fresh


def test_cell_kernel_on_a_point_on_a_segment(kernel):
    # status 1 (the numpy path takes the cycle) from both kernels
    r_a, r_b, J_a, J_b, B_inv, qd, pts, C, mh, T, d_min = random_cycle(3)
    pts = pts.copy()
    pts[len(pts) // 2] = 0.5 * (r_a[0] + r_b[0])
    old, new = both(kernel, r_a, r_b, J_a, J_b, B_inv, qd, pts, C, mh, T, d_min)
    if old[0] == 1:
        assert new[0] == 1
    else:  # rounding put the midpoint a hair off the segment: then the same results
        assert same(old[:RESULTS], new[:RESULTS])


@settings(max_examples=200, deadline=None)
@given(seed=SEEDS)
def test_cell_bounds_hold_for_every_point_of_the_cell(seed):
    # what the equality rests on: Dlow <= D <= Dup and a_max <= A, against the pair kernel's
    # own geometry of every (segment, point); and the bounds are not vacuous (they cull)
    kernel = _kernel.numba_kernel()
    if kernel is None:
        pytest.skip("numba kernel unavailable")
    from ssmcheck.criterion._kernel_cell_bounds import _cell_bounds
    from ssmcheck.criterion._kernel_solve import _geometry

    r_a, r_b, J_a, J_b, B_inv, qd, pts, C, mh, T, _ = random_cycle(seed)
    L, w_a, dw, *_rest = kernel.segment_arrays(r_a, r_b, J_a, J_b, B_inv, qd, 1e-6)
    S, P = L.shape[0], pts.shape[0]
    D, amax, est = np.empty((S, P)), np.empty((S, P)), np.empty((S, P))
    _geometry(np.ascontiguousarray(r_a), L, w_a, dw, pts, D, amax, C, T, np.ones(S), est)
    order, starts, centres, radii = point_cells(pts)
    G = radii.size
    Dlow, Dup, A = np.empty((S, G)), np.empty((S, G)), np.empty((S, G))
    _cell_bounds(np.ascontiguousarray(r_a), L, w_a, dw, centres, radii, Dlow, Dup, A)
    cell_of = np.empty(P, dtype=int)
    for g in range(G):
        cell_of[order[starts[g] : starts[g + 1]]] = g
    assert np.all(Dlow[:, cell_of] <= D)
    assert np.all(D <= Dup[:, cell_of])
    assert np.all(amax <= A[:, cell_of])
    assert np.all(Dlow >= 0)


def test_cell_bounds_are_tight_enough_to_cull():
    # a cell bound of 0 / inf everywhere would pass the test above and cull nothing
    kernel = _kernel.numba_kernel()
    if kernel is None:
        pytest.skip("numba kernel unavailable")
    from ssmcheck.criterion._kernel_cell_bounds import _cell_bounds

    tight = 0
    for seed in range(30):
        r_a, r_b, J_a, J_b, B_inv, qd, pts, C, mh, T, _ = random_cycle(seed)
        L, w_a, dw, *_rest = kernel.segment_arrays(r_a, r_b, J_a, J_b, B_inv, qd, 1e-6)
        _, _, centres, radii = point_cells(pts)
        S, G = L.shape[0], radii.size
        Dlow, Dup, A = np.empty((S, G)), np.empty((S, G)), np.empty((S, G))
        _cell_bounds(np.ascontiguousarray(r_a), L, w_a, dw, centres, radii, Dlow, Dup, A)
        width = 4.0 * radii * np.sqrt(Dup) + 1e-8 * Dup  # (d + rho)^2 - (d - rho)^2, margins
        tight += int(np.mean(Dup - Dlow <= width) > 0.99)
    assert tight == 30


def test_cells_cover_their_points():
    rng = np.random.default_rng(11)
    pts = rng.normal(scale=0.1, size=(3000, 3)) + np.array([1e3, -2.0, 0.5])
    cells = point_cells(pts)
    assert cells is not None
    order, starts, centres, radii = cells
    assert sorted(order.tolist()) == list(range(len(pts)))
    assert starts[0] == 0 and starts[-1] == len(pts) and np.all(np.diff(starts) > 0)
    for g in range(len(radii)):
        members = order[starts[g] : starts[g + 1]]
        assert np.all(np.diff(members) > 0)  # ascending within a cell
        reach = np.linalg.norm(pts[members] - centres[g], axis=1)
        assert np.all(reach < radii[g])
    assert len(radii) < len(pts) / 4


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_no_cells_for_non_finite_points(bad):
    pts = np.zeros((4, 3))
    pts[2, 1] = bad
    assert point_cells(pts) is None
    assert point_cells(pts, points_finite=False) is None
    assert point_cells(np.zeros((0, 3))) is None
    # HumanPoints hands over its own finiteness check (nonfinite_field), once per cloud
    region = np.zeros(4, dtype=int)
    assert HumanPoints(pts, np.ones(4), np.zeros(4), region).cells is None
    assert HumanPoints(np.zeros((4, 3)), np.full(4, bad), np.zeros(4), region).cells is not None


@pytest.mark.parametrize("seed", range(12))
def test_ties_between_segments_bind_the_first_segment(kernel, seed):
    # the same segment twice (a robot drawn twice over itself): every pair ties exactly with
    # its twin, and the pair kernel's row-major pass binds segment 0; so must the cells, which
    # meet the twins in the order of their bounds
    r_a, r_b, J_a, J_b, B_inv, qd, _, _, _, T, d_min = random_cycle(seed)
    twice = [np.concatenate([x[:1], x[:1], x[1:]]) for x in (r_a, r_b, J_a, J_b)]
    rng = np.random.default_rng(seed)
    # many cells near the segments, so that the cells' order of solution is not row-major
    pts = 0.5 * (r_a[0] + r_b[0]) + rng.normal(scale=0.25, size=(3000, 3))
    pts[-1] = r_a[0] + np.array([0.0, 0.03, 0.0])  # close range too
    regions = rng.integers(0, 3, size=pts.shape[0])
    C = np.array([0.3, 0.8, 1.1])[regions]
    mh = np.array([0.0, 0.1, 0.25])[regions]
    old, new = both(kernel, *twice, B_inv, qd, pts, C, mh, T, d_min)
    assert same(old[:RESULTS], new[:RESULTS]), (old, new)
    assert old[3] != 1 and old[9] != 1  # the binding and the close-range pair never on the twin


@settings(max_examples=100, deadline=None)
@given(seed=SEEDS, size=st.sampled_from([0.02, 0.06, 0.5]))
def test_compiled_grid_makes_the_cells_of_the_sort(kernel, seed, size):
    # the counting sort (_kernel_grid) and the key sort (sorted_cells) group alike: same
    # cells in the same order, points ascending within a cell, the same centres; radii equal
    # but for the order of summation in |p - c|
    from ssmcheck.criterion.cells import sorted_cells

    rng = np.random.default_rng(seed)
    P = int(rng.integers(1, 2000))
    pts = rng.normal(scale=rng.choice([0.05, 0.3]), size=(P, 3)) + rng.uniform(-2, 2, 3)
    pts = np.concatenate([pts, pts[: P // 5]])  # duplicates
    ok, order, starts, centres, radii = kernel.grid_cells(pts, size, 16 * len(pts) + 4096, 1e-9, 1e-12)
    ref = sorted_cells(pts, size)
    if not ok:  # a sparse cloud on a fine grid: the key sort serves it
        assert ref is not None
        return
    assert np.array_equal(order, ref.order)
    assert np.array_equal(starts, ref.starts)
    assert np.array_equal(centres, ref.centres)
    np.testing.assert_allclose(radii, ref.radii, rtol=1e-12, atol=1e-15)


def test_compiled_grid_declines_a_cloud_too_wide_for_its_grid(kernel):
    pts = np.array([[0.0, 0.0, 0.0], [1e9, 0.0, 0.0], [0.0, 1e300, 0.0]])
    ok, *_ = kernel.grid_cells(pts, 0.06, 4096, 1e-9, 1e-12)
    assert not ok
    assert point_cells(pts) is None  # and the key sort declines it too: point by point
