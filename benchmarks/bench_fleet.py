"""`ssmcheck fleet`: a cold run (every recording audited) vs an unchanged re-run (the cache).

    .venv/bin/python benchmarks/bench_fleet.py [--recordings 16] [--duration 20] [--repeat 3]
                                               [--workers 2] [--runs 1] [--no-reports]

One log is simulated once (`ssmcheck simulate --scenario handover --policy mixed --seed 1
--cloud-rate 30`, ~5,600 points per cloud) into /tmp/ssmcheck_bench/, made --repeat times
longer by benchmarks/stretch_log.py, and copied into a fleet of --recordings recordings in
two cell folders (cell.toml each). Each measurement is the wall time of the whole command in a
fresh process (`python -m ssmcheck fleet DIR -o OUT --workers W -q`): "cold" with a new,
empty cache (audits everything, fills the cache), "cached" the same command again. The cached
run must audit nothing (fleet.json run.audited == 0) and write the same results.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
OUT = Path("/tmp/ssmcheck_bench")


def ensure_log(duration: float, repeat: int) -> tuple[Path, Path]:
    OUT.mkdir(exist_ok=True)
    base = OUT / f"fleet_handover_{duration:g}s_30hz.mcap"
    if not base.exists():
        cmd = [sys.executable, "-m", "ssmcheck", "simulate", "-o", str(base), "--scenario", "handover"]
        cmd += ["--policy", "mixed", "--seed", "1", "--duration", str(duration), "--cloud-rate", "30"]
        subprocess.run(cmd, check=True)
    if repeat <= 1:
        return base, base.with_suffix(".toml")
    long = base.with_name(f"{base.stem}_x{repeat}.mcap")
    if not long.exists():
        cmd = [sys.executable, str(REPO / "benchmarks" / "stretch_log.py"), str(base), str(long)]
        subprocess.run([*cmd, "--repeat", str(repeat)], check=True)
    return long, base.with_suffix(".toml")


def make_fleet(log: Path, cell: Path, n: int) -> Path:
    root = OUT / f"fleet_{n}x_{log.stem}"
    if root.exists():
        shutil.rmtree(root)
    for k in range(n):
        folder = root / f"cell_{k % 2}"
        folder.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(cell, folder / "cell.toml")
        shutil.copyfile(log, folder / f"rec_{k:03d}.mcap")
    return root


def fleet(root: Path, out: Path, cache: Path, workers: int, reports: bool) -> tuple[float, dict]:
    cmd = [sys.executable, "-m", "ssmcheck", "fleet", str(root), "-o", str(out), "--cache", str(cache)]
    cmd += ["--workers", str(workers), "-q"] + ([] if reports else ["--no-reports"])
    t = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t
    if done.returncode not in (0, 1, 3):
        raise SystemExit(f"fleet failed ({done.returncode}): {done.stderr}")
    return wall, json.loads((out / "fleet.json").read_text(encoding="utf-8"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--recordings", type=int, default=16)
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=3, help="stretch the simulated log this many times")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--no-reports", action="store_true")
    args = ap.parse_args()
    log, cell = ensure_log(args.duration, args.repeat)
    root = make_fleet(log, cell, args.recordings)
    for run in range(args.runs):
        cache, out = OUT / "fleet_cache", OUT / "fleet_out"
        for folder in (cache, out):
            shutil.rmtree(folder, ignore_errors=True)
        cold, doc = fleet(root, out, cache, args.workers, not args.no_reports)
        warm, again = fleet(root, out, cache, args.workers, not args.no_reports)
        same = {k: v for k, v in doc.items() if k != "run"} == {k: v for k, v in again.items() if k != "run"}
        print(
            json.dumps(
                {
                    "run": run + 1,
                    "recordings": args.recordings,
                    "cycles": doc["totals"]["cycles"],
                    "log_s": args.duration * args.repeat,
                    "workers": args.workers,
                    "reports": not args.no_reports,
                    "cold_s": round(cold, 2),
                    "cached_s": round(warm, 2),
                    "speed_up": round(cold / warm, 1),
                    "cached_audited": again["run"]["audited"],
                    "cached_executor": again["run"]["executor"]["executor"],
                    "same_results": same,
                }
            ),
            flush=True,
        )


if __name__ == "__main__":
    main()
