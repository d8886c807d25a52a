"""The piecewise cull bound (criterion._kernel_pieces) is an upper bound of a pair's combined
ratio: above the exact maximum the kernel computes and above a dense sampling of s from the
definitions (reference.pair_ratio), over random rigid segments, points, C and m_H^-1; and it
is below the whole-segment line bound on a real share of pairs (on the control-rate log it
cuts the exact maximisations per pass from about 56 to 14: docs/performance.md)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ssmcheck.criterion import _kernel

from .reference import pair_ratio, random_inverse_inertia, random_rigid_segment

SEEDS = st.integers(0, 2**32 - 1)


@pytest.fixture(scope="module")
def kernel():
    k = _kernel.numba_kernel()
    if k is None:
        pytest.skip(f"numba kernel unavailable: {_kernel.unavailable_reason()}")
    from ssmcheck.criterion import _kernel_pair, _kernel_pfl, _kernel_pieces

    return k, _kernel_pair, _kernel_pfl, _kernel_pieces


def pair(seed: int):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 7))
    r_a, r_b, J_a, J_b = random_rigid_segment(rng, n)
    B_inv = random_inverse_inertia(rng, n)
    qd = rng.normal(scale=1.5, size=n)
    p = rng.uniform(-1.0, 1.0, 3) * rng.choice([0.2, 1.0, 3.0])
    C = float(rng.choice([0.0, rng.uniform(0.05, 3.0)]))
    mh = float(rng.choice([0.0, rng.uniform(0.01, 0.5)]))
    T = float(rng.uniform(0.05, 1.0))
    return r_a, r_b, J_a, J_b, B_inv, qd, p, C, mh, T


def arrays(k, r_a, r_b, J_a, J_b, B_inv, qd):
    L, w_a, dw, Maa, _Mad, Ms, Mdd, bad = k.segment_arrays(
        r_a[None], r_b[None], J_a[None], J_b[None], B_inv, qd, 1e-6
    )
    assert bad < 0
    return L, w_a, dw, Maa, Ms, Mdd


@settings(max_examples=300, deadline=None)
@given(seed=SEEDS)
def test_piece_bound_is_above_the_exact_and_the_sampled_maximum(kernel, seed):
    k, kpair, kpfl, kpieces = kernel
    (L, w_a, dw, tab, e, C, mh, T), top = exact_and_sampled(kernel, seed)
    bound = kpieces.piece_bound(0, L, w_a, dw, tab, e[0], e[1], e[2], C, mh, T)
    if top > 0:
        assert bound >= top
    else:
        assert bound >= 0.0


def test_piece_bound_culls_where_the_line_bound_does_not(kernel):
    # a bound that is always loose could not fail the test above: on a real share of pairs it
    # must be below the whole-segment line bound the kernel tried first (both are applied)
    k, kpair, kpfl, kpieces = kernel
    tighter, total = 0, 0
    for seed in range(300):
        r_a, r_b, J_a, J_b, B_inv, qd, p, C, mh, T = pair(seed)
        if C == 0.0:
            continue
        L, w_a, dw, Maa, Ms, Mdd = arrays(k, r_a, r_b, J_a, J_b, B_inv, qd)
        e = p - r_a
        tab = kpfl._segment_table(L, Maa, Ms, Mdd)
        c = kpfl._pfl_floor_t(tab, 0, L, e[0], e[1], e[2], C, mh)
        line = kpair._line_bound(0, L, w_a, dw, e[0], e[1], e[2], c, T)
        piece = kpieces.piece_bound(0, L, w_a, dw, tab, e[0], e[1], e[2], C, mh, T)
        if line > 0:
            total += 1
            tighter += piece < line
    assert total > 50
    assert tighter >= 0.2 * total


def exact_and_sampled(kernel, seed):
    """The pair's arrays and the larger of its exact maximum and 2,001 samples from the
    definitions."""
    k, kpair, kpfl, kpieces = kernel
    r_a, r_b, J_a, J_b, B_inv, qd, p, C, mh, T = pair(seed)
    L, w_a, dw, Maa, Ms, Mdd = arrays(k, r_a, r_b, J_a, J_b, B_inv, qd)
    e = p - r_a
    tab = kpfl._segment_table(L, Maa, Ms, Mdd)
    work, chain = np.zeros(8), np.zeros((8, 8))
    b1, b2, roots = np.zeros(24), np.zeros(24), np.zeros(48)
    exact, _, _ = kpair._pair_max(
        0, L, w_a, dw, Maa, Ms, Mdd, e[0], e[1], e[2], C, mh, T, work, chain, b1, b2, roots
    )
    sampled = pair_ratio(np.linspace(0.0, 1.0, 2001), r_a, r_b, J_a, J_b, B_inv, qd, p, C, mh, T)
    top = max(float(np.max(sampled)), float(exact))
    return (L, w_a, dw, tab, e, C, mh, T), top


@settings(max_examples=300, deadline=None)
@given(seed=SEEDS, fraction=st.sampled_from([0.5, 0.9, 0.97, 0.995, 1.0, 1.2]))
def test_refined_bound_below_the_threshold_is_above_the_maximum(kernel, seed, fraction):
    # the kernel skips a pair exactly when refined_bound(thr) < thr: then it must be an upper
    # bound of the pair's maximum (thresholds around the piece bound, where refinement works)
    k, kpair, kpfl, kpieces = kernel
    (L, w_a, dw, tab, e, C, mh, T), top = exact_and_sampled(kernel, seed)
    piece = kpieces.piece_bound(0, L, w_a, dw, tab, e[0], e[1], e[2], C, mh, T)
    if not np.isfinite(piece) or piece <= 0:
        return
    thr = fraction * piece
    refined = kpieces.refined_bound(0, L, w_a, dw, tab, e[0], e[1], e[2], C, mh, T, thr)
    if refined < thr:
        assert refined >= top
    else:
        assert top <= piece  # the pair goes to its exact maximum; the piece bound still holds


def test_refined_bound_culls_where_the_piece_bound_does_not(kernel):
    # thresholds between the maximum and the piece bound: refinement must cull a real share
    k, kpair, kpfl, kpieces = kernel
    culled, total = 0, 0
    for seed in range(300):
        (L, w_a, dw, tab, e, C, mh, T), top = exact_and_sampled(kernel, seed)
        piece = kpieces.piece_bound(0, L, w_a, dw, tab, e[0], e[1], e[2], C, mh, T)
        if not (np.isfinite(piece) and top > 0 and piece > 1.02 * top):
            continue
        thr = top + 0.5 * (piece - top)
        total += 1
        culled += kpieces.refined_bound(0, L, w_a, dw, tab, e[0], e[1], e[2], C, mh, T, thr) < thr
    assert total > 30
    assert culled >= 0.5 * total


@settings(max_examples=300, deadline=None)
@given(seed=SEEDS)
def test_ratio_lower_is_never_above_the_exact_maximum(kernel, seed):
    # the cull thresholds come from ratio_lower: above a pair's exact maximum it could cull
    # the binding pair
    k, kpair, kpfl, kpieces = kernel
    r_a, r_b, J_a, J_b, B_inv, qd, p, C, mh, T = pair(seed)
    L, w_a, dw, Maa, Ms, Mdd = arrays(k, r_a, r_b, J_a, J_b, B_inv, qd)
    e = p - r_a
    work, chain = np.zeros(8), np.zeros((8, 8))
    b1, b2, roots = np.zeros(24), np.zeros(24), np.zeros(48)
    for c, m in ((C, mh), (0.0, 0.0)):
        lower = kpair.ratio_lower(0, L, w_a, dw, Maa, Ms, Mdd, e[0], e[1], e[2], c, m, T)
        exact, _, _ = kpair._pair_max(
            0, L, w_a, dw, Maa, Ms, Mdd, e[0], e[1], e[2], c, m, T, work, chain, b1, b2, roots
        )
        assert lower <= exact


def test_ratio_lower_is_close_to_the_maximum_on_most_pairs(kernel):
    # a lower bound of -inf everywhere would pass the test above and never raise a threshold
    k, kpair, kpfl, kpieces = kernel
    close, total = 0, 0
    for seed in range(200):
        (L, w_a, dw, tab, e, C, mh, T), top = exact_and_sampled(kernel, seed)
        if not top > 0:
            continue
        r_a, r_b, J_a, J_b, B_inv, qd, p, C, mh, T = pair(seed)
        _, _, _, Maa, Ms, Mdd = arrays(k, r_a, r_b, J_a, J_b, B_inv, qd)
        total += 1
        close += kpair.ratio_lower(0, L, w_a, dw, Maa, Ms, Mdd, e[0], e[1], e[2], C, mh, T) >= 0.5 * top
    assert total > 50
    assert close >= 0.7 * total
