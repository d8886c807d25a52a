"""The cycles that hold one cloud share its HumanPoints (computed once), and the outcome of
each cycle equals that of a fresh evaluation: the cache changes the cost, never the result."""

from __future__ import annotations

import dataclasses

import numpy as np

from ssmcheck.audit.evaluate import CycleTask, EngineConstants, _HeldCloud, evaluate_task
from ssmcheck.criterion import HumanPoints, RobotState, evaluate_cycle


def constants() -> EngineConstants:
    return EngineConstants(np.array([1.2, 0.4]), np.array([0.0, 0.25]), 0.4, 0.05, True)


def state(shift: float) -> RobotState:
    r_a = np.array([[0.0, 0.0, 0.3 + shift]])
    r_b = np.array([[0.4, 0.0, 0.3 + shift]])
    J = np.zeros((1, 3, 2))
    J[0, 1, 0], J[0, 2, 1] = 1.0, 0.5
    return RobotState(r_a, r_b, J, J.copy(), np.eye(2) * 2.0)


def task(points: np.ndarray, region: np.ndarray, k: EngineConstants, shift: float) -> CycleTask:
    qd = np.array([0.3, -0.2])
    return CycleTask(state(shift), qd, qd * 0.9, points, region, k, None, None, 0.01)


def fresh(t: CycleTask) -> tuple:
    k = t.constants
    h = HumanPoints(t.points.copy(), k.C_table[t.region], k.mh_table[t.region], t.region.copy())
    ev = [
        evaluate_cycle(t.state, v, h, k.stopping_time, k.d_min, cloud_age=t.cloud_age)
        for v in (t.checked, t.measured)
    ]
    return tuple(dataclasses.astuple(e) for e in ev)


def test_one_cloud_one_humanpoints_same_outcomes() -> None:
    rng = np.random.default_rng(3)
    points = rng.normal(scale=0.4, size=(300, 3)) + [0.2, 0.6, 0.3]
    region = rng.integers(0, 2, size=300)
    k = constants()
    tasks = [task(points, region, k, s) for s in np.linspace(0.0, 0.05, 6)]
    held = []
    for t in tasks:
        out = evaluate_task(t)
        held.append(_HeldCloud.last())
        assert out.checked is not None and out.measured is not None
        assert (dataclasses.astuple(out.checked), dataclasses.astuple(out.measured)) == fresh(t)
    assert all(h is held[0] for h in held)


def test_another_cloud_or_cell_is_not_reused() -> None:
    rng = np.random.default_rng(4)
    points = rng.normal(scale=0.4, size=(50, 3)) + [0.2, 0.6, 0.3]
    region = np.zeros(50, dtype=int)
    k = constants()
    evaluate_task(task(points, region, k, 0.0))
    first = _HeldCloud.last()
    for other in (
        task(points.copy(), region, k, 0.0),  # equal values, another cloud
        task(points, np.ones(50, dtype=int), k, 0.0),  # other labels
        task(points, region, constants(), 0.0),  # another cell
    ):
        evaluate_task(other)
        assert _HeldCloud.last() is not first
        held = _HeldCloud.last()
        assert held is not None and np.array_equal(held.C, other.constants.C_table[other.region])
        first = _HeldCloud.last()


def test_each_thread_holds_its_own_cloud() -> None:
    import threading

    rng = np.random.default_rng(5)
    k = constants()
    clouds = [rng.normal(scale=0.4, size=(80, 3)) + [0.2, 0.6, 0.3] for _ in range(2)]
    region = np.zeros(80, dtype=int)
    seen: dict[int, list[bool]] = {0: [], 1: []}
    barrier = threading.Barrier(2)

    def run(i: int) -> None:
        for s in np.linspace(0.0, 0.05, 20):
            barrier.wait()  # interleave the two threads cycle by cycle
            t = task(clouds[i], region, k, float(s))
            evaluate_task(t)
            held = _HeldCloud.last()
            seen[i].append(held is not None and held.points is clouds[i])

    threads = [threading.Thread(target=run, args=(i,)) for i in (0, 1)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert all(seen[0]) and all(seen[1]) and len(seen[0]) == len(seen[1]) == 20
