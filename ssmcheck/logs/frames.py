"""Static frame tree: /tf_static, the config's fixed [cloud] transform, the URDF's fixed frames.

Each edge is the pose of a child frame in its parent (as tf2 stores it). A lookup chains
edges up to the common ancestor, so a cloud frame anywhere in the tree maps to the base.
A static transform that one source gives twice with different poses (a /tf_static that
changes during the recording) is an input error naming both poses (CONTRACT §3): which one
holds for which cloud cannot be known.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..config import CellConfig, transform_matrix
from ..errors import InputError
from .decode import StaticTransform, frame_name

#: Two poses of one static transform differing by less than this are the same [m, rotation].
SAME_POSE_TOL = 1e-9


class FrameTree:
    """child -> (parent, 4x4 child-to-parent matrix, source) for static transforms."""

    def __init__(self) -> None:
        self.edges: dict[str, tuple[str, np.ndarray, str]] = {}
        self.given: dict[str, StaticTransform] = {}  # child -> the transform as first given
        self.notes: list[str] = []

    def add(self, t: StaticTransform, source: str, file: str | None = None) -> None:
        """Add (or, from a later source, replace) the pose of t.child in t.parent."""
        parent, child = frame_name(t.parent), frame_name(t.child)
        try:
            matrix = transform_matrix(t.translation, t.rotation_xyzw)
        except ValueError as exc:
            self.notes.append(f"ignored transform {parent} -> {child} from {source}: {exc}")
            return
        if not np.all(np.isfinite(matrix)):
            self.notes.append(f"ignored non-finite transform {parent} -> {child} from {source}")
            return
        old = self.edges.get(child)
        if old is not None and old[2] == source:
            self._same_or_fail(old, parent, matrix, t, source, file)
            return
        self.given[child] = t
        if old is not None and old[0] != parent:
            self.notes.append(
                f"frame {child!r}: parent {old[0]!r} ({old[2]}) replaced by {parent!r} ({source})"
            )
        self.edges[child] = (parent, matrix, source)

    def _same_or_fail(
        self,
        old: tuple[str, np.ndarray, str],
        parent: str,
        matrix: np.ndarray,
        t: StaticTransform,
        source: str,
        file: str | None,
    ) -> None:
        """A repeat of a static transform from one source must give the same pose."""
        if old[0] == parent and np.allclose(old[1], matrix, rtol=0.0, atol=SAME_POSE_TOL):
            return
        first = self.given[frame_name(t.child)]
        raise InputError(
            f"static transform of {frame_name(t.child)!r} changes during the recording: first "
            f"{_pose(first)}, later {_pose(t)}; a static transform must not change "
            "(record the moving frame on /tf, or fix the publisher)",
            file=file,
            where=source,
        )

    def _chain(self, frame: str) -> dict[str, np.ndarray]:
        """ancestor -> matrix mapping `frame` coordinates to that ancestor's (frame itself too)."""
        out = {frame: np.eye(4)}
        current, acc = frame, np.eye(4)
        while current in self.edges:
            parent, m, _ = self.edges[current]
            if parent in out:  # a cycle in the tree: stop
                break
            acc = m @ acc
            out[parent] = acc
            current = parent
        return out

    def lookup(self, target: str, source: str) -> np.ndarray | None:
        """4x4 matrix mapping `source` coordinates to `target`, or None when not connected."""
        target, source = frame_name(target), frame_name(source)
        up_source = self._chain(source)
        if target in up_source:
            return up_source[target]
        up_target = self._chain(target)
        for ancestor, m_src in up_source.items():
            if ancestor in up_target:
                return np.linalg.inv(up_target[ancestor]) @ m_src
        return None

    def path(self, target: str, source: str) -> str:
        """Human-readable description of where the chain's edges come from."""
        sources = sorted(
            {s for c, (_, _, s) in self.edges.items() if c in self._chain(source) or c in self._chain(target)}
        )
        return ", ".join(sources)


def _pose(t: StaticTransform) -> str:
    """'in <parent>: translation [x, y, z] m, rotation xyzw [...]'."""
    tr = ", ".join(f"{v:.6g}" for v in t.translation)
    rot = ", ".join(f"{v:.6g}" for v in t.rotation_xyzw)
    return f"in {frame_name(t.parent)!r} translation [{tr}] m, rotation xyzw [{rot}]"


def urdf_frames(cfg: CellConfig, base_frame: str | None) -> list[StaticTransform]:
    """The robot description's links fixed to base_frame (robot/description.py), as transforms."""
    if base_frame is None:
        return []
    # the robot layer reads the description (xacro, packages); imported lazily like inspect's model
    from ..robot.builtin import builtin_urdf_path
    from ..robot.description import description_path, fixed_frame_poses

    r = cfg.robot
    try:
        source = r.urdf if r.urdf is not None else builtin_urdf_path(r.builtin or "")
        data = description_path(Path(source), r.package_paths).read_bytes()
        poses = fixed_frame_poses(data, base_frame)
    except Exception:  # noqa: BLE001 - an unreadable description is the robot model's error to report
        return []
    return [StaticTransform(p.parent, p.child, p.translation, p.rotation_xyzw) for p in poses]
