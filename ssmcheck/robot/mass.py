"""Model plausibility: every moving body on a segment's chain carries mass (CONTRACT §3).

A URDF without `<inertial>` (most ROS-Industrial descriptions) gives pinocchio zero inertias;
with a configured armature B(q) is then positive definite and m_R^-1 comes from the armature
alone: the robot would be modelled as massless links, a permissive lie. A *body* is what one
moving joint carries rigidly: its child link and every link joined to it by fixed joints (or by
joints held in fixed_joints), so a massless `tool0` welded to a heavy flange is fine.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import ConfigError
from .frame_ids import frame_id

#: A body lighter than this carries no mass [kg].
MIN_BODY_MASS = 1e-9


@dataclass(frozen=True)
class Body:
    """One moving joint's rigid body: the joint, its links, and their total mass [kg]."""

    joint: str
    links: tuple[str, ...]
    mass: float


def chain_bodies(model: pin.Model, moving: np.ndarray, frames: Sequence[str]) -> list[Body]:
    """The bodies of the moving joints that support any of `frames`, root first.

    moving[j]: whether pinocchio joint j moves with the log's joints (moving or mimic).
    """
    joints = sorted(
        {int(s) for f in frames for s in model.supports[model.frames[frame_id(model, f)].parentJoint]}
    )
    return [_body(model, moving, j) for j in joints if j > 0 and moving[j]]


def _body(model: pin.Model, moving: np.ndarray, joint: int) -> Body:
    rigid, stack = [], [joint]
    while stack:  # the joint and every descendant reached through non-moving joints
        j = stack.pop()
        rigid.append(j)
        stack.extend(int(c) for c in model.children[j] if not moving[c])
    links = tuple(f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint in rigid)
    mass = float(sum(model.inertias[j].mass for j in rigid))
    return Body(model.names[joint], links, mass)


def check_masses(
    bodies: Sequence[Body], assume_massless: Sequence[str], all_links: Sequence[str], file: str | None
) -> list[str]:
    """ConfigError naming the links of a massless body unless assume_massless lists them all.

    Returns the assumption lines for the verdict (one per excused body).
    """
    unknown = [n for n in assume_massless if n not in all_links]
    if unknown:
        raise ConfigError(
            f"assume_massless names no link of the model: {', '.join(unknown)}",
            file=file,
            where="robot.assume_massless",
        )
    excused = set(assume_massless)
    assumptions = []
    for body in bodies:
        if body.mass > MIN_BODY_MASS:
            continue
        if body.links and set(body.links) <= excused:
            assumptions.append(
                f"links {', '.join(body.links)} (moved by joint {body.joint}) assumed massless "
                "(robot.assume_massless): their inertia is not in B(q), which is permissive"
            )
            continue
        names = ", ".join(f'"{n}"' for n in body.links) or "(no link)"
        raise ConfigError(
            f"the body moved by joint {body.joint} (links {names}) carries no mass: the URDF has "
            "no <inertial> for it, so B(q) and m_R would be those of massless links. Use a URDF "
            f"with inertial parameters, or list the links in assume_massless = [{names}] to "
            "accept the permissive assumption",
            file=file,
            where="robot",
        )
    return assumptions
