"""This tool's engine vs a per-pair transcription of the paper's Algorithm 1, same cycles.

    .venv/bin/python benchmarks/bench_paper.py LOG.mcap CELL.toml [--cycles 3] [--engine-cycles 40]

The log is audited once (`audit_recording`); the engine tasks it builds (robot state, checked
joint velocity, human points with their region constants) are kept. Then, on the same tasks:

- engine: `ssmcheck.criterion.evaluate_cycle` on the checked velocity (numba kernel, cache
  loaded before timing), median milliseconds per cycle over --engine-cycles cycles;
- paper: `ssmcheck.criterion.paper.algorithm1` (the corrected, restricted transcription of
  Algorithm 1, k_max = 5 as printed) on every (segment, point) pair of a cycle, the cycle's
  delta the minimum over pairs; median milliseconds per cycle over --cycles cycles.

Both run in this one process, one core, one after the other. The paper reports about 120 ms
per cycle on its embedded board (single core, 2.1 GHz) for 2-3 % of a 512 x 424 depth image
(about 4,300-6,500 points); that figure is quoted, not measured here.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

import ssmcheck.audit.auditor as auditor
from ssmcheck.audit import AuditOptions, audit_recording
from ssmcheck.audit.evaluate import CycleTask
from ssmcheck.config import load_config
from ssmcheck.criterion import HumanPoints, evaluate_cycle, paper
from ssmcheck.robot import RobotModel


def collect_tasks(log: Path, cell: Path) -> list[CycleTask]:
    """The engine tasks of every checkable cycle of LOG, in order (audit in this process)."""
    tasks: list[CycleTask] = []
    real = auditor.evaluate_batch

    def keep(batch: list[CycleTask]) -> list:
        tasks.extend(batch)
        return real(batch)

    auditor.evaluate_batch = keep  # type: ignore[assignment]
    try:
        cfg = load_config(cell)
        audit_recording([log], cfg, RobotModel.from_config(cfg), options=AuditOptions(jobs=1))
    finally:
        auditor.evaluate_batch = real
    return [t for t in tasks if len(t.points)]


def engine_ms(task: CycleTask) -> tuple[float, float]:
    """Milliseconds of one evaluate_cycle on the checked velocity, and its utilisation."""
    k = task.constants
    humans = HumanPoints(task.points, k.C_table[task.region], k.mh_table[task.region], task.region)
    t = time.perf_counter()
    ev = evaluate_cycle(task.state, task.checked, humans, k.stopping_time, k.d_min, cull=k.cull)
    return 1e3 * (time.perf_counter() - t), float(ev.utilisation)


def paper_ms(task: CycleTask) -> tuple[float, float, int]:
    """Milliseconds of Algorithm 1 over every pair of one cycle, the cycle's delta, pairs."""
    k, st = task.constants, task.state
    C, mh = k.C_table[task.region], k.mh_table[task.region]
    t = time.perf_counter()
    delta, pairs = 1.0, 0
    for s in range(st.n_segments):
        for i in range(len(task.points)):
            if not C[i] > 0:  # Algorithm 1 divides by C^2
                continue
            pair = paper.Pair(
                st.r_a[s], st.r_b[s], st.J_a[s], st.J_b[s], st.B_inv, task.checked, task.points[i],
                float(C[i]), float(mh[i]), k.stopping_time,
            )  # fmt: skip
            delta = min(delta, paper.algorithm1(pair).delta)
            pairs += 1
    return 1e3 * (time.perf_counter() - t), delta, pairs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log", type=Path)
    ap.add_argument("cell", type=Path)
    ap.add_argument("--cycles", type=int, default=3, help="cycles for the per-pair transcription")
    ap.add_argument("--engine-cycles", type=int, default=40, help="cycles for the engine")
    args = ap.parse_args()
    tasks = collect_tasks(args.log, args.cell)
    print(f"{len(tasks)} checkable cycles with points in {args.log.name}", flush=True)
    eng = [engine_ms(t) for t in tasks[: args.engine_cycles]]
    pts = np.mean([len(t.points) for t in tasks[: args.engine_cycles]])
    segs = tasks[0].state.n_segments
    print(
        f"engine (evaluate_cycle, checked velocity): {statistics.median(e[0] for e in eng):.3f} ms/cycle "
        f"median over {len(eng)} cycles ({pts:.0f} points, {segs} segments)",
        flush=True,
    )
    step = max(1, len(tasks) // max(1, args.cycles))
    chosen = tasks[::step][: args.cycles]
    res = [paper_ms(t) for t in chosen]
    for (ms, delta, pairs), t in zip(res, chosen, strict=True):
        print(
            f"  paper Algorithm 1: {ms:.0f} ms, {pairs} pairs, delta {delta:.4f}; engine u {engine_ms(t)[1]:.4f}"
        )
    med = statistics.median(r[0] for r in res)
    print(
        f"paper Algorithm 1 per pair (corrected, restricted, k_max 5): {med:.0f} ms/cycle median over {len(res)}"
    )
    print(f"ratio paper transcription / engine: {med / statistics.median(e[0] for e in eng):.0f}x")


if __name__ == "__main__":
    main()
