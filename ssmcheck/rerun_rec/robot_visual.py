"""The robot in a recording: URDF visual meshes posed per cycle by joint transforms.

Meshes come from rerun's own URDF importer (``rerun.urdf.UrdfTree``), given the model's
visual description: ``package://`` URIs resolved ([robot] package_paths, ROS_PACKAGE_PATH,
the model's ``package_dirs``) and meshes that cannot be found removed and counted in one
note (the importer would warn once per mesh). Joint transforms are computed with ``clamp=False``: the recording shows the
logged configuration, also outside the URDF limits. Collision geometry is not recorded.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.urdf as rru

ROBOT_ENTITY = "robot"
JOINTS_ENTITY = f"{ROBOT_ENTITY}/joints"
ROOT_FRAME = "tf#/"


@contextlib.contextmanager
def _package_path(dirs: Sequence[Path | str]) -> Iterator[None]:
    """Temporarily prepend `dirs` (and their parents) to ROS_PACKAGE_PATH."""
    old = os.environ.get("ROS_PACKAGE_PATH")
    entries: list[str] = []
    for d in dirs:
        for p in (Path(d), Path(d).parent):
            if str(p) not in entries:
                entries.append(str(p))
    if old:
        entries.append(old)
    os.environ["ROS_PACKAGE_PATH"] = os.pathsep.join(entries)
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("ROS_PACKAGE_PATH", None)
        else:
            os.environ["ROS_PACKAGE_PATH"] = old


class RobotVisual:
    """Loads the URDF meshes once; buffers joint values per cycle and sends them as columns.

    notes: what could not be shown (unresolved meshes, joints held at 0, no URDF at all).
    meshes: number of visual geometries with a mesh or primitive; 0 means segments only.
    """

    def __init__(self, model: Any, rec: rr.RecordingStream) -> None:
        self.rec = rec
        self.notes: list[str] = []
        self.meshes = 0
        self.tree: rru.UrdfTree | None = None
        self.base_frame = str(getattr(model, "base_frame", "") or "base")
        self._joints: list[rru.UrdfJoint] = []
        self._stamps: list[int] = []
        self._cycles: list[int] = []
        self._values: list[np.ndarray] = []
        self._load(model)

    # ----------------------------------------------------------------- static part
    def _load(self, model: Any) -> None:
        urdf = getattr(model, "urdf_path", None)
        if urdf is None or not Path(urdf).is_file():
            self.notes.append("no URDF file: the robot is shown by its checked segments only")
            self._connect(self.base_frame)
            return
        try:
            urdf = self._resolved(model, Path(urdf))
            with _package_path(list(getattr(model, "package_dirs", None) or [])):
                tree = rru.UrdfTree.from_file_path(str(urdf), ROBOT_ENTITY)
                chunks = [
                    c for c in tree.stream().to_chunks() if "/collision_geometries/" not in c.entity_path
                ]
        except Exception as exc:  # rerun's importer: any failure means "segments only"
            self.notes.append(
                f"URDF meshes not shown ({exc.__class__.__name__}: {exc}); "
                "the robot is shown by its checked segments only"
            )
            self._connect(self.base_frame)
            return
        self.tree = tree
        self.meshes = self._count_geometry(chunks)
        rr.send_chunks(chunks, recording=self.rec)
        self._joints = [j for j in tree.joints() if j.joint_type != "fixed"]
        links = {j.child_link for j in tree.joints()} | {tree.root_link().name}
        self._connect(tree.root_link().name)
        if self.base_frame not in links:
            self.notes.append(
                f"base frame {self.base_frame!r} is not a URDF link: the cell is drawn at the URDF root"
            )
            self._connect(self.base_frame, entity=f"{ROBOT_ENTITY}/base_frame")

    def _resolved(self, model: Any, urdf: Path) -> Path:
        """The URDF with package:// resolved and unresolvable meshes removed (one note for all):
        rerun's importer would print one warning per mesh it cannot find."""
        visual = getattr(model, "visual_description", None)
        if visual is None:
            return urdf
        desc = visual()
        if desc.dropped:
            self.notes.append(
                f"{desc.dropped} URDF visual meshes could not be resolved (package:// of "
                f"{', '.join(desc.packages)} not found; set [robot] package_paths or ROS_PACKAGE_PATH) "
                "and are not shown"
            )
        return Path(desc.path)

    def _count_geometry(self, chunks: list[Any]) -> int:
        visual: set[str] = set()
        shown: set[str] = set()
        for c in chunks:
            if "/visual_geometries/" not in c.entity_path:
                continue
            visual.add(c.entity_path)
            names = c.to_record_batch().schema.names
            if any(
                n.startswith(
                    ("Asset3D:blob", "Boxes3D:", "Capsules3D:", "Ellipsoids3D:", "Cylinders3D:", "Mesh3D:")
                )
                for n in names
            ):
                shown.add(c.entity_path)
        missing = len(visual - shown)
        if missing:
            self.notes.append(
                f"{missing} of {len(visual)} URDF visual meshes could not be "
                "resolved (package:// not found) and are not shown"
            )
        return len(shown)

    def _connect(self, frame: str, entity: str = ROBOT_ENTITY) -> None:
        """Identity link from the viewer's root frame to `frame` (static)."""
        self.rec.log(entity, rr.Transform3D(parent_frame=ROOT_FRAME, child_frame=frame), static=True)

    # ----------------------------------------------------------------- per cycle
    def add(self, cycle_index: int, stamp_ns: int, values: Mapping[str, float] | None) -> None:
        """Buffer the URDF joint values of one cycle (None: the pose is unknown, not logged)."""
        if self.tree is None or values is None:
            return
        row = np.array([self._value(j, values) for j in self._joints], dtype=float)
        self._stamps.append(int(stamp_ns))
        self._cycles.append(int(cycle_index))
        self._values.append(row)

    def _value(self, joint: rru.UrdfJoint, values: Mapping[str, float]) -> float:
        if joint.name in values:
            return float(values[joint.name])
        mimic = joint.mimic
        if mimic is not None and mimic.joint in values:
            return float(mimic.multiplier * values[mimic.joint] + mimic.offset)
        note = f"URDF joint {joint.name!r} not given by the model: drawn at 0"
        if note not in self.notes:
            self.notes.append(note)
        return 0.0

    def flush(self) -> None:
        """Send the buffered joint transforms, one column batch per joint."""
        if self.tree is None or not self._values:
            return
        values = np.vstack(self._values)
        indexes = [
            rr.TimeColumn("stamp", timestamp=np.array(self._stamps, dtype="datetime64[ns]")),
            rr.TimeColumn("cycle", sequence=np.array(self._cycles, dtype=np.int64)),
        ]
        for k, joint in enumerate(self._joints):
            columns = joint.compute_transform_columns(values[:, k].tolist(), clamp=False)
            rr.send_columns(
                f"{JOINTS_ENTITY}/{joint.name}", indexes=indexes, columns=columns, recording=self.rec
            )
        self._stamps, self._cycles, self._values = [], [], []
