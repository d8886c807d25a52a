"""now_utc: the current time, or SOURCE_DATE_EPOCH when set (reproducible reports)."""

from __future__ import annotations

import datetime as dt

from ssmcheck.report.timefmt import now_utc


def test_source_date_epoch_fixes_the_generation_time(monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1765929600")
    assert now_utc() == "2025-12-17T00:00:00Z"
    monkeypatch.delenv("SOURCE_DATE_EPOCH")
    got = dt.datetime.fromisoformat(now_utc().replace("Z", "+00:00"))
    assert abs((dt.datetime.now(dt.UTC) - got).total_seconds()) < 5
