"""The audit's entry point: one recording -> its RecordingResult (in one pass or by windows)."""

from __future__ import annotations

import contextlib
import multiprocessing
from collections.abc import Iterator, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from pathlib import Path
from typing import TYPE_CHECKING

from ..config import CellConfig
from ..errors import OutputError, SsmcheckError
from ..logs import Recording
from ..status import ExitStatus
from .auditor import DEFAULT_OPTIONS, AuditOptions, CycleAuditor, ProgressFn
from .result import CycleSink, RecordingResult
from .rows import RowStore
from .summarise import recording_result
from .timeline import open_timeline, recording_name
from .windows import audit_windows, is_short

if TYPE_CHECKING:
    from ..robot import RobotModel


#: A single-pass log with fewer cycles than this is audited without an engine pool. Measured
#: (docs/performance.md, issue 17): 4,198 control-rate cycles took 16.1 s with a pool of 2
#: against 14.3 s without (the workers' start and the pickled batches cost more than they
#: saved); a windowable log long enough for windows takes the window path first anyway.
LIGHT_LOG_CYCLES = 20_000


def audit_recording(
    paths: Sequence[Path] | Path,
    cfg: CellConfig,
    model: RobotModel,
    *,
    sinks: Sequence[CycleSink] = (),
    progress: ProgressFn | None = None,
    options: AuditOptions = DEFAULT_OPTIONS,
    pool: Executor | None = None,
) -> RecordingResult:
    """Audit one recording (one .mcap file or one bag directory) against the cell.

    With options.jobs > 1 and no sinks, one undamaged indexed MCAP file is audited window by
    window in worker processes (byte-identical results; see audit.windows); otherwise, and
    always with sinks (they need every cycle here, in order), in one pass with the engine
    work in a pool. pool: a pool from window_pool() to use for either (started early, its
    workers load the model while this process prepares); None: one is made here.
    """
    paths = [Path(paths)] if isinstance(paths, (str, Path)) else [Path(p) for p in paths]
    rec = open_timeline(paths, cfg, model)
    if options.jobs > 1 and not sinks:  # sinks need every cycle here, in order: one pass
        result = audit_windows(paths, rec, cfg, model, options, progress, pool)
        if result is not None:
            return result
    return _one_pass(paths, rec, cfg, model, sinks, progress, options, pool)


def _one_pass(
    paths: Sequence[Path],
    rec: Recording,
    cfg: CellConfig,
    model: RobotModel,
    sinks: Sequence[CycleSink],
    progress: ProgressFn | None,
    options: AuditOptions,
    given: Executor | None,
) -> RecordingResult:
    """Every cycle in order here (the engine work in a pool when jobs > 1), fed to the sinks."""
    rec.hash_files()
    jobs = options.jobs if (sinks or not is_light(rec, cfg)) else 1
    table = RowStore()
    error = None
    with engine_pool(jobs, given) as pool:
        auditor = CycleAuditor(cfg, model, rec.info, recording_name(paths), options, pool)
        total = expected_cycles(rec, cfg)
        try:
            for audited in auditor.run(rec.cycles()):
                for sink in sinks:
                    sink.add(audited.cycle, audited.row, audited.state)
                table.add(audited.row)
                if progress:
                    progress(len(table), total)
        except OutputError:  # the table itself cannot be kept (audit.rows.spill_error)
            raise
        except SsmcheckError as exc:  # bad input mid-log: keep what was verified before it
            error = exc.one_line()
    from ..criterion import _kernel

    rec.info.notes.append(f"engine kernel: {_kernel.active_kernel()}")
    result = recording_result(table, rec.info, cfg, model, recording_name(paths))
    if error is not None:
        result.error, result.exit_status = error, ExitStatus.INPUT_ERROR
    for sink in sinks:
        sink.close(result)
    return result


@contextlib.contextmanager
def engine_pool(jobs: int, given: Executor | None = None) -> Iterator[Executor | None]:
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


def is_light(rec: Recording, cfg: CellConfig) -> bool:
    """True when a single-pass log is too little work for an engine pool: fewer than
    LIGHT_LOG_CYCLES cycles by its summary's message counts (a log's duration says little: 60 s
    are 600 cycles at 10 Hz clouds, 24,000 at 200 Hz control), or, without counts, shorter
    than SHORT_LOG_S. Starting workers (interpreter, imports, kernel cache: a few seconds)
    then costs more than they save."""
    expected = expected_cycles(rec, cfg)
    return expected < LIGHT_LOG_CYCLES if expected is not None else is_short(rec)


def expected_cycles(rec: Recording, cfg: CellConfig) -> int | None:
    """Upper bound on the cycles before reading (progress bar, pool decision): every cloud,
    command and state message by the summaries' statistics (shared stamps merge); None when a
    file has no statistics."""
    t = cfg.topics
    return rec.message_count([x for x in (t.human_cloud, t.joint_command, t.joint_states) if x])
