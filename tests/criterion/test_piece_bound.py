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
    r_a, r_b, J_a, J_b, B_inv, qd, p, C, mh, T = pair(seed)
    L, w_a, dw, Maa, Ms, Mdd = arrays(k, r_a, r_b, J_a, J_b, B_inv, qd)
    e = p - r_a
    tab = kpfl._segment_table(L, Maa, Ms, Mdd)
    bound = kpieces.piece_bound(0, L, w_a, dw, tab, e[0], e[1], e[2], C, mh, T)
    work, chain = np.zeros(8), np.zeros((8, 8))
    b1, b2, roots = np.zeros(24), np.zeros(24), np.zeros(48)
    exact, _, _ = kpair._pair_max(
        0, L, w_a, dw, Maa, Ms, Mdd, e[0], e[1], e[2], C, mh, T, work, chain, b1, b2, roots
    )
    sampled = pair_ratio(np.linspace(0.0, 1.0, 2001), r_a, r_b, J_a, J_b, B_inv, qd, p, C, mh, T)
    top = max(float(np.max(sampled)), float(exact))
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
