"""Log reading alone: one pass of `Recording.cycles()` (MCAP, decoding, normalising, cycle
assembly; no kinematics, no engine), for before/after comparisons of the reader.

    .venv/bin/python benchmarks/bench_read.py LOG.mcap CELL.toml [--passes 1] [--digest]

Prints the cycles and, per pass, the process CPU seconds of the pass; --digest also prints a
SHA-256 over every cycle's fields (arrays bit for bit) and the RecordingInfo, so that two trees
can be shown to read the same log to the same cycles. Time the whole process from outside
(e.g. /usr/bin/time -v, several runs, the median) to compare two trees on the same log, e.g.
a 60 s control-rate log (200 Hz states and commands, 10 Hz clouds) of
`ssmcheck simulate -o h60.mcap --scenario handover --policy mixed --seed 1 --duration 60 --cloud-rate 10`.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import time
from pathlib import Path

import numpy as np

from ssmcheck.config import load_config
from ssmcheck.logs.recording import open_recording
from ssmcheck.robot import RobotModel


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log", type=Path)
    ap.add_argument("cell", type=Path)
    ap.add_argument("--passes", type=int, default=1)
    ap.add_argument("--digest", action="store_true", help="print a digest of the cycles and info")
    args = ap.parse_args()
    cfg = load_config(args.cell)
    model = RobotModel.from_config(cfg)
    for _ in range(args.passes):
        t = time.process_time()
        rec = open_recording([args.log], cfg, model.joint_names, model.continuous, model.base_frame)
        digest = hashlib.sha256() if args.digest else None
        n = 0
        for c in rec.cycles():
            n += 1
            if digest is not None:
                _update(digest, c)
        print(f"{args.log.name}: {n} cycles, reading {time.process_time() - t:.3f} s CPU", flush=True)
        if digest is not None:
            digest.update(repr(rec.info).encode())
            print(f"digest of cycles and info: {digest.hexdigest()}")


def _update(digest: hashlib._Hash, cycle: object) -> None:
    for f in dataclasses.fields(cycle):  # type: ignore[arg-type]
        v = getattr(cycle, f.name)
        raw = (
            f"{v.dtype}{v.shape}".encode() + np.ascontiguousarray(v).tobytes()
            if isinstance(v, np.ndarray)
            else repr(v).encode()
        )
        digest.update(f.name.encode() + raw)


if __name__ == "__main__":
    main()
