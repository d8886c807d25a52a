"""`audit_fleet`: discover, run on an executor, write fleet.json, index.html and the trends."""

from __future__ import annotations

import contextlib
import datetime as _dt
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import UsageError
from . import layout as _layout
from .discover import discover
from .executors import Executor, InProcess, open_executor
from .index import render_index
from .layout import Layout
from .outputs import dumps, fleet_document, write_atomic
from .run import FleetOptions, FleetRun, ProgressFn, run_fleet
from .trend import write_trends


@dataclass(frozen=True)
class FleetResult:
    """The fleet.json document written and the run behind it."""

    document: dict[str, Any]
    run: FleetRun


def check_outdir(outdir: Path, source: Path) -> None:
    """OUTDIR: new, empty, or a previous fleet OUTDIR (has fleet.json); never an input."""
    if outdir.exists() and not outdir.is_dir():
        raise UsageError("the output must be a directory", file=str(outdir))
    if outdir.resolve() == source.resolve() or (
        source.is_file() and source.resolve().parent == outdir.resolve()
    ):
        raise UsageError("the output directory is the input directory", file=str(outdir))
    if outdir.is_dir() and any(outdir.iterdir()) and not (outdir / _layout.FLEET_JSON).is_file():
        raise UsageError("the output directory is not empty and holds no fleet.json", file=str(outdir))


@contextlib.contextmanager
def _executor(given: Executor | None, scheduler: str | None, workers: int | None) -> Iterator[Executor]:
    if given is not None:
        yield given
        return
    with open_executor(scheduler, workers) as ex:
        yield ex


def audit_fleet(
    source: Path,
    options: FleetOptions,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    command: list[str] | None = None,
    progress: ProgressFn | None = None,
    executor: Executor | None = None,
) -> FleetResult:
    """Audit every recording of `source` (DIR or FLEET.toml) and write the fleet outputs.

    executor: a ready executor (tests: executors.Dask on a LocalCluster, or InProcess());
    None: a Client on `scheduler`, else a LocalCluster of `workers` processes.
    """
    check_outdir(options.outdir, source)
    exclude = [options.outdir] + ([options.cache_dir] if options.cache_dir else [])
    entries = discover(source, exclude=exclude)
    try:
        options.outdir.mkdir(parents=True, exist_ok=True)
        if options.cache_dir is not None:
            options.cache_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"cannot create the folder: {exc.strerror or exc}", file=str(exc.filename)) from None
    started = _dt.datetime.now(_dt.UTC)
    run = run_fleet(entries, options, lambda: _executor(executor, scheduler, workers), progress)
    layout = Layout(options.outdir)
    plain = fleet_document(layout, run, command or [], started, {})
    trends = write_trends(options.outdir / _layout.TRENDS, plain["recordings"])
    document = fleet_document(layout, run, command or [], started, trends)
    try:
        write_atomic(options.outdir / _layout.FLEET_JSON, dumps(document))
        write_atomic(options.outdir / _layout.INDEX_HTML, render_index(document))
    except OSError as exc:
        raise UsageError(
            f"cannot write the fleet outputs: {exc.strerror or exc}", file=str(options.outdir)
        ) from None
    return FleetResult(document, run)


__all__ = ["FleetOptions", "FleetResult", "InProcess", "audit_fleet", "check_outdir"]
