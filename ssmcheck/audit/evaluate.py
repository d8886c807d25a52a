"""Per-cycle evaluation: one CycleInput -> the criterion's evaluation(s) of its velocities.

The engine work of a cycle is a picklable CycleTask (it may run in a worker process that has
no robot model: numpy and the criterion only); its outcome is an EngineOutcome. A cycle is a
violation when its utilisation exceeds 1 by more than VIOLATION_TOLERANCE (CONTRACT §4).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..criterion import HumanPoints, RuleParams
from ..criterion.terms import NonRigidSegmentError
from ..criterion.tool_nearest import held_nearest
from ..criterion.types import CycleEvaluation, RobotState
from ..criterion.velocities import evaluate_velocities
from .timeline import CycleInput

#: A cycle is a violation when its utilisation exceeds 1 by more than this (CONTRACT §4).
VIOLATION_TOLERANCE = 1e-9


def is_violation(utilisation: float) -> bool:
    """CONTRACT §4: utilisation > 1 + 1e-9 (inf included)."""
    return bool(utilisation > 1.0 + VIOLATION_TOLERANCE)


@dataclass(frozen=True)
class EngineConstants:
    """What every task of one cell shares: region tables (C [m/s], m_H^-1 [1/kg]), T_s [s],
    d_min [m], whether the engine culls (results identical either way), and the rule with its
    distance budget (None: lucci2020 without budget, the paper's criterion)."""

    C_table: np.ndarray
    mh_table: np.ndarray
    stopping_time: float
    d_min: float
    cull: bool
    rule: RuleParams | None = None


@dataclass(frozen=True)
class CycleTask:
    """The engine work of one cycle (picklable): the state, the checked and (optionally) the
    measured joint velocity, the human points [m] with their region indices, the tool point [m]
    and its velocity [m/s] under the checked velocity (None without a tool pose)."""

    state: RobotState
    checked: np.ndarray
    measured: np.ndarray | None
    points: np.ndarray
    region: np.ndarray
    constants: EngineConstants
    tool_position: np.ndarray | None
    tool_velocity: np.ndarray | None
    cloud_age: float = 0.0  # [s] t - the held cloud's stamp (enters the budget through v_h)


class ToolMetric(NamedTuple):
    """Distance d_tool [m] from the tool to the nearest human point, and n . v_tool [m/s]."""

    distance: float
    speed: float


@dataclass(frozen=True)
class EngineOutcome:
    """The evaluations of the checked and the measured velocity, or the error that stopped
    them (then both None), and the tool metric (None without a tool pose or points)."""

    checked: CycleEvaluation | None
    measured: CycleEvaluation | None
    error: str | None
    tool: ToolMetric | None


def cycle_task(inp: CycleInput, constants: EngineConstants) -> CycleTask | None:
    """The engine task of a checkable input (None for an unverifiable one)."""
    if inp.reason is not None or inp.state is None or inp.checked is None or inp.humans is None:
        return None
    tool_position, tool_velocity = (None, None)
    if inp.tool is not None:
        tool_position, tool_velocity = inp.tool.position, inp.tool.jacobian @ inp.checked
    return CycleTask(
        inp.state,
        inp.checked,
        inp.measured,
        inp.humans.points,
        inp.humans.region,
        constants,
        tool_position,
        tool_velocity,
        0.0 if inp.cycle.cloud_age is None else max(0.0, float(inp.cycle.cloud_age)),
    )


def tool_metric(
    points: np.ndarray, tool_position: np.ndarray | None, tool_velocity: np.ndarray | None
) -> ToolMetric | None:
    """d_tool [m] and n . v_tool [m/s] to the human point nearest the tool (CONTRACT §4, r)."""
    if tool_position is None or tool_velocity is None or len(points) == 0:
        return None
    i, d_tool = held_nearest(points, tool_position)  # nearest_point's, the cloud held per thread
    if not d_tool > 0:
        return ToolMetric(d_tool, math.nan)
    diff = np.asarray(points[i], dtype=float) - tool_position
    return ToolMetric(d_tool, float((diff / d_tool) @ tool_velocity))


class _HeldCloud:
    """The HumanPoints of the last cloud evaluated in this thread. The cycles that hold one
    cloud share its arrays (one object, also after pickling a batch), so the region gathers
    and what the criterion caches per cloud (finiteness, the far-point bound, the m_H^-1
    groups) are computed once per cloud instead of once per cycle. One slot per thread (a
    fleet worker may run several audits in threads), stored and read as one tuple."""

    _slot = threading.local()

    @classmethod
    def of(cls, task: CycleTask) -> HumanPoints:
        entry = getattr(cls._slot, "entry", None)
        if (
            entry is not None
            and entry[0] is task.points
            and entry[1] is task.region
            and entry[2] is task.constants
        ):
            return entry[3]
        k = task.constants
        humans = HumanPoints(
            points=task.points, C=k.C_table[task.region], mh_inv=k.mh_table[task.region], region=task.region
        )
        cls._slot.entry = (task.points, task.region, task.constants, humans)
        return humans

    @classmethod
    def last(cls) -> HumanPoints | None:
        """This thread's held HumanPoints (tests)."""
        entry = getattr(cls._slot, "entry", None)
        return None if entry is None else entry[3]


def evaluate_task(task: CycleTask) -> EngineOutcome:
    """The criterion on the checked (and measured) velocity of one cycle."""
    humans = _HeldCloud.of(task)
    tool = tool_metric(task.points, task.tool_position, task.tool_velocity)
    velocities = [task.checked] if task.measured is None else [task.checked, task.measured]
    k = task.constants
    try:  # one call: the state's checks and blocks are shared by both velocities
        evs = evaluate_velocities(
            task.state,
            velocities,
            humans,
            k.stopping_time,
            k.d_min,
            cull=k.cull,
            rule=k.rule,
            cloud_age=task.cloud_age,
        )
    # numeric trouble in the input is unverifiable (NonFiniteError is a FloatingPointError);
    # anything else is a bug and reaches the CLI as an internal error (exit 4)
    except (NonRigidSegmentError, FloatingPointError, np.linalg.LinAlgError) as exc:
        return EngineOutcome(None, None, f"engine could not evaluate: {exc}", None)
    return EngineOutcome(evs[0], evs[1] if len(evs) > 1 else None, None, tool)


def evaluate_batch(tasks: Sequence[CycleTask]) -> list[EngineOutcome]:
    """evaluate_task over a batch (the unit of work sent to an engine worker)."""
    return [evaluate_task(t) for t in tasks]
