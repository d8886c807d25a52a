"""Running the audits of the LOG arguments of `verify` / `report`: one process, the window pool
of one log, or a process per log; input errors become failed results (exit 2)."""

from __future__ import annotations

import sys
from concurrent.futures import Executor, ProcessPoolExecutor
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from ..errors import SsmcheckError
from .render import expected_cycles, progress_context

if TYPE_CHECKING:
    from ..audit import RecordingResult


def rrd_path_for(base: Path | None, log: Path, several: bool) -> Path | None:
    """The recording path for one log: the given path, or <stem>-<log>.rrd with several logs."""
    if base is None:
        return None
    if not several:
        return base
    return base.with_name(f"{base.stem}-{log.stem}{base.suffix or '.rrd'}")


def audit_one(
    log: Path,
    config_path: Path,
    rrd: Path | None,
    cloud_every: int | None,
    max_points: int | None,
    show_progress: bool,
    jobs: int = 1,
    pool: Executor | None = None,
    peaks: bool = False,
) -> RecordingResult:
    """Audit one LOG (in this process or a worker); input errors become a failed result.

    jobs > 1: the log's cycles over that many worker processes (`pool`, from
    audit.window_pool, when started early) — window by window when it is one indexed MCAP
    file and there is no --rrd (the Rerun writer needs every cycle here, in order), else
    only the engine work.
    """
    from ..audit import AuditOptions, audit_recording, failed_result
    from ..config import load_config
    from ..robot import RobotModel

    cfg = load_config(config_path)
    model = RobotModel.from_config(cfg)
    sinks: list[Any] = []
    if rrd is not None:
        from ..rerun_rec import RerunSink

        sinks.append(RerunSink(rrd, cfg, model, cloud_every=cloud_every, max_points=max_points))
    if peaks:  # the report's evidence cards: the scene at each violation's peak
        from ..report.peaks import PeakSink

        sinks.append(PeakSink(model.segment_labels, model.joint_names))
    try:
        total = expected_cycles(log, cfg.topics.human_cloud) if show_progress else None
        with progress_context(show_progress, log.name, total) as progress:
            result = audit_recording(
                [log], cfg, model, sinks=sinks, progress=progress, options=AuditOptions(jobs=jobs), pool=pool
            )
        if result.error:
            click.echo(
                f"ssmcheck: error: {result.error} (the {result.n_cycles} cycles before it were verified)",
                err=True,
            )
        elif result.info.damage:
            click.echo(
                f"ssmcheck: error: input damaged: {result.info.damage[0]} "
                f"({len(result.info.damage)} problem(s); the readable part was verified)",
                err=True,
            )
        return result
    except SsmcheckError as exc:
        for sink in sinks:
            sink.abort()
        click.echo(f"ssmcheck: error: {exc.one_line()}", err=True)
        return failed_result([log], cfg, model, exc.one_line())
    except BaseException:
        for sink in sinks:
            sink.abort()
        raise


def run_audits(
    logs: list[Path],
    config: Path,
    rrd: Path | None,
    jobs: int,
    quiet: bool,
    cloud_every: int | None = None,
    max_points: int | None = None,
    peaks: bool = False,
) -> list[RecordingResult]:
    """Audit every LOG (in parallel with jobs > 1), in argument order (peaks: keep the scene
    at each violation's peak, for the report)."""
    if jobs > 1 and len(logs) == 1:
        from ..audit import window_pool

        with window_pool(config, jobs) as pool:  # workers load the model while this process does
            return _run_audits(logs, config, rrd, jobs, quiet, cloud_every, max_points, pool, peaks)
    return _run_audits(logs, config, rrd, jobs, quiet, cloud_every, max_points, None, peaks)


def _run_audits(
    logs: list[Path],
    config: Path,
    rrd: Path | None,
    jobs: int,
    quiet: bool,
    cloud_every: int | None,
    max_points: int | None,
    pool: Executor | None,
    peaks: bool = False,
) -> list[RecordingResult]:
    from ..config import load_config
    from ..robot import RobotModel

    RobotModel.from_config(load_config(config))  # config and model errors: exit 2 before any work
    several = len(logs) > 1
    show = not quiet and sys.stdout.isatty()
    inner_jobs = jobs if not several else 1  # one log: parallel over its cycles; several: over logs
    args = [
        (
            log,
            config,
            rrd_path_for(rrd, log, several),
            cloud_every,
            max_points,
            show and (jobs <= 1 or not several),
            inner_jobs,
            None,
            peaks,
        )
        for log in logs
    ]
    if jobs > 1 and several:
        with ProcessPoolExecutor(max_workers=min(jobs, len(logs))) as pool:
            return list(pool.map(audit_one, *zip(*args)))
    return [audit_one(*a[:7], pool=pool, peaks=peaks) for a in args]
