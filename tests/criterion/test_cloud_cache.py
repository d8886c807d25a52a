"""What is computed once per cloud (HumanPoints' cached properties) and the compiled nearest
point search equal their per-cycle numpy definitions, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ssmcheck.criterion import HumanPoints, _kernel
from ssmcheck.criterion.nearest import nearest_point
from ssmcheck.criterion.types import MAX_DISTINCT_MH, mh_groups_sorted

FINITE = st.floats(-50.0, 50.0, allow_nan=False, allow_infinity=False)


def numpy_nearest(points: np.ndarray, x: np.ndarray) -> tuple[int, float]:
    """The tool metric's search as 0.2.0 wrote it (audit.evaluate.tool_metric)."""
    diff = np.asarray(points, dtype=float) - x
    dist = np.sqrt(np.einsum("ij,ij->i", diff, diff))
    i = int(np.argmin(dist))
    return i, float(dist[i])


def humans(mh: np.ndarray) -> HumanPoints:
    n = mh.size
    return HumanPoints(np.zeros((n, 3)), np.ones(n), mh, np.zeros(n, dtype=int))


@settings(max_examples=150, deadline=None)
@given(
    pts=arrays(np.float64, st.tuples(st.integers(1, 60), st.just(3)), elements=FINITE),
    x=arrays(np.float64, (3,), elements=FINITE),
    dup=st.integers(0, 5),
)
def test_nearest_point_is_numpys_search(pts: np.ndarray, x: np.ndarray, dup: int) -> None:
    # duplicated rows and rows at a grid make exact and near ties: the first index must win
    pts = np.concatenate([pts, pts[:dup], np.round(pts[:dup] * 4) / 4])
    for name in ("numba", "numpy"):
        _kernel.set_kernel(name)
        try:
            i, d = nearest_point(pts, x)
        finally:
            _kernel.set_kernel("auto")
        j, e = numpy_nearest(pts, x)
        assert (i, d) == (j, e)
        assert math.copysign(1.0, d) == math.copysign(1.0, e)


def test_nearest_point_near_tie_goes_to_numpy() -> None:
    # two points whose distances differ in the last bits only: the compiled sum alone could
    # rank them differently from einsum; the answer must be numpy's
    rng = np.random.default_rng(7)
    x = rng.normal(size=3)
    for _ in range(200):
        base = rng.normal(size=3)
        pts = np.stack([base, base + np.spacing(base) * rng.integers(-3, 4, size=3)])
        assert nearest_point(pts, x) == numpy_nearest(pts, x)


def test_nearest_point_needs_points() -> None:
    with pytest.raises(ValueError):
        nearest_point(np.zeros((0, 3)), np.zeros(3))


@settings(max_examples=100, deadline=None)
@given(values=st.lists(st.sampled_from([0.0, -0.0, 0.1, 0.25, 1 / 3, 2.5]), min_size=1, max_size=40))
def test_mh_groups_are_the_kernels_own(values: list[float]) -> None:
    kernel = _kernel.numba_kernel()
    if kernel is None:
        pytest.skip(f"numba kernel unavailable: {_kernel.unavailable_reason()}")
    from ssmcheck.criterion._kernel_numba import _distinct

    mh = np.array(values)
    index = np.empty(mh.size, dtype=np.int64)
    expected, ok = _distinct(mh, index)
    assert ok
    # the cached groups (compiled) and their definition by a sort (mh_groups_sorted) are both
    # the kernel's own
    for got_values, got_index in (humans(mh).mh_groups, mh_groups_sorted(mh)):
        assert got_values.tolist() == expected.tolist()
        assert [math.copysign(1, v) for v in got_values] == [math.copysign(1, v) for v in expected]
        assert got_index.tolist() == index.tolist()


def test_mh_groups_beyond_the_kernels_limit_are_sorted() -> None:
    mh = np.linspace(1.0, 0.0, MAX_DISTINCT_MH + 5)[::-1].copy()
    np.random.default_rng(1).shuffle(mh)
    for values, index in (humans(mh).mh_groups, mh_groups_sorted(mh)):
        assert values.tolist() == sorted(mh.tolist())
        assert np.array_equal(values[index], mh)


def test_cached_checks_per_cloud() -> None:
    pts = np.array([[0.0, 1.0, -2.5], [3.0, -0.5, 0.0]])
    h = HumanPoints(pts, np.ones(2), np.zeros(2), np.zeros(2, dtype=int))
    assert h.nonfinite_field is None
    assert h.largest_coordinate == 3.0
    assert (
        HumanPoints(np.zeros((0, 3)), np.ones(0), np.zeros(0), np.zeros(0, dtype=int)).largest_coordinate
        == -math.inf
    )
    bad = pts.copy()
    bad[1, 2] = math.nan
    assert HumanPoints(bad, np.ones(2), np.zeros(2), np.zeros(2, dtype=int)).nonfinite_field == "points"
    assert (
        HumanPoints(pts, np.array([1.0, math.inf]), np.zeros(2), np.zeros(2, dtype=int)).nonfinite_field
        == "C"
    )
    assert (
        HumanPoints(pts, np.ones(2), np.array([math.nan, 0]), np.zeros(2, dtype=int)).nonfinite_field
        == "mh_inv"
    )


SPECIAL = st.sampled_from([math.nan, math.inf, -math.inf, -0.0, 0.0, 1e300, -1e300])
ANY_FLOAT = st.one_of(FINITE, FINITE, FINITE, SPECIAL)


@settings(max_examples=300, deadline=None)
@given(
    pts=arrays(np.float64, st.tuples(st.integers(0, 40), st.just(3)), elements=ANY_FLOAT),
    C=st.lists(ANY_FLOAT, min_size=0, max_size=40),
    mh=st.lists(ANY_FLOAT, min_size=0, max_size=40),
)
def test_once_per_cloud_pass_is_the_numpy_definition(pts: np.ndarray, C: list, mh: list) -> None:
    """The compiled pass (_kernel_grid.cloud_cells) gives what np.isfinite, np.max(np.abs) and
    point_cells give: the first non-finite field in the order points, C, mh_inv; the largest
    |coordinate| with NaN propagated, inf with an inf, -inf without points; the same cells."""
    if _kernel.numba_kernel() is None:
        pytest.skip("numba kernel unavailable")
    from ssmcheck.criterion.cells import point_cells

    c, m = np.asarray(C, dtype=float), np.asarray(mh, dtype=float)
    h = HumanPoints(pts, c, m, np.zeros(len(pts), dtype=int))
    fields = [n for n, a in (("points", pts), ("C", c), ("mh_inv", m)) if not np.isfinite(a).all()]
    assert h.nonfinite_field == (fields[0] if fields else None)
    want = float(np.max(np.abs(pts))) if pts.size else -math.inf
    got = h.largest_coordinate
    assert (math.isnan(got) and math.isnan(want)) or (
        got == want and math.copysign(1, got) == math.copysign(1, want)
    )
    ref = point_cells(pts)
    if ref is None:
        assert h.cells is None
    else:
        assert h.cells is not None
        for a, b in zip(h.cells, ref):
            np.testing.assert_array_equal(a, b)
