"""held_nearest (the tool metric's search along the cycles that hold one cloud) against
nearest_point and against the numpy search of 0.2.0, bit for bit, over walks of the tool: small
steps (the kept points answer), jumps (a new anchor), exact and near ties, a point at the tool,
several clouds in turn, and the numpy kernel."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ssmcheck.criterion import _kernel
from ssmcheck.criterion import tool_nearest as tn
from ssmcheck.criterion.nearest import nearest_point

from .test_cloud_cache import numpy_nearest

pytestmark = pytest.mark.skipif(_kernel.numba_kernel() is None, reason="numba kernel unavailable")


def cloud(rng: np.random.Generator, P: int, ties: int) -> np.ndarray:
    """P points of a body-sized cloud, with `ties` duplicated rows and rows one ulp apart."""
    pts = rng.normal(size=(P, 3)) * rng.uniform(0.05, 0.5) + rng.normal(size=3)
    if ties:
        dup = pts[rng.integers(0, P, ties)]
        near = dup + np.spacing(dup) * rng.integers(-2, 3, size=dup.shape)
        pts = np.concatenate([pts, dup, near])
    return np.ascontiguousarray(pts)


def walk(rng: np.random.Generator, start: np.ndarray, steps: int, step: float) -> list[np.ndarray]:
    """Tool positions: small steps of about `step` [m], now and then a jump."""
    out, x = [], start.copy()
    for _ in range(steps):
        x = x + rng.normal(size=3) * step
        if rng.random() < 0.1:
            x = x + rng.normal(size=3) * 0.3
        out.append(x.copy())
    return out


def check(pts: np.ndarray, x: np.ndarray) -> None:
    got = tn.held_nearest(pts, x)
    assert got == nearest_point(pts, x) == numpy_nearest(pts, x)
    assert math.copysign(1.0, got[1]) == 1.0


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    seed=st.integers(0, 2**32 - 1),
    P=st.integers(1, 400),
    ties=st.integers(0, 20),
    step=st.sampled_from([1e-4, 2e-3, 1e-2, 0.05]),
)
def test_a_walk_of_the_tool_equals_nearest_point(seed: int, P: int, ties: int, step: float) -> None:
    rng = np.random.default_rng(seed)
    pts = cloud(rng, P, ties)
    for x in walk(rng, pts[0] + rng.normal(size=3) * 0.3, 40, step):
        check(pts, x)


def test_the_kept_points_answer_most_cycles() -> None:
    # a slow tool near a cloud: the anchor is reused (the point of the module), and right
    rng = np.random.default_rng(1)
    pts = cloud(rng, 3000, 30)
    anchors = 0
    for x in walk(rng, pts[0] + 0.2, 200, 1e-3):
        before = getattr(tn._slot, "anchor", None)
        check(pts, x)
        anchors += tn._slot.anchor is not before
    assert 0 < anchors < 60


def test_the_tool_on_a_point_and_on_a_tie() -> None:
    rng = np.random.default_rng(2)
    pts = cloud(rng, 200, 10)
    for x in (pts[5].copy(), pts[-1].copy(), (pts[3] + pts[4]) / 2, pts[0] + 1e-9):
        check(pts, x)
        check(pts, x + 1e-12)


def test_clouds_in_turn_and_equal_copies() -> None:
    # the anchor belongs to one cloud object: another cloud (even with equal values) anchors anew
    rng = np.random.default_rng(3)
    a, b = cloud(rng, 300, 5), cloud(rng, 300, 5)
    x = a[0] + 0.1
    for pts in (a, b, a, a.copy(), b):
        check(pts, x)
        x = x + 1e-3


def test_unusual_inputs_take_nearest_point() -> None:
    rng = np.random.default_rng(4)
    pts = cloud(rng, 50, 0)
    x = pts[0] + 0.1
    for p, q in (
        (np.asfortranarray(pts), x),  # not C-contiguous
        (pts.astype(np.float32), x),
        (pts, x.astype(np.float32)),
        (pts, np.array([math.nan, 0.0, 0.0])),
        (pts, np.array([x])),  # (1, 3)
    ):
        try:
            expected = nearest_point(p, q)
        except Exception as exc:  # the same exception either way
            with pytest.raises(type(exc)):
                tn.held_nearest(p, q)
        else:
            assert repr(tn.held_nearest(p, q)) == repr(expected)  # NaN distances included
    with pytest.raises(ValueError):
        tn.held_nearest(np.zeros((0, 3)), x)


def test_far_clouds_and_the_numpy_kernel() -> None:
    rng = np.random.default_rng(5)
    far = cloud(rng, 100, 0) * 1e153  # squares near the largest double: nearest_point decides
    x = far[0] * 1.0001
    check(far, x)
    check(far, x * (1 + 1e-12))
    pts = cloud(rng, 100, 0)
    _kernel.set_kernel("numpy")
    try:
        assert tn.held_nearest(pts, pts[1] + 0.01) == nearest_point(pts, pts[1] + 0.01)
    finally:
        _kernel.set_kernel("auto")


def test_the_reach_bound_is_needed() -> None:
    # with the bound dropped (any step reuses the anchor) a walk away from the cloud's near
    # side soon answers from the wrong points: the test above would see it
    rng = np.random.default_rng(6)
    pts = cloud(rng, 2000, 0)
    real = tn._within_reach
    tn._within_reach = lambda anchor, x, y, z: True  # type: ignore[assignment]
    try:
        wrong = 0
        tn._slot.anchor = None
        for x in walk(rng, pts[0] + 0.05, 60, 0.05):
            wrong += tn.held_nearest(pts, x) != nearest_point(pts, x)
    finally:
        tn._within_reach = real  # type: ignore[assignment]
        tn._slot.anchor = None
    assert wrong > 0
