"""The client side of a fleet run: check the workers see the files, submit, collect.

Work is split per recording (`tasks.prepare`) and, for a log longer than two windows, per
time window (`tasks.window_task`, merged by `tasks.windows_task`). Nothing waits forever: when
no task finishes for `task_timeout` seconds, the unfinished recordings are reported (exit 2)
and their tasks cancelled.
"""

from __future__ import annotations

import contextlib
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from contextlib import AbstractContextManager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ..errors import UsageError
from . import tasks
from .discover import FleetEntry
from .executors import Executor
from .layout import Layout
from .tasks import Job, Outcome, WindowPlan

#: Seconds a worker has to answer the shared-filesystem probe.
PROBE_TIMEOUT_S = 60.0


@dataclass(frozen=True)
class FleetOptions:
    """outdir: OUTDIR; cache_dir: None = no cache; reports: write each recording's HTML
    report; window_s: log time [s] per window of a long log (None: never split);
    task_timeout: seconds without any finished task before the rest is reported."""

    outdir: Path
    cache_dir: Path | None
    reports: bool = True
    window_s: float | None = 300.0
    task_timeout: float = 3600.0


@dataclass(frozen=True)
class FleetProgress:
    """For the progress bar: recordings done of total, cycles audited so far."""

    done: int
    total: int
    cycles: int


@dataclass
class FleetRun:
    """Every recording's Outcome (in fleet order) and how the run went."""

    entries: list[FleetEntry]
    outcomes: list[Outcome]
    executor: dict[str, Any]
    hosts: list[str] = field(default_factory=list)
    seconds: float = 0.0


ProgressFn = Callable[[FleetProgress], None]


def run_fleet(
    entries: Sequence[FleetEntry],
    options: FleetOptions,
    executor: Executor | Callable[[], AbstractContextManager[Executor]],
    progress: ProgressFn | None = None,
) -> FleetRun:
    """Audit every entry; outputs land in options.outdir (see layout).

    With a cache, this process first restores what the cache holds (it can read the files:
    else the workers do it), so an unchanged re-run starts no worker at all. executor: a
    ready Executor, or a factory of one (opened only when something is left to audit).
    """
    started = time.perf_counter()
    layout = Layout(options.outdir)
    layout.prune({e.rid for e in entries})
    token = uuid.uuid4().hex
    layout.open_staging(token)
    jobs = [Job(e, layout, options.cache_dir, options.reports, options.window_s, token) for e in entries]
    done: dict[str, Outcome] = {}
    for job in jobs:
        if (hit := tasks.from_cache(job)) is not None:
            done[hit.rid] = hit
            if progress is not None:
                progress(FleetProgress(len(done), len(jobs), sum(o.n_cycles for o in done.values())))
    rest = [j for j in jobs if j.entry.rid not in done]
    described: dict[str, Any] = {"executor": "cache-only", "workers": 0, "scheduler": None}
    hosts: list[str] = []
    if rest:
        with _opened(executor) as ex:
            hosts, blocked = check_workers(ex, [j.entry for j in rest], options)
            rest = [_blocked(j, blocked[j.entry.rid]) if j.entry.rid in blocked else j for j in rest]
            done.update(_Collector(ex, rest, token, options.task_timeout, progress, done).run())
            described = ex.describe()
    layout.prune({e.rid for e in entries})  # removes the staging folder
    outcomes = [done[e.rid] for e in entries]
    return FleetRun(list(entries), outcomes, described, hosts, time.perf_counter() - started)


def _blocked(job: Job, why: str) -> Job:
    e = job.entry
    return replace(job, entry=FleetEntry(e.rid, e.log, e.config, e.cell, why), cache_dir=None)


@contextlib.contextmanager
def _opened(executor: Executor | Callable[[], AbstractContextManager[Executor]]) -> Iterator[Executor]:
    if hasattr(executor, "submit"):
        yield executor  # type: ignore[misc]
        return
    with executor() as ex:  # type: ignore[operator]
        yield ex


