"""PeakSink keeps exactly one scene per violation interval: the interval's peak, as the audit
groups intervals (audit.violation_intervals on the finished table)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from hypothesis import given, settings
from hypothesis import strategies as st

from ssmcheck.audit.intervals import violation_intervals
from ssmcheck.audit.result import CYCLE_COLUMNS
from ssmcheck.criterion.types import RobotState
from ssmcheck.logs.types import Cycle
from ssmcheck.report import peaks as P
from ssmcheck.report.cards import match_peaks

T0 = 1_700_000_000_000_000_000


def _feed(statuses, utils, measured, n_points=5):
    sink = P.PeakSink(("a->b", "b->c"), ("j1", "j2"))
    rows = []
    rng = np.random.default_rng(0)
    for i, (status, u, um) in enumerate(zip(statuses, utils, measured)):
        stamp = T0 + i * 50_000_000
        cyc = Cycle(
            i,
            stamp,
            np.array([0.1 * i, 0.2]),
            np.array([1.0, -1.0]),
            np.array([0.9, -0.9]),
            rng.random((n_points, 3)),
            np.zeros(n_points, dtype=int),
        )
        state = RobotState(
            np.zeros((2, 3)), np.ones((2, 3)) * i, np.zeros((2, 3, 2)), np.zeros((2, 3, 2)), np.eye(2)
        )
        row = {c: math.nan for c in CYCLE_COLUMNS}
        row.update(
            log="x",
            cycle=i,
            stamp_ns=stamp,
            t=i * 0.05,
            status=status,
            utilisation=u,
            utilisation_measured=um,
            segment="a->b",
            body_region="hand",
            reason="",
            checked_velocity="command",
            binding_velocity="command",
            binding_point=0,
            binding_link_xyz=np.zeros(3),
            binding_point_xyz=np.ones(3),
        )
        sink.add(cyc, dict(row), state)
        rows.append(row)
    df = pd.DataFrame(rows)
    return sink, df


@settings(max_examples=80, deadline=None)
@given(
    st.lists(
        st.tuples(st.booleans(), st.floats(0.0, 5.0), st.one_of(st.just(math.nan), st.floats(0.0, 5.0))),
        min_size=1,
        max_size=40,
    )
)
def test_one_peak_per_interval_at_the_intervals_peak(cycles):
    statuses = ["violation" if v else "ok" for v, _, _ in cycles]
    utils = [u for _, u, _ in cycles]
    meas = [m for _, _, m in cycles]
    sink, df = _feed(statuses, utils, meas)

    class Result:  # what PeakSink.close and match_peaks need
        peaks: list = []
        violations = violation_intervals(df)

    res = Result()
    sink.close(res)
    assert len(res.peaks) == len(res.violations)
    for v, snap in zip(res.violations, match_peaks(res)):
        assert snap is not None and v.start_ns <= snap.stamp_ns <= v.end_ns
        assert snap.utilisation == v.peak_utilisation
        assert snap.stamp_ns == T0 + round(v.peak_t / 0.05) * 50_000_000


def test_cloud_is_bounded_and_keeps_the_binding_point():
    sink = P.PeakSink(("a->b",), ("j1",))
    n = P.MAX_POINTS * 3
    pts = np.arange(n * 3, dtype=float).reshape(n, 3)
    cyc = Cycle(0, T0, np.zeros(1), np.zeros(1), None, pts, np.zeros(n, dtype=int))
    row = {
        "status": "violation",
        "utilisation": 2.0,
        "utilisation_measured": math.nan,
        "binding_point": 12345,
        "checked_velocity": "command",
    }
    sink.add(cyc, row, None)
    sink.add(cyc, {"status": "ok"}, None)
    (snap,) = sink.peaks
    assert len(snap.points) <= P.MAX_POINTS
    assert any(np.array_equal(p, pts[12345]) for p in snap.points)
    assert snap.r_a.shape == (0, 3)  # no robot state: no segments drawn, not invented


def test_intervals_beyond_the_cap_get_no_snapshot():
    statuses = ["violation", "ok"] * (P.MAX_INTERVALS + 3)
    sink, _ = _feed(statuses, [2.0] * len(statuses), [math.nan] * len(statuses), n_points=1)
    sink._end_run()
    assert len(sink.peaks) == P.MAX_INTERVALS
