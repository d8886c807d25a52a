"""Traceability: every implemented requirement (ssmcheck/qualify/requirements.toml) is shown by at
least one test (`@pytest.mark.req("SSM-REQ-NNN", ...)`), and no test names an unknown one.

Markers are collected by parsing the test files (ast), so the check needs no test to run.
docs/requirements.md must be exactly the text generated from requirements.toml.
"""

from __future__ import annotations

import ast
import dataclasses
from collections import defaultdict
from pathlib import Path

import pytest

from ssmcheck.qualify.requirements import (
    RequirementSet,
    cases_by_requirement,
    load_requirements,
    parse_requirements,
    render_markdown,
)

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent


def _req_ids(decorator: ast.expr) -> list[str] | None:
    """The ids of a `pytest.mark.req(...)` decorator, None for any other decorator."""
    if not isinstance(decorator, ast.Call):
        return None
    f = decorator.func
    is_req = (
        isinstance(f, ast.Attribute)
        and f.attr == "req"
        and isinstance(f.value, ast.Attribute)
        and f.value.attr == "mark"
        and isinstance(f.value.value, ast.Name)
        and f.value.value.id == "pytest"
    )
    if not is_req:
        return None
    ids = []
    for arg in decorator.args:
        if not (isinstance(arg, ast.Constant) and isinstance(arg.value, str)):
            raise ValueError(f"line {decorator.lineno}: pytest.mark.req takes string literals only")
        ids.append(arg.value)
    return ids


def collect_markers(source: str, name: str) -> dict[str, list[str]]:
    """'file::test' -> requirement ids, for every test function (or class) of one file."""
    out: dict[str, list[str]] = {}
    module_ids: list[str] = []
    tree = ast.parse(source)
    for node in tree.body:  # pytestmark = pytest.mark.req(...) marks every test of the module
        if isinstance(node, ast.Assign) and any(getattr(t, "id", "") == "pytestmark" for t in node.targets):
            module_ids += _req_ids(node.value) or []
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            ids = [i for d in node.decorator_list for i in (_req_ids(d) or [])]
            if ids or (module_ids and node.name.startswith("test")):
                out[f"{name}::{node.name}"] = ids + module_ids
    return out


def collect_tree(root: Path) -> dict[str, list[str]]:
    """Markers of every test_*.py under root."""
    found: dict[str, list[str]] = {}
    for path in sorted(root.rglob("test_*.py")):
        found.update(collect_markers(path.read_text(encoding="utf-8"), path.relative_to(root).as_posix()))
    return found


def trace_problems(reqs: RequirementSet, markers: dict[str, list[str]]) -> list[str]:
    """Implemented requirements without a test, and tests naming an unknown requirement."""
    by_req: dict[str, list[str]] = defaultdict(list)
    problems = []
    for test, ids in markers.items():
        for rid in ids:
            if rid not in reqs.ids():
                problems.append(f"{test} names the unknown requirement {rid}")
            by_req[rid].append(test)
    problems += [
        f"{r.id} is implemented but no test shows it"
        for r in reqs.requirements
        if r.applicable and not by_req[r.id]
    ]
    return problems


def test_every_implemented_requirement_has_a_test_and_every_marker_is_known():
    problems = trace_problems(load_requirements(), collect_tree(TESTS))
    assert not problems, "\n".join(problems)


FAKE = """
groups = ["g"]
[[requirement]]
id = "SSM-REQ-900"
group = "g"
text = "shown"
source = "CONTRACT §1"
status = "implemented"
[[requirement]]
id = "SSM-REQ-901"
group = "g"
text = "nobody shows it"
source = "CONTRACT §1"
status = "implemented"
[[requirement]]
id = "SSM-REQ-902"
group = "g"
text = "planned: needs no test"
source = "CONTRACT §1"
status = "planned"
why = "not in this version"
"""

FAKE_TESTS = """
import pytest

@pytest.mark.req("SSM-REQ-900")
def test_a(): ...

@pytest.mark.parametrize("x", [1])
@pytest.mark.req("SSM-REQ-900", "SSM-REQ-999")
def test_b(x): ...

def test_unmarked(): ...
"""


def test_the_check_fails_on_a_missing_test_and_an_unknown_id():
    markers = collect_markers(FAKE_TESTS, "test_fake.py")
    assert markers == {
        "test_fake.py::test_a": ["SSM-REQ-900"],
        "test_fake.py::test_b": ["SSM-REQ-900", "SSM-REQ-999"],
    }
    assert trace_problems(parse_requirements(FAKE), markers) == [
        "test_fake.py::test_b names the unknown requirement SSM-REQ-999",
        "SSM-REQ-901 is implemented but no test shows it",
    ]
    shown = {"t::a": ["SSM-REQ-900"], "t::b": ["SSM-REQ-901"]}
    assert trace_problems(parse_requirements(FAKE), shown) == []


def test_module_level_marks_and_non_literal_ids():
    markers = collect_markers(
        'import pytest\npytestmark = pytest.mark.req("SSM-REQ-900")\ndef test_x(): ...\n', "m.py"
    )
    assert markers == {"m.py::test_x": ["SSM-REQ-900"]}
    with pytest.raises(ValueError, match="string literals"):
        collect_markers("import pytest\nX = 'a'\n@pytest.mark.req(X)\ndef test_y(): ...\n", "n.py")


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda t: t.replace('id = "SSM-REQ-901"', 'id = "SSM-REQ-900"'), "repeated"),
        (lambda t: t.replace('id = "SSM-REQ-901"', 'id = "REQ-1"'), "malformed"),
        (lambda t: t.replace('status = "planned"', 'status = "maybe"'), "unknown group or status"),
        (lambda t: t.replace('group = "g"\ntext = "shown"', 'group = "h"\ntext = "shown"'), "unknown group"),
        (lambda t: t.replace('why = "not in this version"\n', ""), "needs a why"),
        (lambda t: t.replace('text = "shown"', 'text = "shown"\nwhy = "x"'), "needs a why"),
    ],
)
def test_requirement_file_errors(edit, message):
    with pytest.raises(ValueError, match=message):
        parse_requirements(edit(FAKE))


def test_requirements_md_is_generated_from_the_toml():
    committed = (ROOT / "docs" / "requirements.md").read_text(encoding="utf-8")
    assert committed == render_markdown(load_requirements(), cases_by_requirement()), (
        "docs/requirements.md is stale: python -m ssmcheck.qualify.requirements > docs/requirements.md"
    )


def test_every_group_has_a_requirement_and_sources_cite_a_clause():
    reqs = load_requirements()
    assert {r.group for r in reqs.requirements} == set(reqs.groups)
    for r in reqs.requirements:
        assert "CONTRACT §" in r.source or "ISO" in r.source or "IEC" in r.source, r.id


def test_every_planned_requirement_says_why_in_the_document():
    """This build plans none: one is made planned (SSM-REQ-135, as it was in 0.2.0)."""
    real = load_requirements()
    example = dataclasses.replace(real.by_id("SSM-REQ-135"), status="planned", why="an example why")
    reqs = RequirementSet(real.groups, tuple(example if r.id == example.id else r for r in real.requirements))
    doc = render_markdown(reqs, cases_by_requirement())
    planned = [r for r in reqs.requirements if not r.applicable]
    assert planned == [example]
    for r in planned:
        assert f"| planned: {r.why} |" in doc, r.id
