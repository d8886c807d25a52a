"""`ssmcheck qualify`: the document against its schema, the report, and runs that must not pass."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import jsonschema
import pytest
from click.testing import CliRunner

from ssmcheck.cli import main
from ssmcheck.qualify import cases_exact, kit
from ssmcheck.qualify.kit import all_cases, coverage_problems, run_qualification
from ssmcheck.qualify.requirements import RequirementSet, load_requirements
from ssmcheck.qualify.suite import Case

ROOT = Path(__file__).resolve().parents[2]
SCHEMA = json.loads((ROOT / "schemas" / "qualification.schema.json").read_text())
QUICK = ("one_joint_compliant", "truncated_log", "limits_by_hand")


def validate(doc: dict) -> None:
    jsonschema.Draft202012Validator(SCHEMA).validate(doc)


@pytest.fixture
def planned_example(monkeypatch) -> RequirementSet:
    """The shipped requirements with SSM-REQ-135 made planned again and its case left out (this
    build plans none; the kit must still report a planned one as not applicable, with its why)."""
    real = load_requirements()
    example = dataclasses.replace(
        real.by_id("SSM-REQ-135"), status="planned", why="an example: the viewer's 'opening' time"
    )
    reqs = RequirementSet(real.groups, tuple(example if r.id == example.id else r for r in real.requirements))
    cases = [c for c in all_cases() if example.id not in c.requirements]
    monkeypatch.setattr(kit, "load_requirements", lambda: reqs)
    monkeypatch.setattr(kit, "all_cases", lambda: cases)
    return reqs


def test_schema_is_valid_and_the_package_copy_matches_the_repository():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)
    package = ROOT / "ssmcheck" / "qualify" / "qualification.schema.json"
    assert json.loads(package.read_text()) == SCHEMA


@pytest.mark.req("SSM-REQ-150", "SSM-REQ-151")
def test_quick_subset_through_the_cli(tmp_path, planned_example):
    args = ["qualify", "-o", str(tmp_path / "q")]
    for name in QUICK:
        args += ["--case", name]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    doc = json.loads((tmp_path / "q" / "qualification.json").read_text())
    validate(doc)
    assert doc["exit_status"] == 0 and doc["complete"] is False
    assert [c["name"] for c in doc["cases"]] == list(QUICK)
    reqs = planned_example
    assert [e["id"] for e in doc["requirements"]] == [r.id for r in reqs.requirements]
    results = {e["id"]: e["result"] for e in doc["requirements"]}
    shown = {r for c in all_cases() if c.name in QUICK for r in c.requirements}
    for r in reqs.requirements:
        if not r.applicable:
            assert results[r.id] == "not applicable in this version"
        elif r.id in shown:
            assert results[r.id] == "passed", r.id
    assert results["SSM-REQ-135"] == "not applicable in this version"  # made planned by the fixture
    assert results["SSM-REQ-016"] == "not run"  # iso15066-ssm: implemented, its cases left out
    assert "not run" in results.values()
    env = doc["environment"]
    assert set(env["dependencies"]) >= {"numpy", "pin", "mcap", "numba"}
    html = (tmp_path / "q" / "index.html").read_text()
    assert env["tool"]["sha256"] in html and "not applicable in this version" in html
    assert "PASSED (partial run)" in html and "<script" not in html.lower()
    why = next(e for e in doc["requirements"] if e["id"] == "SSM-REQ-135")["why"]
    assert why == reqs.by_id("SSM-REQ-135").why and why.split("'")[0] in html  # before any escaped quote
    assert all("why" not in e for e in doc["requirements"] if e["status"] == "implemented")


def _broken() -> Case:
    """The compliant one-joint case, told to expect a violation: its check must fail."""
    case = cases_exact.OneJoint(omega=2.9)
    return Case(
        "broken",
        ("SSM-REQ-121",),
        "expects exit 1 from a compliant log",
        lambda ctx: cases_exact.check_one_joint(ctx, case, 1),
    )


def _crashing() -> Case:
    def check(ctx):
        raise RuntimeError("boom")

    return Case("crashing", ("SSM-REQ-120",), "raises", check)


@pytest.mark.req("SSM-REQ-150")
def test_a_broken_or_crashing_case_makes_the_run_fail(tmp_path, runner):
    good = next(c for c in all_cases() if c.name == "one_joint_compliant")
    qual = run_qualification(
        tmp_path,
        runner,
        cases=[good, _broken(), _crashing()],
        selected={"one_joint_compliant", "broken", "crashing"},
    )
    doc = qual.document
    validate(doc)
    assert qual.exit_status == 1
    entries = {e["id"]: e for e in doc["requirements"]}
    assert entries["SSM-REQ-121"]["result"] == "failed"
    assert any("exit status 0, expected 1" in f for f in entries["SSM-REQ-121"]["failures"])
    assert entries["SSM-REQ-120"]["result"] == "failed"  # also shown by the good case: one failure fails it
    assert any("boom" in f for f in entries["SSM-REQ-120"]["failures"])
    assert entries["SSM-REQ-001"]["result"] == "passed"


@pytest.mark.req("SSM-REQ-152")
def test_a_requirement_without_a_case_is_not_validated_and_fails_a_complete_run(tmp_path, runner):
    only = [c for c in all_cases() if c.name == "limits_by_hand"]
    qual = run_qualification(tmp_path, runner, cases=only)
    entries = {e["id"]: e for e in qual.document["requirements"]}
    assert entries["SSM-REQ-106"]["result"] == "passed"
    assert entries["SSM-REQ-001"]["result"] == "not validated"
    assert entries["SSM-REQ-152"]["result"] == "failed"
    assert qual.exit_status == 1


@pytest.mark.req("SSM-REQ-152")
def test_the_shipped_cases_cover_every_implemented_requirement(planned_example):
    assert coverage_problems(load_requirements(), all_cases()) == []
    names = [c.name for c in all_cases()]
    assert len(names) == len(set(names))
    bad = [Case("x", ("SSM-REQ-999", "SSM-REQ-135"), "", lambda ctx: [])]
    problems = coverage_problems(planned_example, bad)
    assert any("unknown requirement SSM-REQ-999" in p for p in problems)
    assert any("SSM-REQ-135, which is planned" in p for p in problems)
    assert any("SSM-REQ-001 is implemented but no validation case" in p for p in problems)


def test_usage_errors(tmp_path):
    res = CliRunner().invoke(main, ["qualify", "-o", str(tmp_path), "--case", "no_such_case"])
    assert res.exit_code == 2 and "no_such_case" in res.stderr
    listing = CliRunner().invoke(main, ["qualify", "-o", str(tmp_path), "--list"])
    assert listing.exit_code == 0 and "one_joint_compliant: SSM-REQ-001" in listing.stdout


@pytest.mark.slow
@pytest.mark.req("SSM-REQ-150", "SSM-REQ-151", "SSM-REQ-152")
def test_full_qualification_passes_within_5_minutes(tmp_path):
    import time

    start = time.perf_counter()
    res = CliRunner().invoke(main, ["qualify", "-o", str(tmp_path / "q")])
    elapsed = time.perf_counter() - start
    doc = json.loads((tmp_path / "q" / "qualification.json").read_text())
    validate(doc)
    failed = [
        (e["id"], e["failures"])
        for e in doc["requirements"]
        if e["result"] not in ("passed", "not applicable in this version")
    ]
    assert res.exit_code == 0 and doc["exit_status"] == 0 and doc["complete"], failed
    assert elapsed < 300


def test_processes_runs_each_command_in_a_real_process(tmp_path, monkeypatch):
    import subprocess
    import sys

    from ssmcheck.qualify import suite

    started: list[list[str]] = []
    real_run = subprocess.run

    def run_and_record(cmd, *args, **kwargs):  # the real process still runs
        started.append(list(cmd))
        return real_run(cmd, *args, **kwargs)

    monkeypatch.setattr(suite.subprocess, "run", run_and_record)
    res = CliRunner().invoke(
        main, ["qualify", "-o", str(tmp_path / "q"), "--processes", "--case", "limits_by_hand"]
    )
    assert res.exit_code == 0, res.output
    doc = json.loads((tmp_path / "q" / "qualification.json").read_text())
    assert doc["cases"][0]["result"] == "passed"
    # every command of the case ran as `python -m ssmcheck ...`, not in this process (a timing
    # bound such as "> 0.2 s" failed once start-up became faster)
    tool = [cmd for cmd in started if cmd[:1] == [sys.executable]]  # not e.g. platform's uname
    assert tool and all(cmd[1:3] == ["-m", "ssmcheck"] for cmd in tool)
    assert {cmd[3] for cmd in tool} == {"limits"}  # the case's command


def test_output_directory_that_is_a_file_is_a_usage_error(tmp_path):
    target = tmp_path / "file"
    target.write_text("x")
    res = CliRunner().invoke(main, ["qualify", "-o", str(target), "--case", "limits_by_hand"])
    assert res.exit_code == 2 and "is a file" in res.stderr
    assert target.read_text() == "x"
