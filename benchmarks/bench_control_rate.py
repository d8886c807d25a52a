"""Issue 17's control-rate figures: verify throughput at every command and joint state.

    .venv/bin/python benchmarks/bench_control_rate.py [--durations 20 60] [--jobs 1 2]
        [--repeat 3] [--workdir /tmp/ssmcheck_bench] [--engine-only]

The cell of the issue: 200 Hz joint states, 200 Hz commands, 10 Hz clouds of about 5,600
points, the Panda's segments (`ssmcheck simulate --scenario handover --policy mixed --seed 1
--cloud-rate 10 --duration D`, written once into --workdir).

Part 1, end to end (each run a fresh `python -m ssmcheck verify LOG --config CELL -q --jobs J
--cycles OUT.parquet` process: interpreter, imports, kernel cache load, decode, kinematics,
engine and the cycles table): wall time, CPU time and peak RSS of the child from os.wait4, the
cycles counted in the table. The marginal rate is (cycles_60 - cycles_20) / (wall_60 -
wall_20): what one more second of log costs, start-up excluded. Runs alternate between the
logs (A B A B) so a drift of the shared machine's load falls on both.

Part 2, in this process (one core): the engine tasks of the 20 s log (collected as
bench_paper.py does) timed one by one with `evaluate_task` (checked and measured velocity,
tool metric): the cost of a cycle at a cloud's own instant (cloud_age 0: the first cycle that
holds the cloud) against a between-cloud cycle (the same cloud held, a new command/state), for
every cycle and for the hard scene (the operator within reach: min_distance < 0.5 m); then
the compiled kernel alone on every 10th task: ms per call and the exact pair maxima per call.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
HARD_DISTANCE = 0.5  # [m] operator within reach of the Panda


def simulated(workdir: Path, duration: float) -> tuple[Path, Path]:
    """The log of `duration` s of the issue's cell (written once), and its cell file."""
    log = workdir / f"control_{duration:g}s.mcap"
    cell = log.with_suffix(".toml")
    if not (log.exists() and cell.exists()):
        workdir.mkdir(parents=True, exist_ok=True)
        cmd = [sys.executable, "-m", "ssmcheck", "simulate", "-o", str(log), "--scenario", "handover"]
        cmd += ["--policy", "mixed", "--seed", "1", "--cloud-rate", "10", "--duration", f"{duration:g}"]
        subprocess.run(cmd + ["--quiet", "--force"], check=True, cwd=ROOT)
    return log, cell


def verify_run(log: Path, cell: Path, jobs: int, table: Path) -> dict[str, float]:
    """One verify process: wall [s], cpu [s] (user+sys of the child), peak RSS [MB], cycles."""
    import pyarrow.parquet as pq

    cmd = [sys.executable, "-m", "ssmcheck", "verify", str(log), "--config", str(cell), "-q"]
    cmd += ["--jobs", str(jobs), "--cycles", str(table)]
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    code = os.waitstatus_to_exitcode(status)
    if code not in (0, 1):
        raise SystemExit(f"verify {log} exited {code}")
    cycles = pq.ParquetFile(table).metadata.num_rows
    return {
        "wall": wall,
        "cpu": usage.ru_utime + usage.ru_stime,
        "rss": usage.ru_maxrss / 1024,
        "cycles": cycles,
    }


def end_to_end(workdir: Path, durations: list[float], jobs: list[int], repeat: int) -> None:
    logs = {d: simulated(workdir, d) for d in durations}
    runs: dict[tuple[float, int], list[dict[str, float]]] = {(d, j): [] for d in durations for j in jobs}
    for _ in range(repeat):
        for j in jobs:
            for d in durations:
                log, cell = logs[d]
                runs[(d, j)].append(verify_run(log, cell, j, workdir / f"cycles_{d:g}_{j}.parquet"))
    print(f"load average before the summary: {os.getloadavg()[0]:.2f}")
    print("| log | jobs | cycles | wall median [min-max] | CPU median | peak RSS | cycles/s (wall) |")
    print("|---|---|---|---|---|---|---|")
    med: dict[tuple[float, int], float] = {}
    for (d, j), rs in runs.items():
        walls = [r["wall"] for r in rs]
        med[(d, j)] = statistics.median(walls)
        n = int(rs[0]["cycles"])
        print(
            f"| {d:g} s | {j} | {n} | {med[(d, j)]:.2f} s [{min(walls):.2f}-{max(walls):.2f}] | "
            f"{statistics.median(r['cpu'] for r in rs):.2f} s | {max(r['rss'] for r in rs):.0f} MB | "
            f"{n / med[(d, j)]:.0f} |"
        )
    if len(durations) >= 2:
        lo, hi = min(durations), max(durations)
        for j in jobs:
            n_lo, n_hi = runs[(lo, j)][0]["cycles"], runs[(hi, j)][0]["cycles"]
            rate = (n_hi - n_lo) / (med[(hi, j)] - med[(lo, j)])
            print(f"marginal rate, jobs {j}: {rate:.0f} cycles/s ({lo:g} s -> {hi:g} s log)")
    if len(jobs) >= 2:
        hi = max(durations)
        base = runs[(hi, jobs[0])]
        for j in jobs[1:]:
            ratios = [a["wall"] / b["wall"] for a, b in zip(base, runs[(hi, j)])]
            print(
                f"speed-up jobs {j} vs {jobs[0]} on the {hi:g} s log, pair by pair: {statistics.median(ratios):.2f}x"
            )


