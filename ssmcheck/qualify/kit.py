"""Run the validation suite and build the qualification document (qualification.json).

Result of a requirement: "passed" when it has validation cases in this run and all passed;
"failed" when one failed; "not validated" when it is implemented but no case of the suite shows
it (a defect of the kit: the run cannot qualify); "not run" when a partial run (--case)
left its cases out; "not applicable in this version" when its status is "planned".
Exit status 0 only when no requirement failed or went unvalidated.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from .environment import environment
from .requirements import RequirementSet, load_requirements
from .suite import Case, CaseResult, Runner, run_case

FORMAT = "ssmcheck-qualification/1"
PASSED, FAILED = "passed", "failed"
NOT_VALIDATED, NOT_RUN, NOT_APPLICABLE = "not validated", "not run", "not applicable in this version"
#: the requirements on the kit itself, checked on the document after the cases ran
SELF_CHECKS = {
    "SSM-REQ-150": "self-check: qualification.json is valid against qualification.schema.json",
    "SSM-REQ-151": "self-check: the environment names OS, CPU, Python, every dependency and the tool's SHA-256",
    "SSM-REQ-152": "self-check: every implemented requirement has a validation case, every case names known requirements",
}


def all_cases() -> list[Case]:
    """Every validation case shipped with this installation, in run order."""
    from . import cases_cli, cases_exact, cases_inputs, cases_io, cases_outputs, cases_rules, cases_trust

    return [
        *cases_exact.CASES,
        *cases_rules.CASES,
        *cases_inputs.TIMELINE,
        *cases_inputs.READERS,
        *cases_outputs.INPUT_CASES,
        *cases_trust.CASES,
        *cases_io.CASES,
        *cases_cli.CLI_CASES,
    ]


@dataclass(frozen=True)
class Qualification:
    """The document (as written to qualification.json) and its exit status."""

    document: dict[str, Any]

    @property
    def exit_status(self) -> int:
        return int(self.document["exit_status"])


def schema() -> dict[str, Any]:
    """The JSON schema of qualification.json shipped in the package."""
    return json.loads(resources.files(__package__).joinpath("qualification.schema.json").read_text())


def coverage_problems(reqs: RequirementSet, cases: Sequence[Case]) -> list[str]:
    """Implemented requirements without a case, and cases naming unknown or planned ones."""
    shown = {r for c in cases for r in c.requirements} | set(SELF_CHECKS)
    problems = [
        f"{r.id} is implemented but no validation case shows it"
        for r in reqs.requirements
        if r.applicable and r.id not in shown
    ]
    for case in cases:
        for rid in case.requirements:
            if rid not in reqs.ids():
                problems.append(f"case {case.name} names the unknown requirement {rid}")
            elif not reqs.by_id(rid).applicable:
                problems.append(f"case {case.name} names {rid}, which is planned, not implemented")
    return problems


def _requirement_entry(req: Any, results: Sequence[CaseResult], selected: set[str] | None) -> dict[str, Any]:
    mine = [r for r in results if req.id in r.requirements]
    tests = [f"qualify:{r.name}" for r in mine]
    if not req.applicable:
        result = NOT_APPLICABLE
    elif any(not r.passed for r in mine):
        result = FAILED
    elif mine:
        result = PASSED
    else:
        result = NOT_RUN if selected is not None else NOT_VALIDATED
    failures = [f"{r.name}: {f}" for r in mine for f in r.failures]
    entry = {
        "id": req.id,
        "group": req.group,
        "text": req.text,
        "source": req.source,
        "status": req.status,
        "tests": tests,
        "result": result,
        "failures": failures,
    }
    return {**entry, "why": req.why} if req.why else entry


def _self_check(doc: dict[str, Any], reqs: RequirementSet, cases: Sequence[Case]) -> dict[str, list[str]]:
    """The failures of each kit requirement (SELF_CHECKS), on the finished document."""
    import jsonschema

    env = doc["environment"]
    missing = [k for k in ("os", "cpu", "python", "dependencies", "tool") if not env.get(k)]
    missing += [f"dependency {n}" for n, v in env.get("dependencies", {}).items() if v == "not installed"]
    if len(env.get("tool", {}).get("sha256", "")) != 64:
        missing.append("tool SHA-256")
    validator = jsonschema.Draft202012Validator(schema())
    return {
        "SSM-REQ-150": [f"qualification.json: {e.message}" for e in validator.iter_errors(doc)][:5],
        "SSM-REQ-151": [f"environment lacks {m}" for m in missing],
        "SSM-REQ-152": coverage_problems(reqs, cases),
    }


def build_document(
    reqs: RequirementSet,
    cases: Sequence[Case],
    results: Sequence[CaseResult],
    selected: set[str] | None,
    env: dict[str, Any],
) -> dict[str, Any]:
    """qualification.json from the case results (self-checks included)."""
    entries = [_requirement_entry(r, results, selected) for r in reqs.requirements]
    doc: dict[str, Any] = {
        "format": FORMAT,
        "exit_status": 0,
        "complete": selected is None,
        "environment": env,
        "requirements": entries,
        "cases": [
            {
                "name": r.name,
                "requirements": list(r.requirements),
                "summary": r.summary,
                "result": PASSED if r.passed else FAILED,
                "failures": list(r.failures),
                "seconds": round(r.seconds, 3),
            }
            for r in results
        ],
    }
    _summarise(doc)
    checks = _self_check(doc, reqs, cases)  # on the finished shape, then folded in
    for entry in entries:
        fails = checks.get(entry["id"])
        if fails is None:
            continue
        entry["tests"].append(f"qualify:{SELF_CHECKS[entry['id']]}")
        entry["failures"] += fails
        entry["result"] = FAILED if fails or entry["result"] == FAILED else PASSED
    _summarise(doc)
    return doc


def _summarise(doc: dict[str, Any]) -> None:
    """Counts per result and the exit status: 0 only without a failed or unvalidated requirement."""
    results = [e["result"] for e in doc["requirements"]]
    counts = {k: results.count(k) for k in (PASSED, FAILED, NOT_VALIDATED, NOT_RUN, NOT_APPLICABLE)}
    doc["summary"] = counts
    doc["exit_status"] = 0 if counts[FAILED] == 0 and counts[NOT_VALIDATED] == 0 else 1


def run_qualification(
    workdir: Path,
    runner: Runner,
    *,
    cases: Sequence[Case] | None = None,
    selected: set[str] | None = None,
    on_case: Callable[[Case, CaseResult | None], None] = lambda case, result: None,
) -> Qualification:
    """Run the cases (those named in `selected`, else all) in workdir/cases/<name>."""
    reqs = load_requirements()
    cases = list(all_cases() if cases is None else cases)
    chosen = [c for c in cases if selected is None or c.name in selected]
    results = []
    for case in chosen:
        on_case(case, None)
        result = run_case(case, workdir / "cases", runner)
        results.append(result)
        on_case(case, result)
    return Qualification(build_document(reqs, cases, results, selected, environment()))
