"""Where a short `verify` spends its start-up: process CPU seconds per phase, in one process.

    .venv/bin/python benchmarks/bench_startup.py LOG.mcap CELL.toml

Phases in the order `ssmcheck verify` meets them: numpy, pandas (the cycles table), the rest
of the command line (ssmcheck.cli and the verify command), the robot model (pinocchio),
the compiled kernel (numba import and its cache, warm-up included), the audit itself.
Time the whole command from outside (e.g. `/usr/bin/time -v .venv/bin/ssmcheck verify ...`)
for the end-to-end figure.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

_last = time.process_time()


def lap(name: str) -> None:
    global _last
    now = time.process_time()
    print(f"{name:<52} {now - _last:6.3f} s CPU", flush=True)
    _last = now


def main() -> None:
    log, cell = Path(sys.argv[1]), Path(sys.argv[2])
    import numpy  # noqa: F401

    lap("numpy")
    import pandas  # noqa: F401

    lap("pandas (and pyarrow, which pandas imports)")
    import ssmcheck.cli
    from ssmcheck.audit import AuditOptions, audit_recording

    ssmcheck.cli.main.commands["verify"]  # noqa: B018 - imports the verify command's module
    lap("ssmcheck.cli, the verify command, ssmcheck.audit")
    from ssmcheck.config import load_config
    from ssmcheck.robot import RobotModel

    cfg = load_config(cell)
    model = RobotModel.from_config(cfg)
    lap("robot model (pinocchio import, model building)")
    from ssmcheck.criterion import _kernel

    _kernel.active_kernel()
    lap(f"engine kernel ({_kernel.active_kernel()}: import, cache load, warm-up)")
    result = audit_recording([log], cfg, model, options=AuditOptions(jobs=1))
    lap(f"audit ({len(result.cycles)} cycles)")


if __name__ == "__main__":
    main()