def engine_split(workdir: Path, duration: float) -> None:
    sys.path.insert(0, str(HERE))
    from bench_paper import collect_tasks

    from ssmcheck.audit.evaluate import evaluate_task

    log, cell = simulated(workdir, duration)
    tasks = collect_tasks(log, cell)
    for task in tasks[:20]:  # kernel cache loaded, caches warm
        evaluate_task(task)
    cost = np.empty(len(tasks))
    near = np.zeros(len(tasks), dtype=bool)
    for i, task in enumerate(tasks):
        start = time.perf_counter()
        out = evaluate_task(task)
        cost[i] = 1e3 * (time.perf_counter() - start)
        near[i] = out.checked is not None and out.checked.min_distance < HARD_DISTANCE
    at_cloud = np.array([t.cloud_age == 0.0 for t in tasks])
    print(f"engine per cycle (evaluate_task: checked + measured velocity, tool metric), {log.name}:")
    print("| cycles | kind | n | median [ms] | mean [ms] |")
    print("|---|---|---|---|---|")
    for scene, mask in (("all", np.ones_like(near)), (f"hard (min_distance < {HARD_DISTANCE} m)", near)):
        for kind, sel in (("at a cloud", at_cloud), ("between clouds", ~at_cloud)):
            c = cost[mask & sel]
            if c.size:
                print(f"| {scene} | {kind} | {c.size} | {np.median(c):.3f} | {c.mean():.3f} |")
    kernel_split(tasks)


def kernel_split(tasks: list, every: int = 10) -> None:
    """The compiled kernel alone on every `every`-th task (checked velocity): milliseconds per
    call, and the exact pair maxima per call with the kernel's own thresholds and with the
    thresholds set to the call's true maxima (how many pairs the cheap bounds let through)."""
    from ssmcheck.criterion import _kernel
    from ssmcheck.criterion._kernel_solve import _geometry, _solve_pairs
    from ssmcheck.criterion.cells import point_cells
    from ssmcheck.criterion.engine import _compiled_segment_terms

    kernel = _kernel.numba_kernel()
    if kernel is None:
        print(f"kernel split: numba unavailable ({_kernel.unavailable_reason()})")
        return
    c = np.ascontiguousarray
    calls = []
    for t in tasks[::every]:
        k = t.constants
        seg, M_s = _compiled_segment_terms(kernel, t.state, t.checked)
        C, mh = c(k.C_table[t.region], dtype=float), c(k.mh_table[t.region], dtype=float)
        values, index = np.unique(mh, return_inverse=True)
        segs = (c(seg.r_a), c(seg.L), c(seg.w_a), c(seg.dw), c(seg.M_aa), M_s, c(seg.M_dd))
        calls.append((segs, c(t.points, dtype=float), C, mh, values, index.reshape(-1).astype(np.int64), k))

    def one(call):
        segs, pts, C, mh, values, index, k = call
        return kernel.cycle(*segs, pts, C, mh, k.stopping_time, k.d_min, True, values, index)

    cells = {id(call): point_cells(call[1]) for call in calls}
    regions = {
        id(call): kernel.cell_regions(call[2], call[3], call[5], call[4].shape[0], cell.order, cell.starts)
        for call in calls
        for cell in (cells[id(call)],)
    }

    def by_cells(call):
        segs, pts, C, mh, values, index, k = call
        return kernel.cycle_cells(
            *segs,
            pts,
            C,
            mh,
            k.stopping_time,
            k.d_min,
            values,
            index,
            *cells[id(call)],
            *regions[id(call)],
            -1,
            -1,
        )

    for call in calls[:5]:
        one(call)
        by_cells(call)
    start = time.process_time()
    outs = [one(call) for call in calls]
    ms = 1e3 * (time.process_time() - start) / len(calls)
    start = time.process_time()
    outs_cells = [by_cells(call) for call in calls]
    ms_cells = 1e3 * (time.process_time() - start) / len(calls)
    assert all(a[:12] == b[:12] or str(a[:12]) == str(b[:12]) for a, b in zip(outs, outs_cells))
    at_true, examined = [], []
    for call, out in zip(calls, outs):
        segs, pts, C, mh, _, _, k = call
        S, P = segs[1].shape[0], pts.shape[0]
        D, amax, est = np.empty((S, P)), np.empty((S, P)), np.empty((S, P))
        _geometry(segs[0], segs[1], segs[2], segs[3], pts, D, amax, C, k.stopping_time, np.ones(S), est)
        thr_c = out[2] * (1 - 1e-6) if out[2] > 0 else -np.inf
        thr_s = out[6] * (1 - 1e-6) if out[6] > 0 else -np.inf
        buffers = (np.zeros(8), np.zeros((8, 8)), np.zeros(24), np.zeros(24), np.zeros(48))
        res = _solve_pairs(*segs, pts, C, mh, k.stopping_time, D, amax, True, thr_c, thr_s, 1, *buffers)
        at_true.append(res[8])
        examined.append(
            cells_examined(segs, cells[id(call)], regions[id(call)][1], k.stopping_time, thr_c, thr_s)
        )
    print(
        f"kernel alone, {len(calls)} calls (CPU time): pair by pair {ms:.3f} ms per call, exact pair "
        f"maxima per call {np.mean([o[13] for o in outs]):.1f} (thresholds set to the true maxima: "
        f"{np.mean(at_true):.1f}); by cells (what the engine runs) {ms_cells:.3f} ms per call, "
        f"{np.mean([o[13] for o in outs_cells]):.1f} exact maxima"
    )
    floors = mass_floor_tightness(calls)
    print(
        f"segment mass floor / smallest eigenvalue of M(s) sampled at 201 s, over the segments that "
        f"get a floor ({floors.size}): min {floors.min():.3f}, median {np.median(floors):.3f}"
    )
    n_cells, n_pairs, all_cells, all_pairs = np.mean(examined, axis=0)
    print(
        f"cells passing the first cull test at the true thresholds: {n_cells:.0f} of {all_cells:.0f} "
        f"(segment, cell), holding {n_pairs:.0f} of {all_pairs:.0f} (segment, point) pairs"
    )


