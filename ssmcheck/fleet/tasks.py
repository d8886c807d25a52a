"""The work a Dask worker does for the fleet (plain functions of picklable arguments).

Per recording: `prepare` computes the cache key; on a valid cache entry it only copies the
outputs into OUTDIR; else it audits in one pass, or returns a WindowPlan for a long log whose
windows (`window_task`) are merged by `windows_task`. `finish` writes the verdict, the report
and the Parquet partition of one recording (staged, then moved into place) and stores the
cache entry. Every task returns an Outcome: input errors become exit 2 naming the file, a bug
exit 4 with the traceback in a file; an exception never escapes (the fleet goes on).
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import tempfile
import threading
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import SsmcheckError
from . import audit_api as api
from . import cache
from .discover import FleetEntry
from .layout import Layout

#: AuditOptions for window planning: jobs only switches windowing on (see plan_windows).
_PLAN_JOBS = 2
_LOCAL = threading.local()
#: matplotlib's Agg state and the report writer are not known to be thread-safe.
_REPORT_LOCK = threading.Lock()


@dataclass(frozen=True)
class Job:
    """One recording's work. window_s: log time [s] per window (None: never split);
    run_token: unique per fleet run (a worker's model cache lives for one run only)."""

    entry: FleetEntry
    layout: Layout
    cache_dir: Path | None
    reports: bool
    window_s: float | None
    run_token: str


@dataclass(frozen=True)
class Outcome:
    """What the client needs of one recording. summary: the deterministic fleet.json fields;
    cached: reused from the cache; seconds, host: timing and host (fleet.json `run` only)."""

    rid: str
    exit_status: int
    summary: dict[str, Any]
    message: str | None = None
    cached: bool = False
    seconds: float = 0.0
    host: str = ""
    n_cycles: int = 0
    windows: int = 0


@dataclass(frozen=True)
class WindowPlan:
    """A long log to audit window by window; key: its cache key (None: no cache)."""

    job: Job
    key: str | None
    windows: list[Any] = field(default_factory=list)


def _cell(job: Job) -> tuple[Any, Any]:
    """The job's (CellConfig, RobotModel), loaded once per run and thread of this worker."""
    cells = getattr(_LOCAL, "cells", None)
    if cells is None or getattr(_LOCAL, "token", None) != job.run_token:
        cells = _LOCAL.cells = {}
        _LOCAL.token = job.run_token
    path = str(job.entry.config)
    if path not in cells:
        cfg = api.load_config(path)
        cells[path] = (cfg, api.RobotModel.from_config(cfg))
    return cells[path]


def key_of(job: Job, cfg: Any, model: Any) -> str:
    """The cache key of one recording (hashes every file the audit reads)."""
    log = job.entry.log
    _, files = api.resolve_log([log])
    extra = [log / "metadata.yaml"] if log.is_dir() and (log / "metadata.yaml").is_file() else []
    return cache.cache_key(
        {
            "log": str(log),
            "files": [[str(f), api.sha256_file(f)] for f in [*extra, *files]],
            "config_path": str(job.entry.config),
            "config_sha256": cfg.sha256(),
            "model_sha256": model.sha256,
            "ssmcheck": api.SSMCHECK_VERSION,
            "dependencies": api.dependency_versions(),
            "rule": api.rule_identity(),
            "reports": job.reports,
        }
    )


def prepare(job: Job) -> Outcome | WindowPlan:
    """Cache hit: outputs restored. Short log: audited here. Long log: its WindowPlan."""
    started = time.perf_counter()
    try:
        if job.entry.problem:
            return _failure(job, 2, job.entry.problem, started)
        cfg, model = _cell(job)
        key = key_of(job, cfg, model) if job.cache_dir is not None else None
        if key is not None and job.cache_dir is not None:
            hit = cache.lookup(job.cache_dir, key)
            if hit is not None:
                return _restore(job, hit, started)
        windows = _plan(job, cfg, model)
        if windows:
            return WindowPlan(job, key, windows)
        return finish(job, key, _one_pass(job.entry.log, cfg, model), started)
    except SsmcheckError as exc:
        return _failure(job, 2, exc.one_line(), started)
    except Exception:  # noqa: BLE001 - a bug: exit 4 with its traceback, the fleet goes on
        return _internal(job, started)


def from_cache(job: Job) -> Outcome | None:
    """The recording restored from the cache when it holds a valid entry (else None; also
    when this process cannot read the files: the workers will)."""
    if job.entry.problem or job.cache_dir is None:
        return None
    started = time.perf_counter()
    try:
        cfg, model = _cell(job)
        hit = cache.lookup(job.cache_dir, key_of(job, cfg, model))
        return _restore(job, hit, started) if hit is not None else None
    except Exception:  # noqa: BLE001 - unreadable here, bad config...: the worker reports it
        return None


def _plan(job: Job, cfg: Any, model: Any) -> list[Any] | None:
    if job.window_s is None:
        return None
    rec = api.open_log(job.entry.log, cfg, model)
    return api.plan_windows(rec, cfg, api.AuditOptions(jobs=_PLAN_JOBS, window_s=job.window_s))


def _one_pass(log: Path, cfg: Any, model: Any) -> Any:
    """As `verify LOG` (jobs 1): an input error mid-way is a failed result naming it."""
    try:
        return api.audit_recording([log], cfg, model)
    except SsmcheckError as exc:
        return api.failed_result([log], cfg, model, exc.one_line())


def window_task(job: Job, window: Any) -> api.WindowOutcome:
    """One window of a long log audited on this worker (audit_window's output)."""
    try:
        cfg, model = _cell(job)
        return api.audit_window(str(job.entry.log), cfg, model, api.AuditOptions(), window)
    except SsmcheckError as exc:
        return api.WindowOutcome(error=exc.one_line())
    except Exception as exc:  # noqa: BLE001 - the merge falls back to one pass, which reports it
        return api.WindowOutcome(error=f"{exc.__class__.__name__}: {exc}")


def windows_task(plan: WindowPlan, *outs: api.WindowOutcome) -> Outcome:
    """Merge a long log's windows (falling back to one pass, as verify --jobs does)."""
    started = time.perf_counter()
    job = plan.job
    try:
        cfg, model = _cell(job)
        result = api.windows_result(job.entry.log, cfg, model, api.AuditOptions(), plan.windows, list(outs))
        windows = len(plan.windows) if result is not None else 0
        if result is None:
            result = _one_pass(job.entry.log, cfg, model)
        return finish(job, plan.key, result, started, windows)
    except SsmcheckError as exc:
        return _failure(job, 2, exc.one_line(), started)
    except Exception:  # noqa: BLE001
        return _internal(job, started)


def finish(job: Job, key: str | None, result: Any, started: float, windows: int = 0) -> Outcome:
    """Write one recording's outputs (staged, cached, moved into place); its Outcome.

    windows: how many windows the result was merged from (0: one pass)."""
    layout, rid = job.layout, job.entry.rid
    if not layout.staging_dir(job.run_token).is_dir():
        return _failure(
            job, 2, f"{job.entry.log}: the fleet run ended before this task", started, clear=False
        )
    staged = Path(tempfile.mkdtemp(prefix=f".{rid}-", dir=layout.staging_dir(job.run_token)))
    try:
        verdict = api.build_verdict([result], command=None)
        (staged / "verdict.json").write_text(api.dumps(verdict), encoding="utf-8")
        if result.n_cycles:  # streamed from the result's spill when it has one (issue 17)
            api.write_cycles(staged / "cycles.parquet", [result])
        if job.reports:
            with _REPORT_LOCK:
                api.write_report(staged / "report", [result], verdict)
        summary = summarize(verdict["recordings"][0])
        (staged / "summary.json").write_text(json.dumps(summary, sort_keys=True), encoding="utf-8")
        if key is not None and job.cache_dir is not None:
            cache.store(job.cache_dir, key, staged)
        layout.place(rid, staged)
    finally:
        shutil.rmtree(staged, ignore_errors=True)
    return _outcome(job, summary, started, cached=False, windows=windows)


def _restore(job: Job, entry: Path, started: float) -> Outcome:
    if not job.layout.staging_dir(job.run_token).is_dir():
        return _failure(
            job, 2, f"{job.entry.log}: the fleet run ended before this task", started, clear=False
        )
    staged = Path(tempfile.mkdtemp(prefix=f".{job.entry.rid}-", dir=job.layout.staging_dir(job.run_token)))
    try:
        cache.restore(entry, staged)
        summary = json.loads((staged / "summary.json").read_text(encoding="utf-8"))
        job.layout.place(job.entry.rid, staged)
    finally:
        shutil.rmtree(staged, ignore_errors=True)
    return _outcome(job, summary, started, cached=True)


def summarize(rec: dict[str, Any]) -> dict[str, Any]:
    """The fleet.json fields of one recording verdict (deterministic: no time, no host)."""
    worst = rec.get("worst_cycle") or {}
    return {
        "name": rec["name"],
        "files": [{"path": f["path"], "sha256": f["sha256"]} for f in rec["files"]],
        "config_sha256": rec["config_sha256"],
        "model_sha256": rec["model"]["sha256"],
        "exit_status": int(rec["exit_status"]),
        "verdict": rec["verdict"],
        "counts": rec["counts"],
        "worst_utilisation": worst.get("utilisation"),
        "worst_segment": worst.get("segment") or None,
        "first_stamp_ns": rec["first_stamp_ns"],
        "last_stamp_ns": rec["last_stamp_ns"],
        "violation_intervals": len(rec["violations"]),
        "unverifiable_intervals": len(rec["unverifiable"]),
        "error": rec["error"] or (rec["damage"][0] if rec["damage"] else None),
    }


def _outcome(job: Job, summary: dict[str, Any], started: float, cached: bool, windows: int = 0) -> Outcome:
    status = int(summary["exit_status"])
    return Outcome(
        rid=job.entry.rid,
        exit_status=status,
        summary=summary,
        message=f"{job.entry.log}: {summary['error']}" if summary.get("error") else None,
        cached=cached,
        seconds=time.perf_counter() - started,
        host=socket.gethostname(),
        n_cycles=int(summary["counts"]["cycles"]),
        windows=windows,
    )


def _failure(job: Job, status: int, message: str, started: float, clear: bool = True) -> Outcome:
    """A recording with no verdict (no cell, bad configuration, unreadable, a bug)."""
    if clear:
        job.layout.clear(job.entry.rid)
    return Outcome(
        rid=job.entry.rid,
        exit_status=status,
        summary={"exit_status": status, "error": message},
        message=message,
        seconds=time.perf_counter() - started,
        host=socket.gethostname(),
    )


def _internal(job: Job, started: float) -> Outcome:
    """Exit 4: the traceback goes to OUTDIR/recordings/<id>/traceback.txt, named in the message."""
    if not job.layout.staging_dir(job.run_token).is_dir():  # the run is over: write nothing
        return _failure(job, 4, f"{job.entry.log}: internal error after the run ended", started, clear=False)
    job.layout.clear(job.entry.rid)
    path = job.layout.traceback_path(job.entry.rid)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(traceback.format_exc(), encoding="utf-8")
        where = f"traceback in {path}"
    except OSError:
        where = "traceback: " + " | ".join(traceback.format_exc().splitlines()[-3:])
    return _failure(job, 4, f"{job.entry.log}: internal error, please report ({where})", started, clear=False)


def probe(paths: list[str], writable: list[str]) -> dict[str, list[str]]:
    """Run on each worker: which paths it cannot read, which folders it cannot write."""
    unreadable = [p for p in paths if not os.access(p, os.R_OK)]
    unwritable = []
    for folder in writable:
        try:
            Path(folder).mkdir(parents=True, exist_ok=True)
            with tempfile.NamedTemporaryFile(dir=folder, prefix=".probe-"):
                pass
        except OSError:
            unwritable.append(folder)
    return {"unreadable": unreadable, "unwritable": unwritable, "host": [socket.gethostname()]}
