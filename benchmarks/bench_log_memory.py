"""Peak memory of reading a ~1 GB ROS 2 log through open_recording (target < 500 MB RSS).

    .venv/bin/python benchmarks/bench_log_memory.py [--size-gb 1.0] [--out /tmp/ssmcheck_bench.mcap]

Writes the log (100 Hz joint states and commands, 10 Hz PointCloud2 of 50 000 points, no
chunk compression, 1 MiB chunks, as `ros2 bag record -s mcap` writes by default), then reads
it in a fresh process and reports that process's peak RSS and the throughput.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "logs"))
POINTS = 50_000


def write(out: Path, size_gb: float) -> None:
    from logwriter import JOINT_STATE_DEF, PANDA, POINT_CLOUD2_DEF, T0, cloud_msg, stamp, traj, traj_d
    from mcap.writer import CompressionType
    from mcap_ros2.writer import Writer

    point_bytes = 3 * 4 + 2 + 3
    seconds = size_gb * 1e9 / (10 * POINTS * point_bytes)
    rng = np.random.default_rng(0)
    xyz = rng.uniform(-1, 1, (POINTS, 3))
    label = np.where(np.arange(POINTS) % 2, 3, 0)
    w = Writer(str(out), compression=CompressionType.NONE)
    js = w.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_DEF)
    pc = w.register_msgdef("sensor_msgs/msg/PointCloud2", POINT_CLOUD2_DEF)
    for k in range(int(seconds * 100) + 1):
        t, ns = k / 100, T0 + k * 10_000_000
        msg = {
            "header": {"stamp": stamp(ns), "frame_id": ""},
            "name": PANDA,
            "position": list(traj(t, 7)),
            "velocity": list(traj_d(t, 7)),
            "effort": [],
        }
        w.write_message("/joint_states", js, msg, log_time=ns)
        w.write_message("/joint_command", js, {**msg, "position": []}, log_time=ns)
        if k % 10 == 0:
            w.write_message(
                "/human/points", pc, cloud_msg(ns, "panda_link0", xyz, label), log_time=ns + 20_000_000
            )
    w.finish()


def read(path: Path) -> None:
    from logwriter import PANDA, cell

    from ssmcheck.logs import open_recording

    t = time.perf_counter()
    rec = open_recording([path], cell(), PANDA, [False] * 7)
    n = bad = pts = 0
    for c in rec.cycles():
        n += 1
        bad += c.reason is not None
        pts += len(c.points)
    dt = time.perf_counter() - t
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    size = path.stat().st_size / 1e6
    print(
        f"read {size:.0f} MB: {n} cycles ({bad} unverifiable), {pts} points in {dt:.1f} s "
        f"({size / dt:.0f} MB/s); peak RSS {rss:.0f} MB; damage {rec.info.damage}"
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--size-gb", type=float, default=1.0)
    ap.add_argument("--out", type=Path, default=Path("/tmp/ssmcheck_bench.mcap"))
    ap.add_argument("--read-only", action="store_true")
    ap.add_argument("--keep", action="store_true")
    a = ap.parse_args()
    if a.read_only:
        read(a.out)
        return
    t = time.perf_counter()
    write(a.out, a.size_gb)
    print(f"wrote {a.out} ({a.out.stat().st_size / 1e6:.0f} MB) in {time.perf_counter() - t:.1f} s")
    subprocess.run(
        [sys.executable, __file__, "--read-only", "--out", str(a.out)],
        check=True,
        cwd=REPO,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    if not a.keep:
        a.out.unlink()


if __name__ == "__main__":
    main()
