"""Log joint names -> model joints (by name, or through [robot] joint_map)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, ModelError


@dataclass(frozen=True)
class JointMapping:
    """How one log's joint list feeds the model.

    indices: (n,) int, for each model joint (joint_names order) its position in the log's list;
    ignored: log joints the model does not use; notes: human-readable remarks (for the verdict).
    """

    indices: np.ndarray
    ignored: tuple[str, ...]
    notes: tuple[str, ...]

    def pick(self, values: np.ndarray) -> np.ndarray:
        """Model-ordered values from log-ordered ones: (..., n_log) -> (..., n)."""
        return np.asarray(values)[..., self.indices]


def check_joint_map(
    joint_map: Mapping[str, str],
    moving: Sequence[str],
    locked: Sequence[str],
    mimic: Mapping[str, str],
    file: str | None,
) -> None:
    """ConfigError unless every joint_map target is a distinct moving model joint."""
    seen: dict[str, str] = {}
    for log_name, model_name in joint_map.items():
        where = f"robot.joint_map.{log_name}"
        if model_name in locked:
            raise ConfigError(f"maps onto {model_name!r}, which fixed_joints holds", file=file, where=where)
        if model_name in mimic:
            raise ConfigError(
                f"maps onto mimic joint {model_name!r} (it follows {mimic[model_name]!r}); map the leader",
                file=file,
                where=where,
            )
        if model_name not in moving:
            raise ConfigError(
                f"no moving joint {model_name!r} in the model (joints: {', '.join(moving)})",
                file=file,
                where=where,
            )
        if model_name in seen:
            raise ConfigError(
                f"{log_name!r} and {seen[model_name]!r} both map onto {model_name!r}", file=file, where=where
            )
        seen[model_name] = log_name


def map_log_joints(
    log_names: Sequence[str],
    moving: Sequence[str],
    joint_map: Mapping[str, str],
    locked: Sequence[str],
    mimic: Mapping[str, str],
    *,
    file: str | None = None,
    where: str | None = None,
) -> JointMapping:
    """Indices of the model's moving joints in a log's joint list; ModelError for missing ones.

    A model joint is found under the log name joint_map maps onto it, else under its own name.
    Log joints that feed nothing are ignored with a note (held or mimic joints say so).
    """
    position = {}
    for i, name in enumerate(log_names):
        if name in position:
            raise ModelError(f"joint {name!r} appears twice in the log's joint list", file=file, where=where)
        position[name] = i
    source = {m: log for log, m in joint_map.items()}
    indices, missing = [], []
    for m in moving:
        log = source.get(m, m)
        if log in position:
            indices.append(position[log])
        else:
            missing.append(m if log == m else f"{m} (as {log})")
    if missing:
        raise ModelError(
            f"model joints missing from the log: {', '.join(missing)} (log has: "
            f"{', '.join(log_names)}); map them with [robot] joint_map or hold them "
            "with [robot] fixed_joints",
            file=file,
            where=where,
        )
    used = set(indices)
    ignored = tuple(n for i, n in enumerate(log_names) if i not in used)
    notes = []
    for n in ignored:
        target = joint_map.get(n, n)
        reason = (
            "held by fixed_joints"
            if target in locked
            else f"joint_map reads {target} from {source[target]}"
            if target in source
            else f"mimic joint, follows {mimic[target]}"
            if target in mimic
            else "not in the model"
        )
        notes.append(f"log joint {n} ignored ({reason})")
    return JointMapping(np.array(indices, dtype=int), ignored, tuple(notes))