def check_workers(
    executor: Executor, entries: Sequence[FleetEntry], options: FleetOptions
) -> tuple[list[str], dict[str, str]]:
    """Every worker must read every log and config and write OUTDIR (and the cache).

    Returns the workers' host names and, per recording id, why it cannot be audited (a file a
    worker cannot read). A worker that cannot write OUTDIR is a usage error.
    """
    paths = sorted(
        {str(e.log) for e in entries if e.problem is None} | {str(e.config) for e in entries if e.config}
    )
    writable = [str(options.outdir)] + ([str(options.cache_dir)] if options.cache_dir else [])
    futures = {w: executor.on_worker(w, tasks.probe, paths, writable) for w in executor.workers()}
    deadline = time.monotonic() + PROBE_TIMEOUT_S
    unreadable: dict[str, str] = {}
    hosts: set[str] = set()
    for worker, future in futures.items():
        remaining = max(0.0, deadline - time.monotonic())
        done, _ = _wait_all(executor, {future}, remaining)
        if not done:
            raise UsageError(f"worker {worker} did not answer within {PROBE_TIMEOUT_S:g} s", where="fleet")
        report = future.result()
        hosts.update(report["host"])
        if report["unwritable"]:
            raise UsageError(
                f"worker {worker} cannot write here (workers need a shared filesystem)",
                file=report["unwritable"][0],
            )
        for p in report["unreadable"]:
            unreadable.setdefault(p, worker)
    blocked = {}
    for e in entries:
        for p in (str(e.log), str(e.config)):
            if p in unreadable:
                blocked[e.rid] = (
                    f"{p}: not readable from worker {unreadable[p]} "
                    "(every worker must see the recordings at the same path: shared filesystem)"
                )
                break
    return sorted(hosts), blocked


def _wait_all(executor: Executor, futures: set[Any], timeout: float) -> tuple[set[Any], set[Any]]:
    done: set[Any] = set()
    pending = set(futures)
    deadline = time.monotonic() + timeout
    while pending:
        got, pending = executor.wait_first(pending, max(0.0, deadline - time.monotonic()))
        if not got:
            break
        done |= got
    return done, pending


class _Collector:
    """Submits the jobs, follows window plans, gathers Outcomes, reports progress (counting
    the recordings already `done` before it started)."""

    def __init__(
        self,
        executor: Executor,
        jobs: list[Job],
        token: str,
        timeout: float,
        progress: ProgressFn | None,
        done: dict[str, Outcome],
    ) -> None:
        self.executor, self.jobs, self.token, self.timeout = executor, jobs, token, timeout
        self.progress = progress
        self.owner: dict[Any, Job] = {}
        self.outcomes: dict[str, Outcome] = {}
        self.before = len(done)
        self.cycles = sum(o.n_cycles for o in done.values())

    def run(self) -> dict[str, Outcome]:
        for job in self.jobs:
            self._submit(job, tasks.prepare, job, name="prepare")
        self._report()
        pending = set(self.owner)
        while pending:
            done, pending = self.executor.wait_first(pending, self.timeout)
            if not done:
                self._timed_out(pending)
                break
            for future in done:
                pending |= self._collect(future)
            self._report()
        return self.outcomes

    def _submit(self, job: Job, fn: Callable[..., Any], *args: Any, name: str) -> Any:
        key = f"fleet-{name}-{job.entry.rid}-{self.token[:12]}-{len(self.owner)}"
        future = self.executor.submit(fn, *args, key=key)
        self.owner[future] = job
        return future

    def _collect(self, future: Any) -> set[Any]:
        """Record a finished task; a WindowPlan becomes its window tasks and their merge."""
        job = self.owner[future]
        try:
            value = future.result()
        except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker: the workers died repeatedly
            message = _lost(job, exc)
            self._record(tasks.Outcome(job.entry.rid, 4, {"exit_status": 4, "error": message}, message))
            return set()
        if isinstance(value, WindowPlan):
            parts = [self._submit(job, tasks.window_task, job, w, name="window") for w in value.windows]
            return {self._submit(job, tasks.windows_task, value, *parts, name="merge")}
        if isinstance(value, Outcome):
            self._record(value)
        return set()

    def _record(self, outcome: Outcome) -> None:
        self.outcomes[outcome.rid] = outcome
        self.cycles += outcome.n_cycles

    def _timed_out(self, pending: set[Any]) -> None:
        for future in pending:
            job = self.owner[future]
            cancel = getattr(future, "cancel", None)
            if cancel is not None:
                cancel()
            if job.entry.rid not in self.outcomes:
                message = (
                    f"{job.entry.log}: no result from the workers within {self.timeout:g} s "
                    "(a worker may not reach the file, or is stuck)"
                )
                self._record(tasks.Outcome(job.entry.rid, 2, {"exit_status": 2, "error": message}, message))

    def _report(self) -> None:
        if self.progress is not None:
            total = self.before + len(self.jobs)
            self.progress(FleetProgress(self.before + len(self.outcomes), total, self.cycles))


def _lost(job: Job, exc: BaseException) -> str:
    return (
        f"{job.entry.log}: internal error, please report (the task failed on every worker: "
        f"{exc.__class__.__name__}: {' '.join(str(exc).split())[:300]})"
    )
