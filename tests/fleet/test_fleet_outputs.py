"""The fleet's pure pieces: worst-first order, the trend points, the index's escaping."""

from __future__ import annotations

import datetime as _dt

import pytest
from matplotlib import dates as mdates

from ssmcheck.fleet.index import render_index
from ssmcheck.fleet.outputs import worst_first
from ssmcheck.fleet.trend import _points, trend_png


def _rec(rid: str, status: int, u, t0=None, cell="c") -> dict:
    counts = {"cycles": 1, "ok": 1, "violations": 0, "unverifiable": 0, "no_human": 0}
    return {"id": rid, "exit_status": status, "worst_utilisation": u, "first_stamp_ns": t0, "cell": cell,
            "verdict": "X", "counts": counts, "error": None}  # fmt: skip


@pytest.mark.req("SSM-REQ-140")
def test_worst_first_is_status_precedence_then_utilisation() -> None:
    recs = [_rec("a", 0, 0.9), _rec("b", 3, 0.2), _rec("c", 1, 1.5), _rec("d", 1, "inf"), _rec("e", 2, None),
            _rec("f", 4, None), _rec("g", 0, 0.95)]  # fmt: skip
    assert [r["id"] for r in worst_first(recs)] == ["f", "e", "d", "c", "b", "g", "a"]


def test_trend_points_are_in_time_order_with_inf_kept() -> None:
    day = 86_400 * 10**9
    t0 = 1_717_171_717 * 10**9
    recs = [_rec("late", 1, "inf", t0 + 2 * day), _rec("early", 0, 0.5, t0), _rec("none", 2, None, None)]
    points = _points(recs)
    expected_first = mdates.date2num(_dt.datetime.fromtimestamp(1_717_171_717, _dt.UTC))
    assert [p[1] for p in points] == [0.5, float("inf")] and [p[2] for p in points] == [0, 1]
    assert abs(points[0][0] - expected_first) < 1e-9 and abs(points[1][0] - points[0][0] - 2.0) < 1e-9
    assert trend_png("c", recs)[:4] == b"\x89PNG"
    assert trend_png("c", [_rec("none", 2, None, None)]) is None


def test_the_index_escapes_names_and_has_no_network() -> None:
    hostile = '<script>alert(1)</script>"'
    rec = {**_rec("a", 1, 1.2, 1, cell=hostile), "worst_segment": hostile, "report_path": "x/index.html",
           "verdict_path": "x/verdict.json", "error": hostile}  # fmt: skip
    doc = {"recordings": [rec], "exit_status": 1, "verdict": "VIOLATIONS FOUND", "cells": [hostile],
           "trends": {hostile: "trends/c.png"},
           "totals": {"recordings": 1, "cycles": 1, "violations": 0, "unverifiable": 0}}  # fmt: skip
    html = render_index(doc)
    assert "<script>alert(1)" not in html and "&lt;script&gt;alert(1)&lt;/script&gt;&quot;" in html
    assert "http://" not in html and "https://" not in html and 'src="trends/c.png"' in html
