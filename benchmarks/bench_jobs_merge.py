"""Issue 17's `--jobs` merge: the typing of a spilled block, and the timeline of a two-job run.

    .venv/bin/python benchmarks/bench_jobs_merge.py [--workdir /tmp/ssmcheck_bench]

Part 1: the rows of the 20 s control-rate log (bench_control_rate's cell; written once into
--workdir) typed in blocks of RowStore.ROW_BLOCK, by the former typing (type_frame(rows_frame
(block))) and by rows.spill_block, alternated 5 times each; ms per block, the best of each.
Part 2: `verify LOG --config CELL -q --jobs 2` of the 60 s log in this process, with
audit_window and merge_outcomes timed (in the forked worker too, through a file): when each
window starts and ends, the merge, the end [s from the start of the run].
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
START = [time.time()]


def typing(workdir: Path) -> None:
    import pyarrow.parquet as pq

    from ssmcheck.audit.rows import RowStore, rows_frame, spill_block
    from ssmcheck.audit.spill import type_frame
    from ssmcheck.cli import main

    sys.path.insert(0, str(HERE))
    from bench_control_rate import simulated

    log, cell = simulated(workdir, 20.0)
    table = Path(tempfile.mkdtemp()) / "cycles.parquet"
    try:
        main(["verify", str(log), "--config", str(cell), "-q", "--cycles", str(table)])
    except SystemExit:
        pass
    frame = pq.read_table(table).to_pandas()
    rows = [{k: (None if v != v else v) for k, v in r.items()} for r in frame.to_dict("records")]
    block = rows[: RowStore.ROW_BLOCK]
    best = {"type_frame(rows_frame)": float("inf"), "spill_block": float("inf")}
    for _ in range(5):
        for name, typed in (
            ("type_frame(rows_frame)", lambda: type_frame(rows_frame(block))),
            ("spill_block", lambda: spill_block(block)),
        ):
            t = time.perf_counter()
            typed()
            best[name] = min(best[name], 1e3 * (time.perf_counter() - t))
    print(
        f"typing one block of {len(block)} rows (best of 5): "
        + ", ".join(f"{k} {v:.1f} ms" for k, v in best.items())
    )


def timeline(workdir: Path) -> None:
    import ssmcheck.audit.windows as windows
    from ssmcheck.cli import main

    sys.path.insert(0, str(HERE))
    from bench_control_rate import simulated

    log, cell = simulated(workdir, 60.0)
    marks = Path(tempfile.mkdtemp()) / "timeline.txt"
    START[0] = time.time()

    def timed(name, f):
        def run(*args, **kwargs):
            t = time.time()
            out = f(*args, **kwargs)
            with open(marks, "a") as fh:
                fh.write(
                    f"{name} (pid {os.getpid()}): {t - START[0]:.2f} -> {time.time() - START[0]:.2f} s\n"
                )
            return out

        return run

    windows.audit_window = timed("window", windows.audit_window)
    windows.merge_outcomes = timed("merge", windows.merge_outcomes)
    out = Path(tempfile.mkdtemp()) / "cycles.parquet"
    try:
        main(["verify", str(log), "--config", str(cell), "-q", "--jobs", "2", "--cycles", str(out)])
    except SystemExit:
        pass
    print(marks.read_text() + f"end: {time.time() - START[0]:.2f} s")


def cli() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workdir", type=Path, default=Path("/tmp/ssmcheck_bench"))
    a = ap.parse_args()
    typing(a.workdir)
    timeline(a.workdir)


if __name__ == "__main__":
    cli()
