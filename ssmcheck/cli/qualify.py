"""`ssmcheck qualify`: run the shipped validation suite on this installation, write the report."""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path

import click

from ..errors import UsageError
from ..qualify.suite import Outcome
from . import guarded, main


def in_process_runner(args: Sequence[str]) -> Outcome:
    """Run `ssmcheck ARGS` in this process (click's runner: exit status, stdout, stderr apart)."""
    from click.testing import CliRunner

    result = CliRunner().invoke(main, list(args))
    return Outcome(int(result.exit_code), result.stdout, result.stderr)


def write_atomically(path: Path, text: str) -> None:
    """A temporary file in the same folder, then renamed: never a half-written report."""
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise UsageError(f"cannot write: {exc.strerror or exc}", file=str(path)) from exc


@main.command("qualify")
@click.option(
    "-o",
    "--output",
    "out_dir",
    required=True,
    type=click.Path(file_okay=False, path_type=Path),
    help="Directory for qualification.json, index.html and the cases' files.",
)
@click.option(
    "--case",
    "cases",
    multiple=True,
    help="Run only this case (repeatable): a partial run, not a qualification.",
)
@click.option(
    "--processes",
    is_flag=True,
    help="Run every case's commands as separate `python -m ssmcheck` processes (slower).",
)
@click.option(
    "--list",
    "list_only",
    is_flag=True,
    help="List the validation cases and the requirements they show, then exit.",
)
@guarded
def qualify(out_dir: Path, cases: tuple[str, ...], processes: bool, list_only: bool) -> None:
    """Run the validation suite shipped with ssmcheck on this installation and write
    OUTDIR/qualification.json and OUTDIR/index.html (docs/safety-manual.md).

    Each requirement of docs/requirements.md is shown by validation cases with known outcomes;
    planned requirements are listed as not applicable in this version.

    \b
    Exit status: 0 every applicable requirement passed; 1 a requirement failed or is not
    validated; 2 usage error.

    \b
    Examples:
      ssmcheck qualify -o qualification/
      ssmcheck qualify -o quick/ --case one_joint_compliant --case truncated_log
    """
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from ..qualify.html import render
    from ..qualify.kit import all_cases, run_qualification
    from ..qualify.suite import subprocess_runner

    known = {c.name: c for c in all_cases()}
    if list_only:
        for case in known.values():
            click.echo(f"{case.name}: {', '.join(case.requirements)} - {case.summary}")
        return
    unknown = sorted(set(cases) - set(known))
    if unknown:
        raise UsageError(f"unknown case(s) {', '.join(unknown)} (see --list)", where="--case")
    if out_dir.exists() and not out_dir.is_dir():
        raise UsageError("exists and is not a directory", file=str(out_dir))
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"cannot create the directory: {exc.strerror or exc}", file=str(out_dir)) from exc
    total = len(cases) if cases else len(known)
    # the bar goes to the real stderr: the in-process runner captures sys.stdout/err per command
    console = Console(file=sys.__stderr__, force_terminal=None)
    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=False,
    ) as bar:
        task = bar.add_task("qualify", total=total)

        def on_case(case: object, result: object) -> None:
            name = getattr(case, "name", "")
            if result is None:
                bar.update(task, description=f"qualify: {name}")
            else:
                bar.advance(task)

        runner = subprocess_runner if processes else in_process_runner
        qual = run_qualification(out_dir, runner, selected=set(cases) or None, on_case=on_case)  # type: ignore[arg-type]
    doc = qual.document
    (out_dir / "qualification.json").write_text(
        json.dumps(doc, indent=2, sort_keys=True) + "\n", encoding="utf-8"
    )
    (out_dir / "index.html").write_text(render(doc), encoding="utf-8")
    s = doc["summary"]
    click.echo(
        f"qualification: {s['passed']} passed, {s['failed']} failed, {s['not validated']} not validated, "
        f"{s['not run']} not run, {s['not applicable in this version']} not applicable in this version; "
        f"report: {out_dir / 'index.html'}",
        err=True,
    )
    for entry in doc["requirements"]:
        if entry["result"] in ("failed", "not validated"):
            click.echo(f"  {entry['id']} {entry['result']}: {'; '.join(entry['failures'])[:300]}", err=True)
    sys.exit(qual.exit_status)
