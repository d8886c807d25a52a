"""The --jobs driver: one long log audited window by window over a process pool.

The log is cut into windows of log time; a worker runs the whole pipeline (read, decode,
assemble, kinematics, engine, rows) for the cycles a single pass emits while reading its
window's messages, having read a margin before the window. With jobs = N there are N - 1
worker processes and this process audits the last window(s). The reader's state at each window
edge is digested by both neighbours: equal digests prove each window's cycles are the single
pass's (else that window is re-read with a longer margin, and if that fails too the log is
audited in one pass). Rows, gaps, counts and notes are merged here in window order, so the
outputs are byte-identical to jobs = 1.
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing
import sys
from collections.abc import Iterator, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..config import CellConfig
from ..errors import SsmcheckError
from ..logs.assembler import KEEP_NS
from ..logs.recording import Recording
from ..logs.windowing import Window, WindowReport, merge_windows, window_margin_ns
from .auditor import AuditOptions, CycleAuditor, ProgressFn
from .result import RecordingResult
from .rows import Row, RowStore, drop_sink_only, spill_columns
from .summarise import recording_result
from .timeline import open_timeline, recording_name

if TYPE_CHECKING:
    from ..robot import RobotModel

#: Default windows are at least this many margins of log time long.
MIN_WINDOW_MARGINS = 4
#: The last window, audited in this process, is this much longer than the workers' (relative)
#: so that all end together, by how the workers start (window_pool starts them with the pool):
#: a forked worker loads the model and kernel alongside this process and starts its window
#: first, since this process loads its kernel inside its window and hashes the log (measured
#: on the 60 s control-rate log: 0.2-0.3 s later at equal windows); a spawned one pays the
#: interpreter and the imports too.
MAIN_WINDOW_BONUS = {"fork": -0.05, "spawn": 0.08}
#: A single-pass log shorter than this [s] of log time, when its summary has no message counts,
#: is audited without an engine pool (pipeline.is_light).
SHORT_LOG_S = 60.0


@dataclass(frozen=True)
class WindowOutcome:
    """One audited window: its rows, the reader's WindowReport, the model and config hashes
    and the engine kernel used; or the one-line error that stopped it (then the rest is
    empty)."""

    rows: list[Row] = field(default_factory=list)
    report: WindowReport | None = None
    model_sha256: str = ""
    kernel: str = ""
    error: str | None = None
    config_sha256: str = ""
    #: the rows typed for the spill (rows.spill_columns) instead of `rows`, for a window of
    #: more than one block: sent back as arrays, not as a dict per row
    columns: dict[str, np.ndarray] | None = None

    def ran_with(self, cfg: CellConfig, model: RobotModel) -> bool:
        """True when the window was audited, without error, with this config and model (a
        worker that loaded its own may have read an edited file)."""
        return self.error is None and self.model_sha256 == model.sha256 and self.config_sha256 == cfg.sha256()


@dataclass
class _WorkerState:
    """A worker process's config and model, loaded once per configuration path."""

    loaded: dict[str, tuple[CellConfig, RobotModel]] = field(default_factory=dict)


_WORKER = _WorkerState()


