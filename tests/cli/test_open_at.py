"""`ssmcheck open --at`: a stamp in ns or UTC ISO 8601, read back to the exact nanosecond."""

from __future__ import annotations

import datetime as dt

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ssmcheck.cli.open import parse_at
from ssmcheck.errors import UsageError
from ssmcheck.report.timefmt import utc

STAMPS = st.integers(min_value=0, max_value=4_102_444_800 * 10**9)  # 1970 .. 2100 [ns]


@given(STAMPS)
def test_the_printed_utc_time_reads_back_to_the_same_stamp(ns):
    assert parse_at(utc(ns, 9)) == ns  # what `open` prints
    assert parse_at(str(ns)) == ns  # what an evidence card prints
    assert parse_at(utc(ns, 9).replace("Z", "+00:00")) == ns


@given(STAMPS)
def test_fewer_decimals_are_the_truncated_time(ns):
    whole = dt.datetime.fromtimestamp(ns // 10**9, dt.UTC).strftime("%Y-%m-%dT%H:%M:%S")
    assert parse_at(utc(ns, 3)) == ns // 10**6 * 10**6
    assert parse_at(whole + "Z") == parse_at(whole) == ns // 10**9 * 10**9


@pytest.mark.parametrize(
    "text",
    [
        "",
        "soon",
        "NaT",
        "-5",
        "1.5e18",
        "2024-13-01",
        "2024-05-31T16:08:38+02:00",
        "2024-05-31T16:08:38.1234567891Z",
    ],
)
def test_anything_else_is_a_usage_error_naming_the_option(text):
    with pytest.raises(UsageError, match="--at"):
        parse_at(text)
