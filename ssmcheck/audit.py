"""The audit core: cycles -> per-cycle results -> a RecordingResult (verdict data).

For every cycle the robot state is computed (batched), the checked velocities go through the
engine, and a row of CYCLE_COLUMNS is produced. Violation and unverifiable intervals, counts
and the exit status follow (CONTRACT §1, §4, §5). Nothing here prints or exits.
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing
import re
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .audit_types import (
    CYCLE_COLUMNS,
    CycleSink,
    RecordingResult,
    UnverifiableInterval,
    ViolationInterval,
)
from .config import CellConfig
from .criterion import HumanPoints, evaluate_cycle
from .criterion.engine import delta_from_utilisation
from .criterion.terms import NonRigidSegmentError
from .criterion.types import CycleEvaluation, RobotState
from .errors import SsmcheckError
from .logs import open_recording
from .logs.assembler import KEEP_NS
from .logs.recording import Recording, Window, WindowReport, merge_windows, window_margin_ns
from .logs.types import Cycle, RecordingInfo

#: A cycle is a violation when its utilisation exceeds 1 by more than this (CONTRACT §4).
VIOLATION_TOLERANCE = 1e-9
#: r is only defined for cycles with the tool within this distance of the human [m].
R_MAX_DISTANCE = 0.4
#: Cycles whose robot state is computed in one batch.
BATCH = 32


ProgressFn = Callable[[int, int | None], None]


@dataclass(frozen=True)
class AuditOptions:
    """Frozen audit options: culling on/off (results identical), batch size, parallelism.

    jobs: worker processes. window_s: log time [s] per window when one log is split over the
    workers (None: the log's span over 2 * jobs windows of at least MIN_WINDOW_MARGINS margins).
    """

    cull: bool = True
    batch: int = BATCH
    jobs: int = 1
    window_s: float | None = None


def is_violation(utilisation: float) -> bool:
    """CONTRACT §4: utilisation > 1 + 1e-9 (inf included)."""
    return bool(utilisation > 1.0 + VIOLATION_TOLERANCE)


def exit_status(damaged: bool, violations: int, unverifiable: int) -> int:
    """2 damaged, then 1 violations, then 3 unverifiable, else 0."""
    if damaged:
        return 2
    if violations:
        return 1
    if unverifiable:
        return 3
    return 0


def recording_name(paths: Sequence[Path]) -> str:
    """The `log` column value: the file name, or the bag directory's name."""
    p = Path(paths[0])
    return p.name


def audit_recording(
    paths: Sequence[Path] | Path,
    cfg: CellConfig,
    model: Any,
    *,
    sinks: Sequence[CycleSink] = (),
    progress: ProgressFn | None = None,
    options: AuditOptions = AuditOptions(),
    pool: Any = None,
) -> RecordingResult:
    """Audit one recording (one .mcap file or one bag directory) against the cell.

    With options.jobs > 1 and no sinks, one undamaged indexed MCAP file is audited window by
    window in worker processes (byte-identical results; see _audit_windows); otherwise, and
    always with sinks (they need every cycle here, in order), in one pass with the engine
    work in a pool. pool: a pool from window_pool() to use for either (started early, its
    workers load the model while this process prepares); None: one is made here.
    """
    if isinstance(paths, (str, Path)):
        paths = [Path(paths)]
    paths = [Path(p) for p in paths]
    rec = open_recording(
        paths,
        cfg,
        model.joint_names,
        model.continuous,
        base_frame=getattr(model, "base_frame", None),
        hash_files=False,
    )
    if options.jobs > 1 and not sinks:  # sinks need every cycle here, in order: one pass
        result = _audit_windows(paths, rec, cfg, model, options, progress, pool)
        if result is not None:
            return result
    rec.hash_files()
    jobs = options.jobs if (sinks or not _short(rec)) else 1  # a short log: workers cost more than they save
    with _pool(jobs, pool) as pool:
        auditor = _CycleAuditor(cfg, model, rec.info, recording_name(paths), options, pool)
        table = _RowStore()
        total = _expected_cycles(rec.info, cfg)
        error = None
        try:
            for cycle, row, state in auditor.run(rec.cycles()):
                for sink in sinks:
                    sink.add(cycle, row, state)
                table.add(row)
                if progress:
                    progress(len(table), total)
        except SsmcheckError as exc:  # bad input mid-log: keep what was verified before it
            error = exc.one_line()
    from .criterion import _kernel

    rec.info.notes.append(f"engine kernel: {_kernel.active_kernel()}")
    result = _result(table.rows(), rec.info, cfg, model, auditor.name)
    if error is not None:
        result.error, result.exit_status = error, 2
    for sink in sinks:
        sink.close(result)
    return result


# ---------------------------------------------------------------------------- windows
#
# One long log over several processes: the log is cut into windows of log time; a worker runs
# the whole pipeline (read, decode, assemble, kinematics, engine, rows) for the cycles a single
# pass emits while reading its window's messages, having read a margin before the window. With
# jobs = N there are N - 1 worker processes and this process audits the last window(s). The
# reader's state at each window edge is digested by both neighbours: equal digests prove each
# window's cycles are the single pass's (else that window is re-read with a longer margin, and
# if that fails too the log is audited in one pass). Rows, gaps, counts and notes are merged
# here in window order, so the outputs are byte-identical to jobs = 1.

#: Default windows are at least this many margins of log time long.
MIN_WINDOW_MARGINS = 4
#: The last window, audited in this process (model and imports ready, no process start), is
#: this much longer than the workers' (relative) so that all end together.
MAIN_WINDOW_BONUS = 0.08
_WORKER: dict[str, tuple[CellConfig, Any]] = {}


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
        weights = [1.0] * (k - 1) + [1.0 + MAIN_WINDOW_BONUS]
    if k < 2:
        return None
    total, edges, acc = sum(weights), [], 0.0
    for w in weights[:-1]:
        acc += w
        edges.append(t0 + int(span * acc / total))
    return [(None, edges[0]), *zip(edges[:-1], edges[1:]), (edges[-1], None)]


#: A single-pass log shorter than this [s] of log time is audited without an engine pool.
SHORT_LOG_S = 60.0


def _short(rec: Recording) -> bool:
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


def _audit_windows(
    paths: Sequence[Path],
    rec: Recording,
    cfg: CellConfig,
    model: Any,
    options: AuditOptions,
    progress: ProgressFn | None,
    given: Any = None,
) -> RecordingResult | None:
    """The recording audited window by window in worker processes; None: use one pass."""
    windows = plan_windows(rec, cfg, options)
    if windows is None:
        return None
    job = (str(paths[0]), str(cfg.path), options)
    with contextlib.ExitStack() as stack:
        pool = given if given is not None else stack.enter_context(window_pool(cfg.path, options.jobs))
        local = _local_share(len(windows), options.jobs)
        futures = [pool.submit(window_job, *job, w) for w in windows[:-local]]
        rec.hash_files()  # while the workers read
        mine = [audit_window(str(paths[0]), cfg, model, options, w) for w in windows[-local:]]
        outs = [f.result() for f in futures] + mine
        if any(o.get("error") or o["model_sha256"] != model.sha256 for o in outs):
            return None
        longer = KEEP_NS + 2 * window_margin_ns(cfg)  # beyond the assembler's longest memory
        for k in range(1, len(outs)):
            if outs[k]["report"].start_state != outs[k - 1]["report"].end_state:
                outs[k] = pool.submit(window_job, *job, windows[k], longer).result()
                if outs[k].get("error") or outs[k]["report"].start_state != outs[k - 1]["report"].end_state:
                    return None
    reports: list[WindowReport] = [o["report"] for o in outs]
    if any(r.damage for r in reports):
        return None
    table = _RowStore()
    for o in outs:
        for row in o["rows"]:
            row["cycle"] = len(table)
            table.add(row)
        if progress:
            progress(len(table), None)
    info = merge_windows(rec, reports)
    info.notes.append(f"engine kernel: {outs[0]['kernel']}")
    return _result(table.rows(), info, cfg, model, recording_name(paths))


def _window_worker_init(config_path: str | None) -> None:
    """Start of a window worker: load the config, model and kernel; skip teardown at the end.

    Skipping the interpreter's teardown (about 0.7 s per worker) is safe: a worker's results
    are written synchronously to the pool's pipe before it exits, and it holds no open file.
    """
    import atexit
    import os

    atexit.register(os._exit, 0)
    try:
        _worker_model(config_path)
        from .criterion import _kernel

        _kernel.numba_kernel()
    except Exception:  # noqa: BLE001 - reported by the caller, which loads the same config
        pass


def _worker_model(config_path: str | None) -> tuple[CellConfig, Any]:
    """The config and robot model of a worker process, loaded once per path."""
    if config_path not in _WORKER:
        from .config import load_config
        from .robot import RobotModel

        cfg = load_config(config_path)  # type: ignore[arg-type]
        _WORKER[config_path] = (cfg, RobotModel.from_config(cfg))  # type: ignore[index]
    return _WORKER[config_path]  # type: ignore[index]


def window_job(
    log: str, config_path: str, options: AuditOptions, window: Window, margin_ns: int | None = None
) -> dict[str, Any]:
    """Worker: audit one window of a log (config and model loaded here, once per process)."""
    try:
        cfg, model = _worker_model(config_path)
    except SsmcheckError as exc:
        return {"error": exc.one_line()}
    return audit_window(log, cfg, model, options, window, margin_ns)


def audit_window(
    log: str, cfg: CellConfig, model: Any, options: AuditOptions, window: Window, margin_ns: int | None = None
) -> dict[str, Any]:
    """One window of a log audited here: its rows, its WindowReport, the model hash, the kernel."""
    from .criterion import _kernel

    try:
        rec = open_recording(
            [Path(log)],
            cfg,
            model.joint_names,
            model.continuous,
            base_frame=getattr(model, "base_frame", None),
            window=window,
            margin_ns=margin_ns,
            hash_files=False,
        )
        auditor = _CycleAuditor(
            cfg,
            model,
            rec.info,
            recording_name([Path(log)]),
            AuditOptions(cull=options.cull, batch=options.batch),
            None,
        )
        rows = []
        for _, row, _ in auditor.run(rec.cycles()):
            row.pop("binding_link_xyz", None)
            row.pop("binding_point_xyz", None)
            rows.append(row)
    except SsmcheckError as exc:  # the one-pass audit reports it exactly
        return {"error": exc.one_line()}
    return {
        "rows": rows,
        "report": rec.window_report,
        "model_sha256": model.sha256,
        "kernel": _kernel.active_kernel(),
    }


class _RowStore:
    """Result rows kept compactly: every ROW_BLOCK rows become a small DataFrame block.

    Keeps the audit's memory close to the size of the final table (a few numbers per cycle),
    not one Python dict per cycle.
    """

    ROW_BLOCK = 4096

    def __init__(self) -> None:
        self.blocks: list[pd.DataFrame] = []
        self.pending: list[dict[str, Any]] = []
        self.n = 0

    def __len__(self) -> int:
        return self.n

    def add(self, row: dict[str, Any]) -> None:
        row.pop("binding_link_xyz", None)
        row.pop("binding_point_xyz", None)
        self.pending.append(row)
        self.n += 1
        if len(self.pending) >= self.ROW_BLOCK:
            self.blocks.append(_frame(self.pending))
            self.pending = []

    def rows(self) -> pd.DataFrame:
        if self.pending or not self.blocks:
            self.blocks.append(_frame(self.pending))
            self.pending = []
        return pd.concat(self.blocks, ignore_index=True) if len(self.blocks) > 1 else self.blocks[0]


EXTRA_COLUMNS = ("binding_velocity", "binding_point")


def _frame(rows: list[dict[str, Any]]) -> pd.DataFrame:
    columns = list(CYCLE_COLUMNS) + list(EXTRA_COLUMNS)
    return pd.DataFrame([{k: r.get(k) for k in columns} for r in rows], columns=columns)


@contextlib.contextmanager
def _pool(jobs: int, given: Any = None) -> Iterator[Any]:
    """A process pool for the engine work when jobs > 1 (engine only: numpy, no pinocchio)."""
    if jobs <= 1:
        yield None
        return
    if given is not None:
        yield given
        return
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
        yield pool


@contextlib.contextmanager
def window_pool(config_path: Path | str | None, jobs: int) -> Iterator[Any]:
    """A pool of jobs - 1 window workers (None for jobs <= 1), started now; this process is
    the last worker (see _audit_windows). Each worker loads the configuration, the robot model and the engine kernel as it starts
    (a bad configuration is left for the caller to report), so that work overlaps with the
    caller's own preparation. Pass it to audit_recording(pool=...).
    """
    if jobs <= 1:
        yield None
        return
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(
        max_workers=jobs - 1,
        mp_context=ctx,
        initializer=_window_worker_init,
        initargs=(None if config_path is None else str(config_path),),
    ) as pool:
        yield pool


def _expected_cycles(info: RecordingInfo, cfg: CellConfig) -> int | None:
    """Upper bound on the cycles: every cloud, command and state message (shared stamps merge)."""
    t = cfg.topics
    counts = [
        (info.topics or {}).get(x or "", {}).get("count")
        for x in (t.human_cloud, t.joint_command, t.joint_states)
    ]
    return sum(int(c) for c in counts if c) or None


def evaluate_task(task: tuple) -> tuple[CycleEvaluation | None, CycleEvaluation | None, str | None, Any]:
    """Engine work of one cycle (picklable, for worker processes): (checked, measured, error, tool)."""
    (
        state,
        checked,
        qd_meas,
        points,
        region,
        C_table,
        mh_table,
        stopping_time,
        d_min,
        cull,
        tool_position,
        tool_velocity,
    ) = task
    humans = HumanPoints(points=points, C=C_table[region], mh_inv=mh_table[region], region=region)
    tool = tool_metric(points, tool_position, tool_velocity)
    try:
        ev = evaluate_cycle(state, checked, humans, stopping_time, d_min, cull=cull)
        ev_meas = None
        if qd_meas is not None:
            ev_meas = evaluate_cycle(state, qd_meas, humans, stopping_time, d_min, cull=cull)
    except (NonRigidSegmentError, FloatingPointError, np.linalg.LinAlgError, ValueError) as exc:
        return None, None, f"engine could not evaluate: {exc}", None
    return ev, ev_meas, None, tool


def _evaluate_batch(tasks: list[tuple]) -> list[tuple]:
    return [evaluate_task(t) for t in tasks]


class _CycleAuditor:
    """Turns cycles into result rows: robot states batched here, engine work serial or in a pool.

    With a pool (jobs > 1) batches are pipelined: this process reads and prepares the next
    batches while workers evaluate the previous ones; results are taken in order, so the
    output is identical to jobs = 1.
    """

    def __init__(
        self,
        cfg: CellConfig,
        model: Any,
        info: RecordingInfo,
        name: str,
        options: AuditOptions,
        pool: Any = None,
    ) -> None:
        self.cfg, self.model, self.info, self.name, self.options = cfg, model, info, name, options
        self.C, self.mh = cfg.region_constants()
        self.region_names = cfg.region_names()
        self.first_ns: int | None = None
        self.n_fallback = 0
        self.pool = pool
        self.jobs = getattr(pool, "_max_workers", 1) if pool is not None else 1
        self._held_humans: tuple[np.ndarray, HumanPoints] | None = None

    def run(self, cycles: Iterator[Cycle]) -> Iterator[tuple[Cycle, dict[str, Any], RobotState | None]]:
        pending: list[tuple[list, Any]] = []
        batch: list[Cycle] = []
        try:
            for cycle in cycles:
                batch.append(cycle)
                if len(batch) >= self.options.batch:
                    pending.append(self._submit(batch))
                    batch = []
                    while len(pending) > self.jobs:
                        yield from self._finish(*pending.pop(0))
        except SsmcheckError:  # the reader raised: the cycles read before are still audited
            yield from self._drain(pending, batch)
            raise
        yield from self._drain(pending, batch)

    def _drain(
        self, pending: list, batch: list[Cycle]
    ) -> Iterator[tuple[Cycle, dict[str, Any], RobotState | None]]:
        if batch:
            pending.append(self._submit(batch))
        while pending:
            yield from self._finish(*pending.pop(0))

    def _submit(self, batch: list[Cycle]) -> tuple[list, Any]:
        """Prepare a batch: states, rows for unverifiable cycles, engine tasks for the rest."""
        if self.first_ns is None:
            self.first_ns = self.info.first_ns if self.info.first_ns is not None else batch[0].stamp_ns
        checkable = [c for c in batch if c.reason is None and c.q is not None and np.all(np.isfinite(c.q))]
        states: dict[int, RobotState] = {}
        tools: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        if checkable:
            Q = np.stack([c.q for c in checkable])
            for c, st, tp, tj in zip(checkable, self.model.states(Q), *self.model.tools(Q)):
                states[id(c)] = st
                tools[id(c)] = (tp, tj)
        prepared, tasks = [], []
        for c in batch:
            st = states.get(id(c))
            item = self._prepare(c, st, tools.get(id(c)))
            prepared.append(item)
            if item["task"] is not None:
                tasks.append(item["task"])
        if self.pool is not None and tasks:
            return prepared, self.pool.submit(_evaluate_batch, tasks)
        return prepared, _evaluate_batch(tasks)

    def _finish(
        self, prepared: list, results: Any
    ) -> Iterator[tuple[Cycle, dict[str, Any], RobotState | None]]:
        results = iter(results.result() if hasattr(results, "result") else results)
        for item in prepared:
            c, row, state = item["cycle"], item["row"], item["state"]
            if item["task"] is not None:
                ev, ev_meas, error, tool = next(results)
                if error is not None:
                    row.update(status="unverifiable", reason=error)
                else:
                    self.n_fallback += ev.n_fallback + (ev_meas.n_fallback if ev_meas else 0)
                    self._fill(row, c, ev, ev_meas, item["humans"], state, item["source"])
                    self._fill_tool(row, tool)
            yield c, row, state

    def _prepare(self, c: Cycle, state: RobotState | None, tool) -> dict[str, Any]:
        row = empty_row(self.name, c, self.first_ns or 0)
        item = {"cycle": c, "row": row, "state": state, "tool": tool, "task": None}
        reason = c.reason
        if reason is None and state is None:
            reason = "robot state unavailable or not finite"
        checked, source = self._checked_velocity(c)
        if reason is None and checked is None:
            reason = "no usable checked velocity (command or measured)"
        if reason is not None:
            row.update(status="unverifiable", reason=reason)
            return item
        humans = self._humans(c)
        qd_meas = None
        if source == "command" and c.qd_meas is not None and np.all(np.isfinite(c.qd_meas)):
            qd_meas = c.qd_meas
        tool_position, tool_velocity = (tool[0], tool[1] @ checked) if tool is not None else (None, None)
        item.update(
            humans=humans,
            source=source,
            checked=checked,
            task=(
                state,
                checked,
                qd_meas,
                humans.points,
                humans.region,
                self.C,
                self.mh,
                self.cfg.safety.stopping_time,
                self.cfg.safety.d_min,
                self.options.cull,
                tool_position,
                tool_velocity,
            ),
        )
        return item

    def _checked_velocity(self, c: Cycle) -> tuple[np.ndarray | None, str]:
        if self.info.velocity_source == "command" or self.cfg.topics.joint_command:
            v = c.qd_cmd
            return (v if v is not None and np.all(np.isfinite(v)) else None), "command"
        v = c.qd_meas
        return (v if v is not None and np.all(np.isfinite(v)) else None), "measured"

    def _humans(self, c: Cycle) -> HumanPoints:
        # the cycles holding one cloud share its arrays: built once per cloud (and the shared
        # objects are pickled once per batch sent to a pool)
        held = self._held_humans
        if held is not None and held[0] is c.points:
            return held[1]
        region = np.asarray(c.region, dtype=np.int16 if len(self.region_names) < 32000 else np.intp)
        humans = HumanPoints(
            points=np.asarray(c.points, dtype=float), C=self.C[region], mh_inv=self.mh[region], region=region
        )
        self._held_humans = (c.points, humans)
        return humans

    def _fill(self, row, c, ev: CycleEvaluation, ev_meas, humans, state, source) -> None:
        u = ev.utilisation
        u_meas = ev_meas.utilisation if ev_meas else math.nan
        violation = is_violation(u) or (ev_meas is not None and is_violation(u_meas))
        binding_meas = ev_meas is not None and u_meas > u
        ref = ev_meas if binding_meas else ev
        row.update(
            status="violation" if violation else "ok",
            delta=ev.delta,
            utilisation=u,
            margin=ref.margin,
            min_distance=ev.min_distance,
            segment=self.model.segment_labels[ref.segment] if ref.segment >= 0 else "",
            body_region=self.region_names[int(humans.region[ref.point])] if ref.point >= 0 else "",
            delta_ssm=ev.delta_ssm,
            delta_pfl=ev.delta_pfl,
            utilisation_ssm=ev.utilisation_ssm,
            utilisation_pfl=ev.utilisation_pfl,
            utilisation_measured=u_meas,
            delta_measured=ev_meas.delta if ev_meas else math.nan,
            # the binding pair's evidence (segment, region, margin, speeds) is that of the
            # velocity that binds: the measured one when it comes closer to the bound
            approach_speed=ref.approach_speed,
            allowed_speed=ref.allowed_speed,
            s_star=ref.s_star,
            close_range=ref.close_range,
            checked_velocity=source,
            binding_velocity=("measured" if binding_meas else source),
            binding_point=ref.point,
        )
        if c.delta_applied is not None and math.isfinite(c.delta_applied):
            row["delta_applied"] = c.delta_applied
            if c.delta_applied > 0:
                row["delta_nominal"] = delta_from_utilisation(u / c.delta_applied) if u > 0 else 1.0
        if ref.segment >= 0:
            r_a, L = state.r_a[ref.segment], state.r_b[ref.segment] - state.r_a[ref.segment]
            link = r_a + ref.s_star * L
            point = np.array(humans.points[ref.point], dtype=float)  # a copy: a view would pin the cloud
            row["binding_link_xyz"], row["binding_point_xyz"] = link, point
            distance = float(np.linalg.norm(point - link))
            row["binding_distance"] = distance
            ts = self.cfg.safety.stopping_time
            row["pfl_speed"] = ref.allowed_speed if ref.close_range else ref.allowed_speed - distance / ts

    def _fill_tool(self, row, tool_metric: tuple[float, float] | None) -> None:
        if tool_metric is None:
            return
        d_tool, speed = tool_metric
        row["tool_distance"] = d_tool
        if not d_tool > 0:
            return
        row["tool_speed"] = speed
        if speed > 0 and d_tool <= R_MAX_DISTANCE:
            row["r"] = speed / d_tool


def tool_metric(
    points: np.ndarray, tool_position: np.ndarray, tool_velocity: np.ndarray
) -> tuple[float, float] | None:
    """(d_tool [m], n . v_tool [m/s]) to the human point nearest the tool (CONTRACT §4, r)."""
    if tool_position is None or len(points) == 0:
        return None
    diff = np.asarray(points, dtype=float) - tool_position
    dist = np.sqrt(np.einsum("ij,ij->i", diff, diff))
    i = int(np.argmin(dist))
    d_tool = float(dist[i])
    if not d_tool > 0:
        return d_tool, math.nan
    return d_tool, float((diff[i] / d_tool) @ tool_velocity)


def empty_row(name: str, c: Cycle, first_ns: int) -> dict[str, Any]:
    """A row with every column, NaN / empty where not (yet) known."""
    row: dict[str, Any] = {col: math.nan for col in CYCLE_COLUMNS}
    row.update(
        log=name,
        cycle=c.index,
        stamp_ns=int(c.stamp_ns),
        t=(c.stamp_ns - first_ns) / 1e9,
        status="",
        segment="",
        body_region="",
        reason="",
        checked_velocity="",
        n_points=int(len(c.points)),
        n_dropped=int(c.n_dropped),
        close_range=False,
        event=c.event,
        cloud_stamp_ns=int(c.stamp_ns if c.cloud_stamp_ns is None else c.cloud_stamp_ns),
        cloud_age=0.0 if c.cloud_age is None else float(c.cloud_age),
        binding_velocity="",
        binding_point=-1,
        binding_link_xyz=None,
        binding_point_xyz=None,
    )
    return row


def _result(rows: pd.DataFrame, info: RecordingInfo, cfg: CellConfig, model, name: str) -> RecordingResult:
    first = (
        info.first_ns if info.first_ns is not None else (int(rows["stamp_ns"].iloc[0]) if len(rows) else 0)
    )
    df = cycles_frame(rows, first)
    violations = violation_intervals(df)
    unverifiable = unverifiable_intervals(df, info, first)
    n_viol = int((df["status"] == "violation").sum()) if len(df) else 0
    n_unv = int((df["status"] == "unverifiable").sum()) if len(df) else 0
    if len(df) == 0 and not unverifiable:
        unverifiable.append(UnverifiableInterval(0.0, 0.0, first, first, 0, "no cycle in the log"))
    status = exit_status(bool(info.damage), n_viol, n_unv + len(unverifiable))
    return RecordingResult(
        name=name,
        info=info,
        config=cfg,
        model_sha256=model.sha256,
        model_summary=model.summary(),
        cycles=df,
        violations=violations,
        unverifiable=unverifiable,
        assumptions=assumptions(cfg, model, info),
        exit_status=status,
    )


def cycles_frame(rows: list[dict[str, Any]] | pd.DataFrame, first_ns: int) -> pd.DataFrame:
    """The per-cycle DataFrame: CYCLE_COLUMNS first, typed, t recomputed from first_ns."""
    df = rows.copy() if isinstance(rows, pd.DataFrame) else _frame(rows)
    if len(df):
        df["t"] = (df["stamp_ns"].astype("int64") - int(first_ns)) / 1e9
    for col in ("stamp_ns", "cycle", "n_points", "n_dropped", "binding_point", "cloud_stamp_ns"):
        df[col] = df[col].astype("int64")
    df["close_range"] = df["close_range"].astype(bool)
    for col in (
        "status",
        "segment",
        "body_region",
        "reason",
        "checked_velocity",
        "binding_velocity",
        "log",
        "event",
    ):
        df[col] = df[col].astype(object)
    return df


def violation_intervals(df: pd.DataFrame) -> list[ViolationInterval]:
    """Consecutive violating cycles as intervals, with peak utilisation and its binding."""
    out: list[ViolationInterval] = []
    for block in _runs(df, df["status"] == "violation"):
        util = np.maximum(
            block["utilisation"].to_numpy(float),
            np.nan_to_num(block["utilisation_measured"].to_numpy(float), nan=-np.inf),
        )
        i = int(np.argmax(util))
        peak = block.iloc[i]
        out.append(
            ViolationInterval(
                start_t=float(block["t"].iloc[0]),
                end_t=float(block["t"].iloc[-1]),
                start_ns=int(block["stamp_ns"].iloc[0]),
                end_ns=int(block["stamp_ns"].iloc[-1]),
                n_cycles=len(block),
                peak_utilisation=float(util[i]),
                peak_t=float(peak["t"]),
                segment=str(peak["segment"]),
                body_region=str(peak["body_region"]),
            )
        )
    return out


def unverifiable_intervals(
    df: pd.DataFrame, info: RecordingInfo, first_ns: int
) -> list[UnverifiableInterval]:
    """Runs of unverifiable cycles (split by reason) and the reader's gaps, in time order."""
    out: list[UnverifiableInterval] = []
    mask = df["status"] == "unverifiable"
    gaps = list(info.gaps)
    inside = [0] * len(gaps)  # cycles in each gap held a cloud too old (counted there, not twice)
    for block in _runs(df, mask, by=df["reason"].map(_reason_kind) if len(df) else None):
        lo, hi = int(block["stamp_ns"].iloc[0]), int(block["stamp_ns"].iloc[-1])
        g = next((k for k, x in enumerate(gaps) if x.start_ns <= lo and hi <= x.end_ns), None)
        if g is not None and str(block["reason"].iloc[0]).startswith("cloud too old"):
            inside[g] += len(block)
            continue
        out.append(
            UnverifiableInterval(
                start_t=float(block["t"].iloc[0]),
                end_t=float(block["t"].iloc[-1]),
                start_ns=int(block["stamp_ns"].iloc[0]),
                end_ns=int(block["stamp_ns"].iloc[-1]),
                n_cycles=len(block),
                reason=str(block["reason"].iloc[0]),
            )
        )
    for gap, n_inside in zip(gaps, inside):
        out.append(
            UnverifiableInterval(
                start_t=(gap.start_ns - first_ns) / 1e9,
                end_t=(gap.end_ns - first_ns) / 1e9,
                start_ns=int(gap.start_ns),
                end_ns=int(gap.end_ns),
                n_cycles=n_inside,
                reason=gap.reason,
            )
        )
    return sorted(out, key=lambda u: (u.start_ns, u.end_ns, u.reason))


_NUMBER = re.compile(r"\d+(\.\d+)?")


def _reason_kind(reason: object) -> str:
    """The reason with its numbers masked: consecutive cycles differing only in an age make one run."""
    return _NUMBER.sub("#", str(reason))


def _runs(df: pd.DataFrame, mask: pd.Series, by: pd.Series | None = None) -> Iterator[pd.DataFrame]:
    """Maximal runs of consecutive rows where mask holds (and `by` is constant)."""
    if not len(df):
        return
    m = mask.to_numpy(bool)
    key = by.to_numpy(object) if by is not None else None
    start = None
    for i in range(len(m) + 1):
        boundary = i == len(m) or not m[i] or (start is not None and key is not None and key[i] != key[start])
        if start is not None and boundary:
            yield df.iloc[start:i]
            start = None
        if i < len(m) and m[i] and start is None:
            start = i


def assumptions(cfg: CellConfig, model: Any, info: RecordingInfo) -> list[str]:
    """The assumptions in force for this verdict, in plain words."""
    out = list(getattr(model, "assumptions", []))
    s = cfg.safety
    if info.velocity_source == "measured":
        out.append("no command topic: the measured joint velocity was checked instead of the commanded one")
    elif info.has_measured_velocity:
        out.append("both the commanded and the measured joint velocity were checked")
    out.append(
        f"contact model: {s.contact}"
        + (
            " (F_max doubled and m_H^-1 added, except skull_forehead and face)"
            if s.contact == "transient"
            else " (m_H^-1 = 0)"
        )
    )
    if s.force_scale != 1.0:
        out.append(f"force_scale = {s.force_scale:g}: every F_max multiplied by it")
    out.append(
        f"stopping time T_s = {s.stopping_time:g} s includes every latency (sensing, processing, reaction)"
    )
    out.append(
        f"pairs closer than d_min = {s.d_min:g} m are also checked by pure PFL on the full point speed"
    )
    out.append(
        "human points are taken as static during T_s; link thickness is not modelled; "
        "ISO/TS 15066 force limits only (no pressure limits)"
    )
    if any(v == "strictest" for v in cfg.labels.values()):
        out.append(f"label(s) mapped to 'strictest' use region {cfg.strictest_region()}")
    return list(dict.fromkeys(out))


def failed_result(paths: Sequence[Path], cfg: CellConfig, model: Any, error: str) -> RecordingResult:
    """A result for a recording that could not be read at all: no cycles, exit status 2."""
    from .logs.source import sha256_file  # type: ignore[attr-defined]
    from .logs.types import FileInfo

    info = RecordingInfo(name=recording_name(paths))
    for p in paths:
        p = Path(p)
        files = sorted(p.glob("*.mcap")) if p.is_dir() else [p]
        for f in files:
            try:
                info.files.append(FileInfo(f, f.stat().st_size, sha256_file(f)))
            except OSError:
                pass
    df = cycles_frame([], 0)
    return RecordingResult(
        name=info.name,
        info=info,
        config=cfg,
        model_sha256=getattr(model, "sha256", ""),
        model_summary=model.summary() if model is not None else {},
        cycles=df,
        assumptions=[],
        exit_status=2,
        error=error,
    )
