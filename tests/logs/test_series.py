"""Sample buffers: the fast finiteness test, prunable, JointStates.max_stamp (against numpy
and the code they replaced)."""

from __future__ import annotations

import copy
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from ssmcheck.logs.series import KEEP_NS, JointStates, Sample, Series, all_finite

SPECIAL = st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 1.7e308, 5e-324, -0.0])


@settings(max_examples=500, deadline=None)
@given(
    st.one_of(
        hnp.arrays(np.float64, st.integers(0, 9), elements=st.one_of(st.floats(), SPECIAL)),
        hnp.arrays(np.float32, st.integers(0, 9)),
        hnp.arrays(np.int64, st.integers(0, 9)),
        hnp.arrays(np.float64, st.tuples(st.integers(0, 3), st.integers(0, 3))),
    )
)
def test_all_finite_is_numpys(values):
    """Including sums that overflow (1e308 + 1e308: every term finite) and 2-D arrays."""
    assert all_finite(values) == bool(np.all(np.isfinite(values)))


def test_all_finite_sees_what_a_sum_alone_would_miss():
    assert all_finite(np.array([1e308, 1e308, -1.0]))  # the float sum overflows: numpy decides
    assert not all_finite(np.array([math.inf, -math.inf]))  # the sum is NaN
    assert not all_finite(np.array([0.0, math.nan]))


@settings(max_examples=500, deadline=None)
@given(
    st.lists(st.integers(-4, 4), max_size=6),
    st.lists(st.sampled_from([-KEEP_NS - 1, -KEEP_NS, -KEEP_NS + 1, -2, 0, 2]), max_size=3),
    st.integers(-5, 5),
)
def test_prunable_is_whether_prune_changes_anything(offsets, suspect_ends, cutoff):
    s = Series()
    s.stamps = sorted(offsets)
    s.samples = [Sample(t, np.zeros(1)) for t in s.stamps]
    s.suspect = [(e - 1, e, "why") for e in suspect_ends]
    before = copy.deepcopy((s.stamps, s.suspect))
    expected = s.prunable(cutoff)
    s.prune(cutoff)
    assert expected == ((s.stamps, s.suspect) != before)


@given(st.lists(st.tuples(st.sampled_from([(0, 1), (0,), (1,)]), st.integers(0, 100)), max_size=8))
def test_max_stamp_is_the_least_newest_stamp_of_the_groups(samples):
    states = JointStates(20_000_000, np.zeros(2, dtype=bool), ["a", "b"], "/js")
    for joints, t in samples:
        states.add(Sample(t, np.zeros(2), None, joints))
    stamps = [g.max_stamp for g in states.groups.values()]
    assert states.max_stamp == (None if not stamps or None in stamps else min(stamps))
