"""The validation suite's machinery: cases, how they run the installed tool, their results.

A `Case` names the requirements it shows and checks one behaviour of the tool, run through its
command line (`Runner`: in-process or as a real `python -m ssmcheck` process), against a
ground truth of its own (hand formulas, generated inputs with known outcomes). A case passes
when its check returns no failure; an exception inside a case is a failure, never a pass.
"""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol


@dataclass(frozen=True)
class Outcome:
    """What one command line gave: exit status, stdout, stderr."""

    exit_code: int
    stdout: str
    stderr: str


class Runner(Protocol):
    """Runs `ssmcheck ARGS...` on this installation."""

    def __call__(self, args: Sequence[str]) -> Outcome: ...


def subprocess_runner(args: Sequence[str]) -> Outcome:
    """`python -m ssmcheck ARGS` as a separate process of this interpreter."""
    proc = subprocess.run(
        [sys.executable, "-m", "ssmcheck", *args], capture_output=True, text=True, timeout=600, check=False
    )
    return Outcome(proc.returncode, proc.stdout, proc.stderr)


@dataclass(frozen=True)
class Verified:
    """A verify run: its outcome, the verdict (None when not written) and the cycles rows."""

    outcome: Outcome
    verdict: dict[str, Any] | None
    rows: list[dict[str, str]]


class CaseContext:
    """A case's private directory and its way to run the tool."""

    def __init__(self, workdir: Path, runner: Runner, subprocess_run: Runner = subprocess_runner) -> None:
        self.workdir = workdir
        self.runner = runner
        self.subprocess_run = subprocess_run

    def path(self, name: str) -> Path:
        return self.workdir / name

    def write(self, name: str, text: str) -> Path:
        path = self.path(name)
        path.write_text(text, encoding="utf-8")
        return path

    def verify(self, logs: Sequence[Path], config: Path, *extra: str, tag: str = "") -> Verified:
        """`ssmcheck verify LOGS --config CONFIG --json --cycles (CSV)`, outputs read back."""
        json_path, csv_path = self.path(f"verdict{tag}.json"), self.path(f"cycles{tag}.csv")
        for p in (json_path, csv_path):
            p.unlink(missing_ok=True)
        args = ["verify", *map(str, logs), "--config", str(config), "--json", str(json_path)]
        args += ["--cycles", str(csv_path), "--quiet", *extra]
        out = self.runner(args)
        verdict = json.loads(json_path.read_text()) if json_path.exists() else None
        rows = list(csv.DictReader(csv_path.open(newline=""))) if csv_path.exists() else []
        return Verified(out, verdict, rows)


#: A check: the failures it found (an empty list is a pass).
Check = Callable[[CaseContext], list[str]]


@dataclass(frozen=True)
class Case:
    """One validation case: its name, the requirements it shows, what it checks, the check."""

    name: str
    requirements: tuple[str, ...]
    summary: str
    check: Check


@dataclass(frozen=True)
class CaseResult:
    """A case's result: passed, and the failures (with a traceback when the case crashed)."""

    name: str
    requirements: tuple[str, ...]
    summary: str
    passed: bool
    failures: tuple[str, ...]
    seconds: float


def run_case(case: Case, root: Path, runner: Runner) -> CaseResult:
    """Run one case in root/<name> (created empty); any exception is a failure."""
    workdir = root / case.name
    shutil.rmtree(workdir, ignore_errors=True)
    workdir.mkdir(parents=True)
    start = time.perf_counter()
    try:
        failures = list(case.check(CaseContext(workdir, runner)))
    except Exception:  # a crashing case has failed; say where
        failures = ["the case raised: " + traceback.format_exc(limit=6)]
    return CaseResult(
        case.name, case.requirements, case.summary, not failures, tuple(failures), time.perf_counter() - start
    )


def expect_exit(v: Verified | Outcome, code: int) -> list[str]:
    """[] when the exit status is `code`, else one failure with the stderr tail."""
    out = v.outcome if isinstance(v, Verified) else v
    if out.exit_code == code:
        return []
    return [f"exit status {out.exit_code}, expected {code}; stderr: {out.stderr.strip()[-400:]!r}"]


def expect_one_error_line(out: Outcome, fragments: Sequence[str]) -> list[str]:
    """Exit 2 with exactly one `ssmcheck: error:` line holding every fragment, no traceback."""
    fails = expect_exit(out, 2)
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    if "Traceback" in out.stderr + out.stdout:
        fails.append("a Python traceback was printed")
    if len(lines) != 1 or not lines[0].startswith("ssmcheck: error: "):
        fails.append(f"stderr is not one 'ssmcheck: error:' line: {out.stderr.strip()[-400:]!r}")
    else:
        fails += [f"{f!r} not in the error line {lines[0]!r}" for f in fragments if f not in lines[0]]
    return fails


def close(name: str, got: float, want: float, rel: float = 1e-9, absolute: float = 1e-12) -> list[str]:
    """[] when |got - want| <= max(rel |want|, absolute)."""
    if abs(got - want) <= max(rel * abs(want), absolute):
        return []
    return [f"{name} = {got!r}, hand value {want!r} (tolerance {rel:g} relative)"]
