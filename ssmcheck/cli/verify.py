"""`ssmcheck verify` and `ssmcheck report`: audit logs, render the verdict, exit with its status."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from ..errors import UsageError
from ..status import ExitStatus
from . import MAX_CHUNK_OPT, apply_max_chunk, guarded, main
from .audits import rrd_path_for, run_audits
from .outputs import Output, Wanted, plan_outputs, write_output, write_output_stream
from .render import print_summary
from .report_out import report_options

if TYPE_CHECKING:
    from ..audit import RecordingResult


def _log_paths(ctx_logs: Sequence[str]) -> list[Path]:
    paths = [Path(p) for p in ctx_logs]
    for p in paths:
        if not p.exists():
            raise UsageError("no such file or directory", file=str(p))
    return paths


def check_outputs(
    logs: Sequence[Path],
    config: Path,
    json_path: str | None,
    cycles_path: str | None,
    report_dir: str | None,
    rrd: Path | None = None,
) -> dict[str, Output]:
    """Every output path validated before any work (CONTRACT §1): see cli/outputs.py."""
    from ..config import load_config
    from ..report.tables import SUFFIXES

    if cycles_path and cycles_path != "-" and Path(cycles_path).suffix.lower() not in SUFFIXES:
        raise UsageError(
            f"the cycles table must end in .csv or .parquet, not {Path(cycles_path).suffix or '(none)'!r}",
            file=cycles_path,
        )
    cfg = load_config(config)
    several = len(logs) > 1
    wanted = [
        Wanted("--json", json_path, stdout_ok=True),
        Wanted("--cycles", cycles_path, stdout_ok=True),
        Wanted("--report", report_dir, is_dir=True),
    ]
    wanted += [Wanted(f"--rrd ({log.name})", rrd_path_for(rrd, log, several)) for log in logs if rrd]
    return plan_outputs(wanted, [*logs, config, cfg.robot.urdf])


def to_stdout(plan: dict[str, Output]) -> bool:
    """Whether a document goes to stdout (then the summary goes to stderr)."""
    return any(o.to_stdout for o in plan.values())


def write_outputs(
    results: list[RecordingResult],
    json_path: str | None,
    cycles_path: str | None,
    report_dir: str | None,
    argv: list[str],
    plan: dict[str, Output] | None = None,
    doc: Any = None,
    pdf: bool = False,
    chromium: Path | None = None,
) -> dict[str, Any]:
    """Build the verdict; write the JSON, the cycles table and the report where asked
    (doc: the report's document control; pdf: also DIR/report.pdf)."""
    from ..report.verdict import build_verdict, dumps

    plan = plan or {}
    verdict = build_verdict(results, command=argv)
    if json_path:
        write_output(plan.get("--json") or Output("--json", Path(json_path)), dumps(verdict).encode("utf-8"))
    if cycles_path:
        from ..report.tables import write_cycles_to

        out = plan.get("--cycles") or Output("--cycles", Path(cycles_path))
        suffix = out.path.suffix if out.path else ".csv"
        write_output_stream(out, lambda fh: write_cycles_to(fh, results, suffix))
    if report_dir:
        from .report_out import write_report_outputs

        write_report_outputs(report_dir, results, verdict, doc, pdf, chromium)
    return verdict


def command_line(name: str, logs: Sequence[str], options: dict[str, Any]) -> list[str]:
    """The command as given, rebuilt from the parsed parameters (recorded in the verdict)."""
    argv = ["ssmcheck", name, *[str(x) for x in logs]]
    for key, value in options.items():
        if value is None or value is False:
            continue
        flag = "--" + key.replace("_", "-")
        argv += [flag] if value is True else [flag, str(value)]
    return argv


def _document(assessor: str, site: str, reference: str) -> Any:
    from ..report.docctl import DocumentInfo

    return DocumentInfo(assessor=assessor, site=site, reference=reference)


def _doc_options(assessor: str, site: str, reference: str, pdf: bool) -> dict[str, Any]:
    """The document-control options for the recorded command line (omitted when not given)."""
    return {"assessor": assessor or None, "site": site or None, "reference": reference or None, "pdf": pdf}


LOG_ARG = click.argument("logs", nargs=-1, required=True, type=click.Path(path_type=str))
CONFIG_OPT = click.option(
    "--config",
    "config",
    required=True,
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    help="The cell configuration (TOML).",
)


@main.command("verify")
@LOG_ARG
@CONFIG_OPT
@click.option(
    "--json", "json_path", type=click.Path(allow_dash=True), help="Write the verdict JSON ('-': stdout)."
)
@click.option(
    "--cycles",
    "cycles_path",
    type=click.Path(allow_dash=True),
    help="Write the per-cycle table (.csv or .parquet; '-': CSV on stdout).",
)
@click.option("--report", "report_dir", type=click.Path(), help="Write the HTML report here.")
@click.option("--rrd", "rrd", type=click.Path(path_type=Path), help="Write a Rerun recording.")
@click.option(
    "--cloud-every",
    type=click.IntRange(min=1),
    default=None,
    help="With --rrd: keep every N-th cloud away from violations.",
)
@click.option(
    "--max-points",
    type=click.IntRange(min=1),
    default=None,
    help="With --rrd: at most N points per cloud away from violations.",
)
@click.option(
    "--jobs",
    "-j",
    type=click.IntRange(min=1),
    default=1,
    show_default=True,
    help="Parallel worker processes: over the cycles of one log, or over several logs.",
)
@click.option("--quiet", "-q", is_flag=True, help="No progress bar and no summary.")
@MAX_CHUNK_OPT
@report_options
@guarded
def verify(
    logs: tuple[str, ...],
    config: Path,
    json_path: str | None,
    cycles_path: str | None,
    report_dir: str | None,
    rrd: Path | None,
    cloud_every: int | None,
    max_points: int | None,
    jobs: int,
    quiet: bool,
    max_chunk_mib: int | None,
    assessor: str,
    site: str,
    reference: str,
    pdf: bool,
    chromium: Path | None,
) -> None:
    """Check every cycle of each LOG against the combined SSM+PFL bound.

    LOG is an .mcap file or a ROS 2 bag directory; several LOGs are independent recordings.

    \b
    Exit status: 0 compliant; 1 a cycle exceeds the bound; 2 input error or damaged log;
    3 no violation but some cycles or intervals could not be verified.

    \b
    Examples:
      ssmcheck verify run.mcap --config cell.toml
      ssmcheck verify run.mcap --config cell.toml --json verdict.json --cycles cycles.parquet \\
          --report report/ --rrd run.rrd
      ssmcheck verify shift1/ shift2/ --config cell.toml --jobs 2 --json fleet.json
    """
    paths = _log_paths(logs)
    if (pdf or assessor or site or reference) and not report_dir:
        raise UsageError("--pdf, --assessor, --site and --reference need --report DIR")
    apply_max_chunk(max_chunk_mib)
    plan = check_outputs(paths, config, json_path, cycles_path, report_dir, rrd)
    quiet_bar = quiet or to_stdout(plan)  # stdout carries the document: no progress bar there
    results = run_audits(paths, config, rrd, jobs, quiet_bar, cloud_every, max_points, peaks=bool(report_dir))
    argv = command_line(
        "verify",
        logs,
        {
            "config": config,
            "json": json_path,
            "cycles": cycles_path,
            "report": report_dir,
            "rrd": rrd,
            "cloud_every": cloud_every,
            "max_points": max_points,
            "jobs": jobs,
            "quiet": quiet,
            "max_chunk_mib": max_chunk_mib,
            **_doc_options(assessor, site, reference, pdf),
        },
    )
    doc = _document(assessor, site, reference)
    verdict = write_outputs(results, json_path, cycles_path, report_dir, argv, plan, doc, pdf, chromium)
    if not quiet:
        with contextlib.redirect_stdout(sys.stderr) if to_stdout(plan) else contextlib.nullcontext():
            print_summary(results, verdict)
    sys.exit(ExitStatus(verdict["exit_status"]))


@main.command("report")
@click.argument("log", type=click.Path(path_type=str))
@CONFIG_OPT
@click.option(
    "-o",
    "--output",
    "out_dir",
    required=True,
    type=click.Path(file_okay=False),
    help="Directory for index.html and its figures.",
)
@click.option("--quiet", "-q", is_flag=True, help="No progress bar and no summary.")
@MAX_CHUNK_OPT
@report_options
@guarded
def report(
    log: str,
    config: Path,
    out_dir: str,
    quiet: bool,
    max_chunk_mib: int | None,
    assessor: str,
    site: str,
    reference: str,
    pdf: bool,
    chromium: Path | None,
) -> None:
    """Write the compliance report of LOG (index.html, figures, cycles table) to a directory.

    Exits with the same status as `verify`.

    \b
    Per violation interval, DIR/evidence/ holds a scene snapshot (PNG) and an evidence MCAP
    (every configured topic from 1 s before to 1 s after, plus /tf_static).

    \b
    Examples:
      ssmcheck report run.mcap --config cell.toml -o report/
      ssmcheck report run.mcap --config cell.toml -o report/ --pdf \\
          --assessor "J. Doe" --site "cell 4" --reference RA-2026-017
    """
    paths = _log_paths([log])
    apply_max_chunk(max_chunk_mib)
    plan = check_outputs(paths, config, None, None, out_dir)
    results = run_audits(paths, config, None, 1, quiet, peaks=True)
    argv = command_line(
        "report",
        [log],
        {
            "config": config,
            "output": out_dir,
            "quiet": quiet,
            "max_chunk_mib": max_chunk_mib,
            **_doc_options(assessor, site, reference, pdf),
        },
    )
    doc = _document(assessor, site, reference)
    verdict = write_outputs(results, None, None, out_dir, argv, plan, doc, pdf, chromium)
    if not quiet:
        print_summary(results, verdict)
        click.echo(f"report: {Path(out_dir) / 'index.html'}")
    sys.exit(ExitStatus(verdict["exit_status"]))
