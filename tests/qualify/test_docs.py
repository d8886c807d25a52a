"""The safety manual and KNOWN_PROBLEMS.md match the requirements and the code's version."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import ssmcheck
from ssmcheck.qualify.requirements import load_requirements

ROOT = Path(__file__).resolve().parents[2]
MANUAL = (ROOT / "docs" / "safety-manual.md").read_text(encoding="utf-8")
KNOWN = (ROOT / "KNOWN_PROBLEMS.md").read_text(encoding="utf-8")
OPEN, FIXED_NEXT, FIXED = KNOWN.split("\n## Fixed")
assert FIXED_NEXT.startswith(" in 0.2.0") and FIXED.startswith(" before 0.1.0")


def kp_rows(section: str) -> list[list[str]]:
    """The cells of every KP-NNN row of a section."""
    return [
        [c.strip() for c in ln.strip("|").split("|")] for ln in section.splitlines() if ln.startswith("| KP-")
    ]


def cited(text: str) -> set[str]:
    """Requirement ids cited in a text: SSM-REQ-012, ranges SSM-REQ-016..021, lists SSM-REQ-022, -062."""
    ids: set[str] = set()
    for m in re.finditer(r"SSM-REQ-(\d{3})(?:\.\.(\d{3})|((?:, -\d{3})+))?", text):
        first = int(m.group(1))
        last = int(m.group(2)) if m.group(2) else first
        ids |= {f"SSM-REQ-{i:03d}" for i in range(first, last + 1)}
        ids |= {f"SSM-REQ-{int(x):03d}" for x in re.findall(r"-(\d{3})", m.group(3) or "")}
    return ids


def test_cited_ids_parse():
    assert cited("SSM-REQ-016..018, SSM-REQ-022, -062 and SSM-REQ-100") == {
        "SSM-REQ-016",
        "SSM-REQ-017",
        "SSM-REQ-018",
        "SSM-REQ-022",
        "SSM-REQ-062",
        "SSM-REQ-100",
    }


def test_every_cited_requirement_exists():
    known = load_requirements().ids()
    assert cited(MANUAL) | cited(KNOWN) <= known, sorted((cited(MANUAL) | cited(KNOWN)) - known)


def test_open_problems_are_exactly_the_planned_requirements():
    """Implementing a planned requirement (status -> implemented) must move its entry to Fixed."""
    planned = {r.id for r in load_requirements().requirements if not r.applicable}
    assert cited(OPEN) == planned, (sorted(planned - cited(OPEN)), sorted(cited(OPEN) - planned))


def test_fixed_problems_cite_only_implemented_requirements():
    implemented = {r.id for r in load_requirements().requirements if r.applicable}
    assert cited(FIXED_NEXT) and cited(FIXED_NEXT) <= implemented, sorted(cited(FIXED_NEXT) - implemented)


@pytest.mark.parametrize("section", ["open", "fixed in 0.2.0"])
def test_every_entry_states_its_effect_workaround_and_fix(section):
    rows = kp_rows(OPEN if section == "open" else FIXED_NEXT)
    assert len(rows) >= (2 if section == "open" else 3)  # open: the by-design entries
    for cells in rows:
        assert len(cells) == 5 and all(cells), cells
        assert any(w in cells[2] for w in ("permissive", "strict", "none", "either way")), cells
    if section == "fixed in 0.2.0":
        assert all(c[4].startswith("0.2.0") for c in rows)


def test_kp_ids_are_unique_and_none_was_dropped():
    """An entry moves between sections, it never disappears: KP-001..KP-N all present, once."""
    ids = [c[0] for c in kp_rows(OPEN) + kp_rows(FIXED_NEXT)]
    assert sorted(ids) == [f"KP-{i:03d}" for i in range(1, len(ids) + 1)]


def test_fixed_entries_cover_the_changelogs_verdict_affecting_list():
    changelog = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    bullets = 0
    for section in re.split(r"^### ", changelog, flags=re.M)[1:]:
        if section.startswith("Verdict-affecting"):
            bullets += len(re.findall(r"^- ", section, flags=re.M))
    fixed = FIXED + FIXED_NEXT  # the entries of every released version
    rows = [
        ln
        for ln in fixed.splitlines()
        if ln.startswith("| KP-")
        or (
            ln.startswith("| ")
            and "|---" not in ln
            and not ln.startswith("| problem")
            and not ln.startswith("| id")
        )
    ]
    assert len(rows) >= bullets > 0


def test_versions_and_commands_match_the_code():
    assert f"Version affected: {ssmcheck.__version__}" in KNOWN
    assert f"# Safety manual (ssmcheck {ssmcheck.__version__})" in MANUAL
    assert "ssmcheck qualify -o" in MANUAL
    for code in range(4):
        assert f"\n| {code} |" in MANUAL
