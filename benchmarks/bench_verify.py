"""End-to-end `verify` throughput and memory on simulated Panda logs (issue 8).

    .venv/bin/python benchmarks/bench_verify.py [--duration 60] [--cloud-rate 30] [--jobs 1 2] [--rrd]
                                                [--memory-scaling] [--state-rate 200]

--state-rate sets the joint-state and joint-command rate [Hz] of the simulated log (the
simulator publishes both at every control tick); every state and command stamp is a cycle
(CONTRACT §3). The "control rate" figure of docs/performance.md:
`--duration 60 --cloud-rate 10 --state-rate 200 --jobs 1` (5,000-6,000 points per cloud).

--memory-scaling also measures the same log made 10x longer by benchmarks/stretch_log.py
(repeated with shifted stamps).

Each log is written once by `ssmcheck simulate --scenario handover --policy mixed` (5,000-6,000
human points per cloud, the Panda's derived segments) into /tmp/ssmcheck_bench/. Each
measurement runs in a fresh process: the audit (decode, kinematics, engine, cycles table) is
timed inside it, peak RSS is that process's ru_maxrss, and the whole command's wall time
(imports and start-up included) is reported too.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
OUT = Path("/tmp/ssmcheck_bench")

CHILD = r"""
import json, resource, sys, time
from pathlib import Path
from ssmcheck.audit import AuditOptions, audit_recording
from ssmcheck.config import load_config
from ssmcheck.robot import RobotModel
log, cell, jobs, rrd = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
cfg = load_config(cell); model = RobotModel.from_config(cfg)
sinks = []
if rrd != "-":
    from ssmcheck.rerun_rec import RerunSink
    sinks.append(RerunSink(Path(rrd), cfg, model))
t0 = time.perf_counter()
result = audit_recording([Path(log)], cfg, model, sinks=sinks, options=AuditOptions(jobs=jobs))
dt = time.perf_counter() - t0
events = result.event_counts()
print(json.dumps({"cycles": len(result.cycles), "seconds": dt, "exit": result.exit_status, "events": events,
                  "duration_s": float(result.cycles["t"].max() - result.cycles["t"].min()),
                  "points": float(result.cycles["n_points"].mean()),
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


SIMULATE = r"""
import sys
from ssmcheck.simulate.run import SimSpec, simulate
out, duration, cloud_rate, state_rate = sys.argv[1], *map(float, sys.argv[2:5])
simulate(SimSpec(scenario="handover", policy="mixed", seed=1, duration=duration,
                 cloud_rate=cloud_rate, state_rate=state_rate), out)
"""


def ensure_log(duration: float, rate: float, state_rate: float = 200.0) -> tuple[Path, Path]:
    OUT.mkdir(exist_ok=True)
    suffix = "" if state_rate == 200.0 else f"_{state_rate:g}hz_states"
    log = OUT / f"handover_{duration:g}s_{rate:g}hz{suffix}.mcap"
    if not log.exists():
        t = time.perf_counter()
        subprocess.run(
            [sys.executable, "-c", SIMULATE, str(log), str(duration), str(rate), str(state_rate)], check=True
        )
        print(f"simulated {log.name} in {time.perf_counter() - t:.1f} s", flush=True)
    return log, log.with_suffix(".toml")


def measure(log: Path, cell: Path, jobs: int, rrd: bool) -> dict:
    rrd_path = str(OUT / "bench.rrd") if rrd else "-"
    t = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", CHILD, str(log), str(cell), str(jobs), rrd_path],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    wall = time.perf_counter() - t
    m = json.loads(out.strip().splitlines()[-1])
    m.update(wall=wall, jobs=jobs, rrd=rrd, log=log.name)
    m["cycles_per_s"] = m["cycles"] / m["seconds"]
    m["realtime_factor"] = m["duration_s"] / m["seconds"]
    return m


def show(m: dict) -> None:
    print(
        f"{m['log']:<28} jobs={m['jobs']} rrd={'yes' if m['rrd'] else 'no ':<3} cycles={m['cycles']:>6} "
        f"(commands {m['events']['command']}, states {m['events']['state']}, clouds {m['events']['cloud']}) "
        f"points/cloud={m['points']:.0f}  audit {m['seconds']:.2f} s = {m['cycles_per_s']:.0f} cycles/s "
        f"({m['realtime_factor']:.1f}x real time)  whole command {m['wall']:.2f} s  "
        f"peak RSS {m['peak_rss_mb']:.0f} MB",
        flush=True,
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--cloud-rate", type=float, default=30.0)
    ap.add_argument("--jobs", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--rrd", action="store_true", help="also measure with --rrd (default decimation)")
    ap.add_argument("--memory-scaling", action="store_true", help="also a 10x longer log: peak RSS")
    ap.add_argument("--state-rate", type=float, default=200.0, help="joint state and command rate [Hz]")
    args = ap.parse_args()
    log, cell = ensure_log(args.duration, args.cloud_rate, args.state_rate)
    results = []
    for jobs in args.jobs:
        results.append(measure(log, cell, jobs, False))
        show(results[-1])
    if args.rrd:
        results.append(measure(log, cell, 1, True))
        show(results[-1])
        base = results[0]["seconds"]
        print(f"--rrd adds {100 * (results[-1]['seconds'] / base - 1):.0f} % to the audit time")
    if len(args.jobs) > 1:
        one = next(r for r in results if r["jobs"] == 1 and not r["rrd"])
        for r in results:
            if r["jobs"] > 1 and not r["rrd"]:
                print(f"speed-up with --jobs {r['jobs']}: {one['seconds'] / r['seconds']:.2f}x")
    if args.memory_scaling:
        long_log = log.with_name(log.stem + "_x10.mcap")
        if not long_log.exists():
            sys.path.insert(0, str(REPO / "benchmarks"))
            from stretch_log import stretch

            stretch(log, long_log, 10)
        m = measure(long_log, cell, 1, False)
        show(m)
        print(f"peak RSS 10x longer log / log: {m['peak_rss_mb'] / results[0]['peak_rss_mb']:.2f}")


if __name__ == "__main__":
    main()
