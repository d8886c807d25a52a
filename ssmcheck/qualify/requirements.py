"""The tool's requirements (SSM-REQ-NNN), loaded from requirements.toml, and docs/requirements.md.

requirements.toml is the single source; `render_markdown` gives docs/requirements.md from it
(tests/test_traceability.py checks the committed file is exactly that).
"""

from __future__ import annotations

import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import resources

STATUSES = ("implemented", "planned")
ID_PATTERN = re.compile(r"^SSM-REQ-\d{3}$")


@dataclass(frozen=True)
class Requirement:
    """One promise of the tool: id, group, text, the contract section or clause, status."""

    id: str
    group: str
    text: str
    source: str
    status: str
    why: str = ""  #: planned only: why this version does not implement it

    @property
    def applicable(self) -> bool:
        """True when the code exists in this version (status "implemented")."""
        return self.status == "implemented"


@dataclass(frozen=True)
class RequirementSet:
    """Every requirement, in file order, and the groups in document order."""

    groups: tuple[str, ...]
    requirements: tuple[Requirement, ...]

    def ids(self) -> set[str]:
        return {r.id for r in self.requirements}

    def by_id(self, req_id: str) -> Requirement:
        for r in self.requirements:
            if r.id == req_id:
                return r
        raise KeyError(req_id)


def parse_requirements(text: str) -> RequirementSet:
    """Parse and check the TOML text: unique well-formed ids, known groups and statuses."""
    data = tomllib.loads(text)
    groups = tuple(data["groups"])
    reqs = tuple(
        Requirement(
            id=r["id"],
            group=r["group"],
            text=r["text"],
            source=r["source"],
            status=r["status"],
            why=r.get("why", ""),
        )
        for r in data["requirement"]
    )
    seen: set[str] = set()
    for r in reqs:
        if not ID_PATTERN.match(r.id) or r.id in seen:
            raise ValueError(f"requirements.toml: {r.id}: malformed or repeated id")
        if r.group not in groups or r.status not in STATUSES or not r.source.strip():
            raise ValueError(f"requirements.toml: {r.id}: unknown group or status, or no source")
        if (r.status == "planned") != bool(r.why.strip()):
            raise ValueError(f"requirements.toml: {r.id}: a planned requirement needs a why, only it")
        seen.add(r.id)
    return RequirementSet(groups, reqs)


def load_requirements() -> RequirementSet:
    """The requirements shipped with this installation."""
    text = resources.files(__package__).joinpath("requirements.toml").read_text(encoding="utf-8")
    return parse_requirements(text)


def render_markdown(reqs: RequirementSet, cases: Mapping[str, Sequence[str]]) -> str:
    """docs/requirements.md: one table per group, every requirement with its source, status and
    the validation cases (`cases`: requirement id -> case names) that `ssmcheck qualify` runs."""
    n_impl = sum(r.applicable for r in reqs.requirements)
    lines = [
        "# Requirements",
        "",
        "<!-- Generated from ssmcheck/qualify/requirements.toml by",
        "     `python -m ssmcheck.qualify.requirements > docs/requirements.md`; do not edit by hand",
        "     (tests/test_traceability.py fails when the two differ). -->",
        "",
        "Every promise of ssmcheck, numbered. Each cites the section of the external contract",
        "(CONTRACT.md) or the standard clause it comes from. `implemented`: the code is in this",
        "version, the requirement is traced to tests (`@pytest.mark.req`) and to validation cases",
        "that `ssmcheck qualify` re-runs on the installation. `planned`: the contract states it but",
        "this version does not implement it yet (the status says why); `ssmcheck qualify` lists it",
        "as *not applicable in this version* (neither passed nor failed).",
        "",
        f"{len(reqs.requirements)} requirements, {n_impl} implemented, "
        f"{len(reqs.requirements) - n_impl} planned.",
    ]
    for group in reqs.groups:
        lines += ["", f"## {group[0].upper()}{group[1:]}", ""]
        lines += ["| id | requirement | source | status | validation cases |", "|---|---|---|---|---|"]
        for r in reqs.requirements:
            if r.group == group:
                text = r.text.replace("|", "\\|")
                shown = ", ".join(f"`{c}`" for c in cases.get(r.id, ())) or "—"
                status = f"{r.status}: {r.why}" if r.why else r.status
                lines.append(f"| {r.id} | {text} | {r.source} | {status} | {shown} |")
    return "\n".join(lines) + "\n"


def cases_by_requirement() -> dict[str, list[str]]:
    """Requirement id -> the names of the shipped validation cases (and self-checks) showing it."""
    from .kit import SELF_CHECKS, all_cases

    out: dict[str, list[str]] = {rid: ["self-check"] for rid in SELF_CHECKS}
    for case in all_cases():
        for rid in case.requirements:
            out.setdefault(rid, []).append(case.name)
    return out


if __name__ == "__main__":
    print(render_markdown(load_requirements(), cases_by_requirement()), end="")
