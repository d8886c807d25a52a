"""The cycle timeline: which instants are checked, with what robot state, command and cloud.

Opens the recording (logs' cycle stream: one cycle per human-cloud message, CONTRACT §3) and
turns each batch of cycles into typed CycleInputs: the robot state and tool pose (computed in
one batch through the model), the checked joint velocity and where it came from, the measured
velocity also checked, the human points with their region constants, or why the instant cannot
be checked.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..config import CellConfig
from ..criterion import HumanPoints
from ..criterion.types import RobotState
from ..logs import Recording, open_recording
from ..logs.plausibility import JointLimits
from ..logs.types import Cycle, RecordingInfo
from ..logs.windowing import Window

if TYPE_CHECKING:
    from ..robot import RobotModel


class ToolPose(NamedTuple):
    """The tool point at one configuration: position (3,) [m], positional Jacobian (3, n)."""

    position: np.ndarray
    jacobian: np.ndarray


@dataclass(frozen=True)
class CycleInput:
    """One instant to check, or why it cannot be.

    checked: the checked joint velocity [rad/s or m/s] (None when unusable); source: where it
    came from ("command" or "measured"); measured: the measured velocity also checked (only when
    the command is the checked one); humans: the cloud with its region constants (None when the
    cycle is unverifiable); reason: None when checkable, else why not.
    """

    cycle: Cycle
    state: RobotState | None
    tool: ToolPose | None
    checked: np.ndarray | None
    source: str
    measured: np.ndarray | None
    humans: HumanPoints | None
    reason: str | None


def recording_name(paths: Sequence[Path]) -> str:
    """The `log` column value: the file name, or the bag directory's name."""
    return Path(paths[0]).name


def open_timeline(
    paths: Sequence[Path],
    cfg: CellConfig,
    model: RobotModel,
    *,
    window: Window | None = None,
    margin_ns: int | None = None,
) -> Recording:
    """The recording of `paths` opened for the model's joints (files hashed later, on demand)."""
    return open_recording(
        list(paths),
        cfg,
        model.joint_names,
        model.continuous,
        base_frame=model.base_frame,
        window=window,
        margin_ns=margin_ns,
        hash_files=False,
        limits=JointLimits.of(model),
        link_poses=model,  # eye-in-hand clouds: forward kinematics at each cloud's stamp
    )


def _finite(v: np.ndarray | None) -> np.ndarray | None:
    return v if v is not None and all_finite(v) else None


def all_finite(v: np.ndarray) -> bool:
    """np.all(np.isfinite(v)); a float64 vector through math.isfinite on its values (the same
    test on the same doubles, without numpy's reduction machinery for a handful of joints)."""
    if type(v) is np.ndarray and v.ndim == 1 and v.dtype == np.float64:
        return all(map(math.isfinite, v.tolist()))
    return bool(np.all(np.isfinite(v)))


class Timeline:
    """Batches of cycles -> CycleInputs for one recording of one cell and robot."""

    def __init__(self, cfg: CellConfig, model: RobotModel, info: RecordingInfo) -> None:
        self.cfg, self.model, self.info = cfg, model, info
        self.C, self.mh = cfg.region_constants()
        self.region_names = cfg.region_names()
        self._held_humans: tuple[np.ndarray, HumanPoints] | None = None

    def inputs(self, batch: Sequence[Cycle]) -> list[CycleInput]:
        """The inputs of a batch, in order; robot states and tool poses computed in one batch."""
        states, tools = self._robot(batch)
        return [self._input(c, states.get(id(c)), tools.get(id(c))) for c in batch]

    def _robot(self, batch: Sequence[Cycle]) -> tuple[dict[int, RobotState], dict[int, ToolPose]]:
        checkable = [c for c in batch if c.reason is None and c.q is not None and all_finite(c.q)]
        states: dict[int, RobotState] = {}
        tools: dict[int, ToolPose] = {}
        if checkable:
            Q = np.stack([c.q for c in checkable])  # type: ignore[misc]
            robot, (positions, jacobians) = self.model.states_and_tools(Q)  # one kinematics pass
            for c, st, tp, tj in zip(checkable, robot, positions, jacobians):
                states[id(c)] = st
                tools[id(c)] = ToolPose(tp, tj)
        return states, tools

    def _input(self, c: Cycle, state: RobotState | None, tool: ToolPose | None) -> CycleInput:
        reason = c.reason
        if reason is None and state is None:
            reason = "robot state unavailable or not finite"
        checked, source = self.checked_velocity(c)
        if reason is None and checked is None:
            reason = "no usable checked velocity (command or measured)"
        if reason is not None:
            return CycleInput(c, state, tool, checked, source, None, None, reason)
        measured = _finite(c.qd_meas) if source == "command" else None
        return CycleInput(c, state, tool, checked, source, measured, self.humans(c), None)

    def checked_velocity(self, c: Cycle) -> tuple[np.ndarray | None, str]:
        """The command when the log has one (CONTRACT §3), else the measured velocity."""
        if self.info.velocity_source == "command" or self.cfg.topics.joint_command:
            return _finite(c.qd_cmd), "command"
        return _finite(c.qd_meas), "measured"

    def humans(self, c: Cycle) -> HumanPoints:
        """The cycle's human points with the C and m_H^-1 of each point's region."""
        # the cycles holding one cloud share its arrays: built once per cloud (and the shared
        # objects are pickled once per batch sent to a pool)
        held = self._held_humans
        if held is not None and held[0] is c.points:
            return held[1]
        region: NDArray[np.integer[Any]] = np.asarray(
            c.region, dtype=np.int16 if len(self.region_names) < 32000 else np.intp
        )
        humans = HumanPoints(
            points=np.asarray(c.points, dtype=float), C=self.C[region], mh_inv=self.mh[region], region=region
        )
        self._held_humans = (c.points, humans)
        return humans
