"""Coverage: verified + unverifiable = audited, against a hand-computed timeline."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ssmcheck.audit.result import CYCLE_COLUMNS, RecordingResult, UnverifiableInterval
from ssmcheck.logs.types import RecordingInfo
from ssmcheck.report.coverage import coverage

from .conftest import make_config

S = 1_000_000_000  # ns per second


def _result(tmp_path, stamps_s, status, reasons, gaps=(), first_s=0.0):
    n = len(stamps_s)
    df = pd.DataFrame({c: [math.nan] * n for c in CYCLE_COLUMNS})
    df["stamp_ns"] = [int(round(s * S)) for s in stamps_s]
    df["status"] = status
    df["reason"] = reasons
    df["event"] = "cloud"  # every cycle a cloud's own unless a test says otherwise
    unv = [UnverifiableInterval(a - first_s, b - first_s, int(a * S), int(b * S), 0, r) for a, b, r in gaps]
    info = RecordingInfo(name="x", first_ns=int(first_s * S), last_ns=int(stamps_s[-1] * S) if n else None)
    return RecordingResult("x", info, make_config(tmp_path), "0" * 64, {}, df, [], unv)


@pytest.mark.req("SSM-REQ-038")
def test_hand_computed_case(tmp_path):
    # recording starts at 10 s, first cloud at 12 s; cycles every 1 s to 20 s.
    # cycle at 14 s unverifiable (stale state) -> [14, 15); a camera dropout 16.5-18 s;
    # the last cycle (20 s) is unverifiable but ends the span (no width).
    stamps = [12, 13, 14, 15, 16, 17, 18, 19, 20]
    status = ["ok", "violation", "unverifiable", "ok", "ok", "ok", "ok", "ok", "unverifiable"]
    reasons = ["", "", "stale", "", "", "", "", "", "stale"]
    gaps = [(16.5, 18.0, "camera dropout"), (10.0, 12.0, "no cloud yet")]
    cov = coverage(_result(tmp_path, stamps, status, reasons, gaps, first_s=10.0))
    assert cov.before_first_cloud_s == 2.0
    assert cov.audited_s == 8.0  # 12 -> 20
    assert cov.unverifiable_s == 2.5  # [14, 15) + [16.5, 18)
    assert cov.verified_s == 5.5
    assert cov.by_reason == {"camera dropout": 1.5, "stale": 1.0}
    kinds = [(s.start_ns / S, s.end_ns / S, s.kind) for s in cov.stretches]
    assert kinds == [
        (12, 14, "verified"),
        (14, 15, "unverifiable"),
        (15, 16.5, "verified"),
        (16.5, 18, "unverifiable"),
        (18, 20, "verified"),
    ]
    assert cov.as_json() == {
        "audited_s": 8.0,
        "verified_s": 5.5,
        "unverifiable_s": 2.5,
        "before_first_cloud_s": 2.0,
    }


def test_event_column_first_cloud(tmp_path):
    res = _result(tmp_path, [1, 2, 3, 4], ["unverifiable", "ok", "ok", "ok"], ["no cloud yet", "", "", ""])
    res.cycles["event"] = ["state", "cloud", "command", "cloud+state"]
    cov = coverage(res)
    assert cov.before_first_cloud_s == 2.0 and cov.audited_s == 2.0 and cov.unverifiable_s == 0.0


def test_no_cycle(tmp_path):
    res = _result(tmp_path, [], [], [])
    res.info.first_ns, res.info.last_ns = 0, 3 * S
    cov = coverage(res)
    assert (cov.audited_s, cov.verified_s, cov.unverifiable_s, cov.before_first_cloud_s) == (0, 0, 0, 3.0)


@pytest.mark.req("SSM-REQ-038")
@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.tuples(st.integers(1, 50), st.sampled_from(["ok", "violation", "unverifiable"])), min_size=1),
    st.lists(st.tuples(st.integers(0, 2000), st.integers(0, 300)), max_size=4),
)
def test_verified_plus_unverifiable_is_audited(tmp_path_factory, steps, gaps):
    tmp = tmp_path_factory.mktemp("cov")
    stamps = np.cumsum([s for s, _ in steps]) / 100.0
    status = [k for _, k in steps]
    res = _result(
        tmp,
        list(stamps),
        status,
        ["r" if k == "unverifiable" else "" for k in status],
        [(a / 100.0, (a + w) / 100.0, "gap") for a, w in gaps],
    )
    cov = coverage(res)
    assert cov.audited_s == (int(round(stamps[-1] * S)) - int(round(stamps[0] * S))) / S
    assert math.isclose(cov.verified_s + cov.unverifiable_s, cov.audited_s, abs_tol=1e-9)
    assert 0 <= cov.unverifiable_s <= cov.audited_s
    total = sum((s.end_ns - s.start_ns) for s in cov.stretches) / S
    assert math.isclose(total, cov.audited_s, abs_tol=1e-9)
    if all(k != "unverifiable" for k in status[:-1]) and not gaps:
        assert cov.unverifiable_s == 0.0
