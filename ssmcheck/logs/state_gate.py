"""Where joint states enter the assembler: the motion plausibility checks per joint group.

Messages on one topic may carry different joint groups (an arm and its gripper published
separately, CONTRACT §3); each group is its own stream for the checks of logs.plausibility
and for the velocity taken from positions. Imports logs.plausibility only.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .plausibility import (
    JointLimits,
    LimitExcess,
    MotionChecker,
    PositionVelocity,
    StateWithVelocity,
    merge_excesses,
)


class StateGate:
    """Where joint states enter the assembler: the checks, then (optionally) the velocity swap.

    Messages on one topic may carry different joint groups (an arm and its gripper published
    separately, CONTRACT §3): each group is its own stream, checked and differentiated on its
    own joints. add() checks a merged sample and returns the samples to pass on (with
    velocity_from_positions one sample late, its velocity the central difference); finish()
    returns the last one of each group; excesses() what the verdict must state.
    """

    def __init__(
        self,
        names: Sequence[str],
        limits: JointLimits | None,
        continuous: Sequence[bool],
        held: Mapping[str, float],
        joint_map: Mapping[str, str],
        topic: str,
        velocity_from_positions: bool,
    ) -> None:
        self.names, self.limits, self.topic = tuple(names), limits, topic
        self.continuous = tuple(bool(c) for c in continuous)
        self.held, self.joint_map = dict(held), dict(joint_map)
        self.velocity_from_positions = velocity_from_positions
        self._groups: dict[tuple[int, ...] | None, _GroupGate] = {}

    def add(
        self,
        stamp_ns: int,
        q: np.ndarray,
        qd: np.ndarray | None,
        log: tuple[Sequence[str], np.ndarray],
        file: str | None = None,
        joints: tuple[int, ...] | None = None,
    ) -> list[GroupState]:
        """Check one sample (model order; `log`: the message's own names and positions;
        `joints`: the model joints the message carries, None for all)."""
        group = self._group(joints)
        group.checker.check_held(stamp_ns, log[0], log[1], file)
        if group.whole:  # every joint in model order: the arrays as they are (the checks only read)
            group.checker.add(stamp_ns, q, qd, file)
        else:
            group.checker.add(stamp_ns, q[group.index], None if qd is None else qd[group.index], file)
        if group.from_positions is None:
            return [GroupState(StateWithVelocity(stamp_ns, q, qd), joints)]
        return [GroupState(st, joints) for st in group.from_positions.add(stamp_ns, q)]

    def finish(self) -> list[GroupState]:
        """The last sample of each group (velocity_from_positions: its backward difference)."""
        out = []
        for joints, group in self._groups.items():
            if group.from_positions is not None:
                out += [GroupState(st, joints) for st in group.from_positions.finish()]
        return sorted(out, key=lambda g: g.state.stamp_ns)

    def excesses(self) -> dict[str, LimitExcess]:
        """The small joint-limit excesses seen (assumptions of the verdict), per joint."""
        return merge_excesses([g.checker.excesses() for g in self._groups.values()])

    def _group(self, joints: tuple[int, ...] | None) -> _GroupGate:
        group = self._groups.get(joints)
        if group is None:
            index = np.arange(len(self.names)) if joints is None else np.asarray(joints, dtype=np.intp)
            limits = None if self.limits is None else self.limits.subset(index)
            checker = MotionChecker(
                [self.names[i] for i in index],
                limits,
                [self.continuous[i] for i in index],
                self.held,
                self.joint_map,
                self.topic,
                check_velocity=not self.velocity_from_positions,
            )
            pv = PositionVelocity(self.continuous) if self.velocity_from_positions else None
            whole = index.tolist() == list(range(len(self.names)))
            group = self._groups[joints] = _GroupGate(index, checker, pv, whole)
        return group


class GroupState(NamedTuple):
    """A sample passed on by the gate, with the model joints its message carries (None: all)."""

    state: StateWithVelocity
    joints: tuple[int, ...] | None


@dataclass
class _GroupGate:
    """The checks of one joint group: its joint indices, checker and velocity swap; whole:
    the group is every model joint in model order (index is 0..n-1)."""

    index: np.ndarray
    checker: MotionChecker
    from_positions: PositionVelocity | None
    whole: bool = False
