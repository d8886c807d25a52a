"""Clouds from a camera on a moving link (eye-in-hand, CONTRACT §3).

A cloud whose frame is (or is fixed to, through the static frame tree) a link that moves with
the joints is placed in the base frame by the robot's forward kinematics at the cloud's own
stamp: q interpolated from the joint states on both sides of that stamp, by the same rules as a
cycle's q (each within max_state_age, no extrapolation). A cycle holding the cloud keeps these
base-frame points of the cloud's stamp; when q at the cloud stamp is not known, every cycle
holding the cloud is unverifiable with the reason.

The robot model is not imported here (logs/ sits below robot/): the audit injects a LinkPoses
(robot.RobotModel is one) through open_recording.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from .decode import frame_name

if TYPE_CHECKING:
    from .frames import FrameTree
    from .series import JointStates, PendingCloud


class LinkPoses(Protocol):
    """The robot's link poses by forward kinematics, in the base frame."""

    @property
    def moving_frames(self) -> frozenset[str]:
        """Names of the model's frames that move with the joints."""
        ...

    def link_pose(self, frame: str, q: np.ndarray) -> np.ndarray | None:
        """4x4 pose of `frame` in the base frame [m] at q (model joint order); None: no such frame."""
        ...


@dataclass(frozen=True)
class LinkFrame:
    """Where a moving cloud's points are, until placed: in `link`'s frame [m].

    to_link: the static 4x4 cloud-frame -> link matrix (applied when the cloud is decoded).
    """

    link: str
    to_link: np.ndarray


def moving_link(tree: FrameTree, frame: str, poses: LinkPoses | None) -> str | None:
    """The moving model frame `frame` is fixed to: its nearest static ancestor, else any connected.

    None: no moving frame of the model is connected to `frame` through the static tree.
    """
    if poses is None:
        return None
    moving = poses.moving_frames
    current, seen = frame_name(frame), set()
    while current not in seen:  # up the tree, nearest first (a cycle stops the walk)
        if current in moving:
            return current
        seen.add(current)
        edge = tree.edges.get(current)
        if edge is None:
            break
        current = edge[0]
    for name in sorted(moving):  # reached only downwards (e.g. a [cloud] transform given inverted)
        if tree.lookup(name, frame) is not None:
            return name
    return None


def place_held(cloud: PendingCloud, states: JointStates, n_joints: int, poses: LinkPoses | None) -> None:
    """Move `cloud`'s points from its link's frame to the base frame at the cloud's stamp (once).

    Sets cloud.place_problem (points left empty) when q at the stamp or the link pose is unknown.
    """
    where = cloud.link
    if where is None:
        return
    cloud.link = None  # placed once: every cycle holding the cloud keeps this result
    stamp = cloud.stamp_ns
    st = states.at(stamp, n_joints)
    suspect = states.suspect_at(stamp)
    pose, why = None, "no forward kinematics for the link"
    if st.q is None:
        why = "; ".join(r.replace("the cycle stamp", "the cloud stamp") for r in st.reasons)
    elif suspect:
        why = f"non-monotonic joint-state stamps near the cloud stamp ({suspect})"
    elif poses is not None:
        pose = poses.link_pose(where.link, st.q)
    if pose is None or not np.all(np.isfinite(pose)):
        cloud.place_problem = f"pose of camera link {where.link!r} at the cloud stamp unknown: {why}"
        cloud.points = np.zeros((0, 3))
        cloud.region = np.zeros(0, dtype=cloud.region.dtype)
        return
    if len(cloud.points):
        moved = cloud.points @ pose[:3, :3].T
        moved += pose[:3, 3]
        cloud.points = np.ascontiguousarray(moved)