def plan_windows(rec: Recording, cfg: CellConfig, options: AuditOptions) -> list[Window] | None:
    """Windows of log time [ns] for one recording, or None when it is read in one pass."""
    if options.jobs <= 1 or cfg.path is None or not rec.windowable():
        return None
    t0, t1 = rec.log_time_span()
    span = t1 - t0
    if options.window_s is not None:
        k = math.ceil(span / max(options.window_s * 1e9, 1.0))
        weights = [1.0] * k
    else:
        k = min(options.jobs, span // (MIN_WINDOW_MARGINS * window_margin_ns(cfg)))
        weights = [1.0] * (k - 1) + [1.0 + MAIN_WINDOW_BONUS[_start_method()]]
    if k < 2:
        return None
    total, edges, acc = sum(weights), [], 0.0
    for w in weights[:-1]:
        acc += w
        edges.append(t0 + int(span * acc / total))
    return [(None, edges[0]), *zip(edges[:-1], edges[1:]), (edges[-1], None)]


def is_short(rec: Recording) -> bool:
    """True for a windowable (summarised) log shorter than SHORT_LOG_S."""
    try:
        if not rec.windowable():
            return False
        t0, t1 = rec.log_time_span()
    except Exception:  # no summary to tell: not known to be short
        return False
    return (t1 - t0) < SHORT_LOG_S * 1e9


def _local_share(n_windows: int, jobs: int) -> int:
    """How many of the last windows this process audits itself (the pool has jobs - 1 workers)."""
    return max(1, n_windows // jobs)


def audit_windows(
    paths: Sequence[Path],
    rec: Recording,
    cfg: CellConfig,
    model: RobotModel,
    options: AuditOptions,
    progress: ProgressFn | None,
    given: Executor | None = None,
) -> RecordingResult | None:
    """The recording audited window by window in worker processes; None: use one pass."""
    windows = plan_windows(rec, cfg, options)
    if windows is None:
        return None
    log, config_path = str(paths[0]), str(cfg.path)
    with contextlib.ExitStack() as stack:
        pool = given if given is not None else stack.enter_context(window_pool(cfg.path, options.jobs))
        assert pool is not None
        local = _local_share(len(windows), options.jobs)
        futures = [pool.submit(window_job, log, config_path, options, w) for w in windows[:-local]]
        rec.hash_files()  # while the workers read
        mine = [audit_window(log, cfg, model, options, w) for w in windows[-local:]]
        outs = [f.result() for f in futures] + mine
        if not all(o.ran_with(cfg, model) for o in outs):
            return None
        longer = longer_margin_ns(cfg)
        for k in range(1, len(outs)):
            if not edges_agree(outs[k - 1], outs[k]):
                outs[k] = pool.submit(window_job, log, config_path, options, windows[k], longer).result()
                if not outs[k].ran_with(cfg, model) or not edges_agree(outs[k - 1], outs[k]):
                    return None
    return merge_outcomes(paths, rec, cfg, model, outs, progress)


def longer_margin_ns(cfg: CellConfig) -> int:
    """The margin [ns] a window is re-read with when its edge digests disagree: beyond the
    assembler's longest memory."""
    return KEEP_NS + 2 * window_margin_ns(cfg)


def edges_agree(before: WindowOutcome, after: WindowOutcome) -> bool:
    """The reader's state digested at the shared edge is the same on both sides."""
    assert before.report is not None and after.report is not None
    return after.report.start_state == before.report.end_state


def merge_outcomes(
    paths: Sequence[Path],
    rec: Recording,
    cfg: CellConfig,
    model: RobotModel,
    outs: list[WindowOutcome],
    progress: ProgressFn | None,
) -> RecordingResult | None:
    """The windows' rows and reports merged in window order (None when a window is damaged).

    Also the fleet's merge (its windows run as dask tasks): rows are renumbered beside them,
    never changed, since an in-process executor may hand the same outcome objects to several
    merges."""
    reports = [o.report for o in outs if o.report is not None]
    if any(r.damage for r in reports):
        return None
    table = RowStore()
    for o in outs:
        if o.columns is not None:
            table.add_columns(o.columns)
        for row in o.rows:
            table.add(row, cycle=len(table))
        if progress:
            progress(len(table), None)
    info = merge_windows(rec, reports)
    info.notes.append(f"engine kernel: {outs[0].kernel}")
    return recording_result(table, info, cfg, model, recording_name(paths))


def _start_method() -> str:
    """How window workers start: forked on Linux (they inherit the imported modules; window_pool
    forks them as the pool is made, before this process starts any thread of its own, such as
    a progress bar's), else spawned."""
    return "fork" if sys.platform.startswith("linux") else "spawn"


def _started() -> None:
    """A task that does nothing: submitted as the pool is made, so that its workers start then."""


def _window_worker_init(config_path: str | None) -> None:
    """Start of a window worker: load the config, model and kernel; skip teardown at the end.

    Skipping the interpreter's teardown (about 0.7 s per spawned worker) is safe: a worker's
    results are written synchronously to the pool's pipe before it exits, and it holds no open
    file.
    """
    import atexit
    import os

    atexit.register(os._exit, 0)
    _WORKER.loaded.clear()  # a forked worker loads its own, never what its parent held
    try:
        if config_path is not None:
            _worker_model(config_path)
        from ..criterion import _kernel

        _kernel.numba_kernel()
    except Exception:  # noqa: BLE001 - reported by the caller, which loads the same config
        pass


def _worker_model(config_path: str) -> tuple[CellConfig, RobotModel]:
    """The config and robot model of a worker process, loaded once per path."""
    if config_path not in _WORKER.loaded:
        from ..config import load_config
        from ..robot import RobotModel

        cfg = load_config(config_path)
        _WORKER.loaded[config_path] = (cfg, RobotModel.from_config(cfg))
    return _WORKER.loaded[config_path]


def window_job(
    log: str, config_path: str, options: AuditOptions, window: Window, margin_ns: int | None = None
) -> WindowOutcome:
    """Worker: audit one window of a log (config and model loaded here, once per process)."""
    try:
        cfg, model = _worker_model(config_path)
    except SsmcheckError as exc:
        return WindowOutcome(error=exc.one_line())
    return audit_window(log, cfg, model, options, window, margin_ns)


def audit_window(
    log: str,
    cfg: CellConfig,
    model: RobotModel,
    options: AuditOptions,
    window: Window,
    margin_ns: int | None = None,
) -> WindowOutcome:
    """One window of a log audited here: its rows, its WindowReport, the model hash, the kernel."""
    from ..criterion import _kernel

    try:
        rec = open_timeline([Path(log)], cfg, model, window=window, margin_ns=margin_ns)
        serial = AuditOptions(cull=options.cull, batch=options.batch)
        auditor = CycleAuditor(cfg, model, rec.info, recording_name([Path(log)]), serial, None)
        rows = [drop_sink_only(audited.row) for audited in auditor.run(rec.cycles())]
    except SsmcheckError as exc:  # the one-pass audit reports it exactly
        return WindowOutcome(error=exc.one_line())
    columns = None
    if len(rows) > RowStore.ROW_BLOCK:  # typed here, in the worker, and sent as arrays
        columns, rows = spill_columns(rows), []
    return WindowOutcome(
        rows,
        rec.window_report,
        model.sha256,
        _kernel.active_kernel(),
        config_sha256=cfg.sha256(),
        columns=columns,
    )


@contextlib.contextmanager
def window_pool(config_path: Path | str | None, jobs: int) -> Iterator[Executor | None]:
    """A pool of jobs - 1 window workers (None for jobs <= 1), started now; this process is
    the last worker (see audit_windows). Each worker loads the configuration, the robot model
    and the engine kernel as it starts (a bad configuration is left for the caller to report),
    so that work overlaps with the caller's own preparation. Pass it to audit_recording(pool=...).
    """
    if jobs <= 1:
        yield None
        return
    ctx = multiprocessing.get_context(_start_method())
    with ProcessPoolExecutor(
        max_workers=jobs - 1,
        mp_context=ctx,
        initializer=_window_worker_init,
        initargs=(None if config_path is None else str(config_path),),
    ) as pool:
        # the pool would start its workers at the first task; start them now, while they can
        # load the model alongside this process (and, forked, before it runs other threads)
        pool.submit(_started)
        yield pool
