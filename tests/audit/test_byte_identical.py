"""Issue 12's before/after comparison: every output of the sample logs and `make demo` is
byte-identical (after normalising only volatile fields) to the digests recorded from the code
before the audit was restructured (tests/audit/golden_outputs.json, written by golden.py)."""

from __future__ import annotations

import json

from .golden import GOLDEN, compute_all, differences


def test_outputs_byte_identical_to_golden():
    expected = json.loads(GOLDEN.read_text(encoding="utf-8"))
    actual = compute_all()
    diff = differences(expected, actual)
    assert not diff, "outputs changed:\n" + "\n".join(diff)


def test_differences_reports_a_changed_output():
    # the comparison itself can fail: one changed digest and one missing output are both named
    expected = {"case": {"verdict.json": "a", "cycles.csv": "b"}}
    actual = {"case": {"verdict.json": "a2"}}
    assert differences(expected, actual) == [
        "case: cycles.csv: expected b, got None",
        "case: verdict.json: expected a, got a2",
    ]
