"""The one-pass cycle auditor: a cycle stream -> AuditedCycles (cycle, row, robot state), in order.

Cycles are taken in batches: the timeline computes the batch's robot states, the engine tasks
run here or in an engine pool (jobs > 1), and the rows are filled from the outcomes.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Executor, Future
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

from ..config import CellConfig
from ..criterion.types import RobotState
from ..errors import SsmcheckError
from ..logs.types import Cycle, RecordingInfo
from .evaluate import CycleTask, EngineConstants, EngineOutcome, cycle_task, evaluate_batch
from .rows import Row, RowLabels, empty_row, fill_row, fill_tool
from .timeline import CycleInput, Timeline

if TYPE_CHECKING:
    from ..robot import RobotModel

#: Cycles whose robot state is computed in one batch.
BATCH = 32

#: progress(cycles done, cycles expected or None).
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


#: The options of a plain audit (one process, culling on).
DEFAULT_OPTIONS = AuditOptions()


class AuditedCycle(NamedTuple):
    """One audited cycle: the cycle read, its table row, its robot state (None if unknown)."""

    cycle: Cycle
    row: Row
    state: RobotState | None


@dataclass(frozen=True)
class PreparedCycle:
    """A cycle between preparation and its engine outcome: input, row so far, task (or None)."""

    input: CycleInput
    row: Row
    task: CycleTask | None


class PendingBatch(NamedTuple):
    """A prepared batch and its engine outcomes (a future when evaluated in a pool)."""

    prepared: list[PreparedCycle]
    outcomes: Future[list[EngineOutcome]] | list[EngineOutcome]


class CycleAuditor:
    """Turns cycles into result rows: robot states batched here, engine work serial or in a pool.

    With a pool (jobs > 1) batches are pipelined: this process reads and prepares the next
    batches while workers evaluate the previous ones; results are taken in order, so the
    output is identical to jobs = 1.
    """

    def __init__(
        self,
        cfg: CellConfig,
        model: RobotModel,
        info: RecordingInfo,
        name: str,
        options: AuditOptions,
        pool: Executor | None = None,
    ) -> None:
        self.info, self.name, self.options = info, name, options
        self.timeline = Timeline(cfg, model, info)
        C, mh = cfg.region_constants()
        self.constants = EngineConstants(
            C, mh, cfg.safety.stopping_time, cfg.safety.d_min, options.cull, cfg.safety.rule
        )
        self.labels = RowLabels(model.segment_labels, cfg.region_names(), cfg.safety.stopping_time)
        self.first_ns: int | None = None
        self.pool = pool
        self.jobs: int = getattr(pool, "_max_workers", 1) if pool is not None else 1

    def run(self, cycles: Iterable[Cycle]) -> Iterator[AuditedCycle]:
        """Every cycle audited, in order; a reader error re-raised after the cycles before it."""
        pending: list[PendingBatch] = []
        batch: list[Cycle] = []
        try:
            for cycle in cycles:
                batch.append(cycle)
                if len(batch) >= self.options.batch:
                    pending.append(self._submit(batch))
                    batch = []
                    while len(pending) > self.jobs:
                        yield from self._finish(pending.pop(0))
        except SsmcheckError:  # the reader raised: the cycles read before are still audited
            yield from self._drain(pending, batch)
            raise
        yield from self._drain(pending, batch)

    def _drain(self, pending: list[PendingBatch], batch: list[Cycle]) -> Iterator[AuditedCycle]:
        if batch:
            pending.append(self._submit(batch))
        while pending:
            yield from self._finish(pending.pop(0))

    def _submit(self, batch: list[Cycle]) -> PendingBatch:
        """Prepare a batch: states, rows for unverifiable cycles, engine tasks for the rest."""
        if self.first_ns is None:
            self.first_ns = self.info.first_ns if self.info.first_ns is not None else batch[0].stamp_ns
        prepared = [self._prepare(inp) for inp in self.timeline.inputs(batch)]
        tasks = [p.task for p in prepared if p.task is not None]
        if self.pool is not None and tasks:
            return PendingBatch(prepared, self.pool.submit(evaluate_batch, tasks))
        return PendingBatch(prepared, evaluate_batch(tasks))

    def _prepare(self, inp: CycleInput) -> PreparedCycle:
        row = empty_row(self.name, inp.cycle, self.first_ns or 0)
        if inp.reason is not None:
            row.update(status="unverifiable", reason=inp.reason)
        return PreparedCycle(inp, row, cycle_task(inp, self.constants))

    def _finish(self, pending: PendingBatch) -> Iterator[AuditedCycle]:
        outcomes = pending.outcomes
        results = iter(outcomes.result() if isinstance(outcomes, Future) else outcomes)
        for item in pending.prepared:
            row = item.row
            if item.task is not None:
                outcome = next(results)
                if outcome.error is not None:
                    row.update(status="unverifiable", reason=outcome.error)
                else:
                    fill_row(row, item.input, outcome, self.labels)
                    fill_tool(row, outcome.tool)
            yield AuditedCycle(item.input.cycle, row, item.input.state)