def mass_floor_tightness(calls: list) -> np.ndarray:
    """lam / min over s of lambda_min(M(s)) (201 samples) of every segment with a floor."""
    from ssmcheck.criterion._kernel_mass_floor import segment_mass_floors

    s = np.linspace(0.0, 1.0, 201)[:, None, None]
    out = []
    for segs, *_ in calls:
        Maa, Ms, Mdd = segs[4], segs[5], segs[6]
        lam = segment_mass_floors(Maa, Ms, Mdd)
        for k in np.flatnonzero(lam > 0):
            M = Maa[k] + s * Ms[k] + s * s * Mdd[k]
            out.append(lam[k] / np.linalg.eigvalsh(0.5 * (M + np.transpose(M, (0, 2, 1))))[:, 0].min())
    return np.asarray(out)


def cells_examined(
    segs: tuple, cells, minima: np.ndarray, T: float, thr_c: float, thr_s: float
) -> tuple[int, int, int, int]:
    """(cells, pairs) that pass the kernel's cell test at the given thresholds (SSM alone:
    T A >= thr_s Dlow; combined: T A >= thr_c (Dlow + T C_min sqrt((lam + m_min) Dlow)), or
    Dlow = 0), and all of them."""
    from ssmcheck.criterion._kernel_cell_bounds import _cell_bounds
    from ssmcheck.criterion._kernel_mass_floor import combined_cell_low, segment_mass_floors

    S, G = segs[1].shape[0], cells.radii.size
    Dlow, Dup, A = np.empty((S, G)), np.empty((S, G)), np.empty((S, G))
    _cell_bounds(segs[0], segs[1], segs[2], segs[3], cells.centres, cells.radii, Dlow, Dup, A)
    low_c = combined_cell_low(Dlow, segment_mass_floors(segs[4], segs[5], segs[6]), minima, T)
    passes = (A > 0) & ((Dlow == 0) | (T * A >= thr_s * Dlow) | (T * A >= thr_c * low_c))
    sizes = np.diff(cells.starts)[None, :]
    return int(passes.sum()), int((passes * sizes).sum()), S * G, int(S * sizes.sum())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--durations", type=float, nargs="+", default=[20.0, 60.0])
    ap.add_argument("--jobs", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--workdir", type=Path, default=Path("/tmp/ssmcheck_bench"))
    ap.add_argument("--engine-only", action="store_true", help="part 2 only")
    a = ap.parse_args()
    if not a.engine_only:
        end_to_end(a.workdir, a.durations, a.jobs, a.repeat)
    engine_split(a.workdir, min(a.durations))


if __name__ == "__main__":
    main()
