"""evaluate_task: both velocities of a cycle in one criterion call, the same outcome as one
evaluate_cycle per velocity (results, the error text of the first velocity that fails, a
cycle without a measured velocity)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ssmcheck.audit.evaluate import CycleTask, EngineConstants, evaluate_task
from ssmcheck.criterion import HumanPoints, RobotState, evaluate_cycle
from ssmcheck.criterion.rules import RuleParams


def state() -> RobotState:
    r_a = np.array([[0.0, 0.0, 0.3]])
    r_b = np.array([[0.4, 0.0, 0.3]])
    J = np.zeros((1, 3, 2))
    J[0, 1, 0], J[0, 2, 1] = 1.0, 0.5
    return RobotState(r_a, r_b, J, J.copy(), np.eye(2) * 2.0)


POINTS = np.array([[0.2, 0.5, 0.3], [0.3, 0.25, 0.35], [0.1, -0.4, 0.2]])
REGION = np.array([0, 1, 1])


def task(checked: np.ndarray, measured: np.ndarray | None, rule: RuleParams | None = None) -> CycleTask:
    k = EngineConstants(np.array([1.2, 0.4]), np.array([0.0, 0.25]), 0.4, 0.05, True, rule)
    return CycleTask(state(), checked, measured, POINTS, REGION, k, None, None, 0.02)


def one_by_one(t: CycleTask, qd: np.ndarray):
    k = t.constants
    h = HumanPoints(t.points, k.C_table[t.region], k.mh_table[t.region], t.region)
    return evaluate_cycle(
        t.state, qd, h, k.stopping_time, k.d_min, cull=k.cull, rule=k.rule, cloud_age=t.cloud_age
    )


def test_both_velocities_as_one_by_one() -> None:
    qd = np.array([0.3, -0.2])
    for rule in (None, RuleParams(stopping_time=0.4, human_speed_near=0.2, human_speed_far=0.2)):
        t = task(qd, qd * 0.8, rule)
        out = evaluate_task(t)
        assert out.error is None and out.checked is not None and out.measured is not None
        assert out.checked.binding is not None
        assert dataclasses.astuple(out.checked) == dataclasses.astuple(one_by_one(t, qd))
        assert dataclasses.astuple(out.measured) == dataclasses.astuple(one_by_one(t, qd * 0.8))


def test_no_measured_velocity() -> None:
    qd = np.array([0.3, -0.2])
    out = evaluate_task(task(qd, None))
    assert out.measured is None and out.checked is not None
    assert dataclasses.astuple(out.checked) == dataclasses.astuple(one_by_one(task(qd, None), qd))


def test_the_first_failing_velocity_names_the_error() -> None:
    good, bad = np.array([0.3, -0.2]), np.array([math.nan, 0.0])
    for checked, measured in ((good, bad), (bad, good), (good * 1e308, good)):
        out = evaluate_task(task(checked, measured))
        try:
            for qd in (checked, measured):
                one_by_one(task(checked, measured), qd)
        except FloatingPointError as exc:
            expected = f"engine could not evaluate: {exc}"
        else:
            expected = None
        assert out.error == expected
        assert (out.checked is None) == (expected is not None)
    assert evaluate_task(task(good, bad)).error == "engine could not evaluate: non-finite input qd"
