"""`ssmcheck fleet`: audit many recordings on a Dask cluster; one verdict each, a fleet report."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import click

from ..errors import UsageError
from . import guarded, main


@contextmanager
def _progress(enabled: bool) -> Iterator[Any]:
    """A rich progress bar over the fleet's recordings (cycles done, ETA), or None."""
    if not enabled:
        yield None
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    with Progress(
        TextColumn("fleet"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("recordings, {task.fields[cycles]} cycles"),
        TimeRemainingColumn(),
        console=Console(stderr=True),
        transient=True,
    ) as bar:
        task = bar.add_task("fleet", total=None, cycles=0)

        def update(p: Any) -> None:
            bar.update(task, completed=p.done, total=p.total, cycles=p.cycles)

        yield update


def _summary(doc: dict[str, Any], outdir: Path) -> str:
    t = doc["totals"]
    by = t["by_status"]
    run = doc["run"]
    return (
        f"fleet: {doc['verdict']} (exit {doc['exit_status']}): {t['recordings']} recordings "
        f"({by['0']} compliant, {by['1']} with violations, {by['3']} not verifiable, "
        f"{by['2']} input errors, {by['4']} internal errors), {t['cycles']} cycles, "
        f"{run['cache_hits']} from the cache, {run['seconds']:.1f} s; report: {outdir / 'index.html'}"
    )


@main.command("fleet")
@click.argument("source", type=click.Path(exists=True, path_type=Path))
@click.option(
    "-o", "--output", "outdir", required=True, type=click.Path(path_type=Path), help="Output directory."
)
@click.option("--scheduler", default=None, help="Address of a running Dask scheduler (tcp://HOST:PORT).")
@click.option(
    "--workers", type=click.IntRange(min=1), default=None, help="Local worker processes [default: cores]."
)
@click.option("--cache", "cache_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Result cache folder [default: $XDG_CACHE_HOME/ssmcheck or ~/.cache/ssmcheck].")  # fmt: skip
@click.option(
    "--no-cache", is_flag=True, help="Audit everything again (the cache is neither read nor written)."
)
@click.option(
    "--no-reports", is_flag=True, help="No per-recording HTML report (verdicts, cycles, index only)."
)
@click.option("--window", "window_s", type=click.FloatRange(min=1.0), default=300.0, show_default=True,
              help="Log time [s] per window: longer recordings are split over the workers.")  # fmt: skip
@click.option("--task-timeout", type=click.FloatRange(min=1.0), default=3600.0, show_default=True,
              help="Seconds without any finished task before the rest is reported as not audited.")  # fmt: skip
@click.option("--quiet", "-q", is_flag=True, help="No progress bar and no summary.")
@guarded
def fleet(
    source: Path,
    outdir: Path,
    scheduler: str | None,
    workers: int | None,
    cache_dir: Path | None,
    no_cache: bool,
    no_reports: bool,
    window_s: float,
    task_timeout: float,
    quiet: bool,
) -> None:
    """Audit every recording of SOURCE: one verdict and report each, one fleet report.

    SOURCE is a directory (each .mcap file or bag directory with its cell: NAME.toml beside
    it or a cell.toml in its folder) or a FLEET.toml listing [[recording]] log = ... config = ...
    Workers must see the recordings, the configurations, OUTDIR and the cache at the same paths.

    \b
    Exit status: the most severe over the fleet (4, 2, 1, 3, 0).
    Examples:
      ssmcheck fleet recordings/ -o fleet-out/
      ssmcheck fleet fleet.toml -o fleet-out/ --scheduler tcp://10.0.0.5:8786
    """
    from ..fleet.cache import default_cache_dir
    from ..fleet.fleet import audit_fleet
    from ..fleet.run import FleetOptions

    if scheduler and workers:
        raise UsageError("--scheduler and --workers exclude each other", where="fleet")
    if cache_dir is not None and no_cache:
        raise UsageError("--cache and --no-cache exclude each other", where="fleet")
    cache = None if no_cache else (cache_dir or default_cache_dir()).absolute()
    options = FleetOptions(outdir.absolute(), cache, not no_reports, window_s, task_timeout)
    argv = (
        ["ssmcheck", "fleet", *sys.argv[2:]]
        if sys.argv[1:2] == ["fleet"]
        else ["ssmcheck", "fleet", str(source)]
    )
    with _progress(not quiet and sys.stdout.isatty()) as progress:
        result = audit_fleet(
            source, options, scheduler=scheduler, workers=workers, command=argv, progress=progress
        )
    doc = result.document
    for r in doc["recordings"]:
        if r["error"]:
            click.echo(f"ssmcheck: error: {r['error']}", err=True)
    if not quiet:
        click.echo(_summary(doc, outdir))
    sys.exit(int(doc["exit_status"]))
