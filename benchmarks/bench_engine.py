"""Engine benchmark: time per cycle of evaluate_cycle on a real Panda and a body-shaped cloud.

    .venv/bin/python benchmarks/bench_engine.py                 # full table, both kernels
    .venv/bin/python benchmarks/bench_engine.py --quick         # 5k points x 6 segments only
    .venv/bin/python benchmarks/bench_engine.py --jit           # numba compile / cache-load cost

The robot is the example-robot-data Panda through ssmcheck.robot.RobotModel (pinocchio), with
segments between consecutive joint origins (3, 6 or 9 of them; the 9 include the two zero-length
ones, link1->link2 and link5->link6). The human is a standing operator made of capsules (head,
neck, torso, pelvis, arms, hands, legs), sampled uniformly on its surface, labelled by body
region (quasi-static ISO/TS 15066 limits). Typical scene: the operator 0.3-1 m from the robot,
arms down. Hard scene: the operator within reach, right hand at the tool, the robot moving toward
them (most pairs approaching). Each figure is the median over many cycles (16 jittered clouds).
This is a script, not a test.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ssmcheck.criterion import HumanPoints, _kernel, evaluate_cycle  # noqa: E402
from ssmcheck.criterion.regions import ISO_TS_15066_TABLE, region_constant  # noqa: E402

SEGMENTS = {
    9: [(f"panda_link{i}", f"panda_link{i + 1}") for i in range(8)] + [("panda_link8", "panda_hand_tcp")],
    6: [
        ("panda_link0", "panda_link1"),
        ("panda_link2", "panda_link3"),
        ("panda_link3", "panda_link4"),
        ("panda_link4", "panda_link5"),
        ("panda_link6", "panda_link7"),
        ("panda_link7", "panda_hand_tcp"),
    ],
    3: [("panda_link2", "panda_link3"), ("panda_link4", "panda_link5"), ("panda_link7", "panda_hand_tcp")],
}
Q = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])  # [rad] arm forward, tool at x ~ 0.48 m
QD = {
    "typical": np.array([0.3, 0.6, 0.2, 0.8, 0.3, -0.5, 0.5]),  # [rad/s]
    "hard": np.array([0.1, 0.7, 0.0, 1.0, 0.0, -0.6, 0.3]),
}
T_S, D_MIN = 0.25, 0.05  # [s], [m]


def body_capsules(x: float, reach: bool) -> list[tuple[np.ndarray, np.ndarray, float, str]]:
    """Capsules (a, b, radius [m], region) of an operator standing at x [m] facing -x."""

    def P(px, py, pz):
        return np.array([x + px, py, pz])

    caps = [
        (P(0, 0, 1.62), P(0, 0, 1.68), 0.10, "skull_forehead"),
        (P(0, 0, 1.45), P(0, 0, 1.55), 0.06, "neck"),
        (P(0, 0, 1.05), P(0, 0, 1.35), 0.16, "chest"),
        (P(0, 0, 0.85), P(0, 0, 1.00), 0.15, "pelvis"),
    ]
    for side in (-1.0, 1.0):
        sh = P(0, 0.21 * side, 1.40)
        if reach and side < 0:  # right arm reaching to the tool
            el, wr, ha = P(-0.20, -0.18, 1.15), P(-0.42, -0.08, 0.78), P(-0.52, -0.04, 0.68)
        else:
            el, wr, ha = P(0, 0.24 * side, 1.12), P(0, 0.25 * side, 0.86), P(0, 0.25 * side, 0.78)
        caps += [
            (sh, el, 0.05, "upper_arm"),
            (el, wr, 0.04, "lower_arm"),
            (wr, ha, 0.04, "hand"),
            (P(0, 0.10 * side, 0.85), P(0, 0.10 * side, 0.47), 0.08, "thigh"),
            (P(0, 0.10 * side, 0.45), P(0, 0.10 * side, 0.06), 0.06, "lower_leg"),
        ]
    return caps


def sample_surface(caps, n: int, rng: np.random.Generator):
    """n points uniformly on the union of capsule surfaces (cylinder + two hemispheres each)."""
    area = np.array([2 * np.pi * r * np.linalg.norm(b - a) + 4 * np.pi * r * r for a, b, r, _ in caps])
    which = rng.choice(len(caps), n, p=area / area.sum())
    pts = np.empty((n, 3))
    names = sorted(ISO_TS_15066_TABLE)
    region = np.empty(n, dtype=int)
    for i, (a, b, r, name) in enumerate(caps):
        k = np.nonzero(which == i)[0]
        axis = b - a
        length = np.linalg.norm(axis)
        u = axis / length if length > 0 else np.array([0.0, 0.0, 1.0])
        v = np.cross(u, [1.0, 0, 0] if abs(u[0]) < 0.9 else [0, 1.0, 0])
        v /= np.linalg.norm(v)
        w = np.cross(u, v)
        on_cyl = rng.uniform(0, 1, k.size) < (2 * np.pi * r * length) / area[i]
        t = rng.uniform(0, 1, k.size)
        ang = rng.uniform(0, 2 * np.pi, k.size)
        radial = np.cos(ang)[:, None] * v + np.sin(ang)[:, None] * w
        cyl = a + t[:, None] * axis + r * radial
        d = rng.normal(size=(k.size, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        end = np.where((d @ u)[:, None] > 0, b, a)
        pts[k] = np.where(on_cyl[:, None], cyl, end + r * d)
        region[k] = names.index(name)
    return pts, region


def human_points(pts, region) -> HumanPoints:
    names = sorted(ISO_TS_15066_TABLE)
    C_of = np.array([region_constant(ISO_TS_15066_TABLE[n], "quasi-static", 1.0) for n in names])
    return HumanPoints(pts, C_of[region], np.zeros(len(pts)), region)


def scene(name: str, n_points: int, seed: int, jitter: int = 16) -> list[HumanPoints]:
    """jitter clouds of one scene (operator moved by a few mm between them)."""
    rng = np.random.default_rng(seed)
    x = 1.15 if name == "typical" else 0.78
    out = []
    for _ in range(jitter):
        caps = body_capsules(x + rng.uniform(-0.01, 0.01), reach=(name == "hard"))
        out.append(human_points(*sample_surface(caps, n_points, rng)))
    return out


def panda_state(n_segments: int):
    from ssmcheck.robot import RobotModel

    model = RobotModel.from_builtin("panda", segments=SEGMENTS[n_segments])
    q = np.zeros(len(model.joint_names))
    q[:7] = Q
    qd = np.zeros(len(model.joint_names))
    return model.state(q), qd


def time_cycles(state, qd, clouds, budget: float, min_runs: int = 10, max_runs: int = 400):
    """Median [ms] per evaluate_cycle, after one warm-up call; also the evaluation of cloud 0."""
    ev = evaluate_cycle(state, qd, clouds[0], T_S, D_MIN)
    first = ev
    times: list[float] = []
    start = time.perf_counter()
    while len(times) < max_runs and (len(times) < min_runs or time.perf_counter() - start < budget):
        h = clouds[len(times) % len(clouds)]
        t0 = time.perf_counter()
        ev = evaluate_cycle(state, qd, h, T_S, D_MIN)
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times), len(times), first


def active_fraction(state, qd, h) -> float:
    """Fraction of (segment, point) pairs with an approaching end (alpha > 0 somewhere)."""
    from ssmcheck.criterion.engine import PairGeometry
    from ssmcheck.criterion.terms import segment_terms

    pairs = PairGeometry.build(segment_terms(state, qd), np.asarray(h.points, float))
    return float(np.mean(pairs.a_max > 0))


def table(args) -> None:
    kernels = args.kernels.split(",")
    print(f"# engine benchmark: T_s = {T_S} s, d_min = {D_MIN} m, median ms per cycle")
    print(
        "| kernel | scene | segments | points | ms/cycle | runs | min distance [m] | active pairs | utilisation (cloud 0) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    states = {S: panda_state(S) for S in args.segments}
    for name in ("typical", "hard"):
        for P in args.points:
            clouds = scene(name, P, seed=P)
            for S in args.segments:
                state, qd = states[S]
                qd = qd.copy()
                qd[:7] = QD[name]
                frac = active_fraction(state, qd, clouds[0])
                for kernel in kernels:
                    _kernel.set_kernel(kernel)
                    budget = args.budget if kernel == "numba" else min(args.budget, 2.0)
                    ms, runs, ev = time_cycles(state, qd, clouds, budget, min_runs=5 if P >= 20000 else 10)
                    print(
                        f"| {_kernel.active_kernel()} | {name} | {S} | {P} | {ms:.3f} | {runs} | "
                        f"{ev.min_distance:.3f} | {frac:.0%} | {ev.utilisation:.4f} |",
                        flush=True,
                    )


JIT_PROBE = """
import time, numpy as np
t0 = time.perf_counter()
from ssmcheck.criterion import evaluate_cycle, RobotState, HumanPoints, _kernel
t1 = time.perf_counter()
rng = np.random.default_rng(0)
S, n = 2, 7
L = rng.normal(size=(S, 3)) * 0.2
st = RobotState(np.zeros((S, 3)), L, np.zeros((S, 3, n)), np.zeros((S, 3, n)), np.eye(n))
h = HumanPoints(rng.normal(size=(10, 3)), np.ones(10), np.zeros(10), np.zeros(10, int))
evaluate_cycle(st, np.ones(n), h, 0.25, 0.05)
t2 = time.perf_counter()
evaluate_cycle(st, np.ones(n), h, 0.25, 0.05)
t3 = time.perf_counter()
print(_kernel.active_kernel(), f"{t1 - t0:.3f} {t2 - t1:.3f} {1e3 * (t3 - t2):.3f}")
"""


def jit_cost() -> None:
    """Cold compile (empty NUMBA_CACHE_DIR), then cache load, each in a fresh interpreter."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("cold (compile, fills the cache)", "warm (loads the cache)", "warm again"):
            out = subprocess.run(
                [sys.executable, "-c", JIT_PROBE],
                env=env,
                cwd=ROOT,
                check=True,
                capture_output=True,
                text=True,
            ).stdout.split()
            print(
                f"{label}: kernel {out[0]}, import {out[1]} s, first cycle {out[2]} s, "
                f"second cycle {out[3]} ms"
            )
    env = dict(os.environ, SSMCHECK_KERNEL="numpy")
    out = subprocess.run(
        [sys.executable, "-c", JIT_PROBE], env=env, cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout.split()
    print(f"numpy kernel: import {out[1]} s, first cycle {out[2]} s, second cycle {out[3]} ms")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--kernels", default="numba,numpy")
    ap.add_argument("--points", default="1000,5000,20000,100000")
    ap.add_argument("--segments", default="3,6,9")
    ap.add_argument("--budget", type=float, default=1.0, help="seconds of timing per row (numba)")
    ap.add_argument("--quick", action="store_true", help="5,000 points x 6 segments only")
    ap.add_argument("--jit", action="store_true", help="measure numba compile and cache-load cost")
    args = ap.parse_args()
    if args.quick:
        args.points, args.segments = "5000", "6"
    args.points = [int(p) for p in args.points.split(",")]
    args.segments = [int(s) for s in args.segments.split(",")]
    print(f"# nproc {os.cpu_count()}, OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '(unset)')}")
    if args.jit:
        jit_cost()
        return
    table(args)


if __name__ == "__main__":
    main()
