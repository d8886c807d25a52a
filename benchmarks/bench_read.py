"""Log reading alone: one pass of `Recording.cycles()` (MCAP, decoding, normalising, cycle
assembly; no kinematics, no engine), for before/after comparisons of the reader.

    .venv/bin/python benchmarks/bench_read.py LOG.mcap CELL.toml [--passes 1]

Prints the cycles and, per pass, the process CPU seconds of the pass. Time the whole process
from outside (e.g. /usr/bin/time -v) to compare two trees on the same log.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ssmcheck.config import load_config
from ssmcheck.logs.recording import open_recording
from ssmcheck.robot import RobotModel


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log", type=Path)
    ap.add_argument("cell", type=Path)
    ap.add_argument("--passes", type=int, default=1)
    args = ap.parse_args()
    cfg = load_config(args.cell)
    model = RobotModel.from_config(cfg)
    for _ in range(args.passes):
        t = time.process_time()
        rec = open_recording([args.log], cfg, model.joint_names, model.continuous, model.base_frame)
        n = sum(1 for _ in rec.cycles())
        print(f"{args.log.name}: {n} cycles, reading {time.process_time() - t:.3f} s CPU", flush=True)


if __name__ == "__main__":
    main()
