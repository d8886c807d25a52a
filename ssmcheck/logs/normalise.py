"""Normalisation of the logged joints and clouds into the model's order and the base frame.

JointMapper: a JointState's names -> the model's joint order (fixed joints, continuous joints,
unknown names reported once). CloudProcessor: a decoded cloud -> finite points [m] in the base
frame with each point's body-region index (labels mapped through the cell's [labels]); a cloud
of a camera on a moving link keeps its points in that link's frame until the assembler places
it at the cloud's stamp (eye_in_hand).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..config import CellConfig
from ..errors import InputError
from .assembler import PendingCloud, Sample
from .decode import JointSample
from .eye_in_hand import LinkFrame, LinkPoses, moving_link
from .frames import FrameTree
from .pointcloud import CloudData, unlabelled_region

#: labels below this go through CloudProcessor's lookup table [entries]
LABEL_LUT_SIZE = 1 << 16
UNRESOLVED = -2


class JointMapper:
    """Log joint names -> model order, per distinct name list (cached)."""

    def __init__(
        self, cfg: CellConfig, joint_names: Sequence[str], topic: str, partial: bool = False
    ) -> None:
        self.model = list(joint_names)
        self.joint_map = dict(cfg.robot.joint_map)
        self.fixed = dict(cfg.robot.fixed_joints)
        self.topic = topic
        self.partial = partial  # messages may name a subset of the joints (merged by JointStates)
        self._cache: dict[tuple[str, ...], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._joints: dict[tuple[str, ...], tuple[int, ...]] = {}
        self._whole: dict[tuple[str, ...], np.ndarray] = {}  # names -> idx when no joint is fixed
        self.notes: list[str] = []

    def layout(self, names: tuple[str, ...], file: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(index into the message per model joint or -1, fixed values, mask of fixed joints)."""
        hit = self._cache.get(names)
        if hit is not None:
            return hit
        where: dict[str, int] = {}
        for i, n in enumerate(names):
            model_name = self.joint_map.get(n, n)
            if model_name in where:
                raise InputError(
                    f"joint {n!r} named twice in one message"
                    if names[where[model_name]] == n
                    else f"joint names {names[where[model_name]]!r} and {n!r} both map to "
                    f"model joint {model_name!r}",
                    file=file,
                    where=self.topic,
                )
            where[model_name] = i
        idx = np.full(len(self.model), -1, dtype=np.int64)
        fixed = np.zeros(len(self.model))
        missing = []
        for j, m in enumerate(self.model):
            if m in where:
                idx[j] = where[m]
            elif m in self.fixed:
                fixed[j] = self.fixed[m]
            else:
                missing.append(m)
        if missing and not self.partial:
            raise InputError(
                f"no value for model joint(s) {', '.join(missing)} (log names: "
                f"{', '.join(names) or 'none'}; map them with [robot] joint_map)",
                file=file,
                where=self.topic,
            )
        extra = [n for n in names if self.joint_map.get(n, n) not in set(self.model)]
        held = [n for n in extra if self.joint_map.get(n, n) in self.fixed]
        other = [n for n in extra if n not in held]
        if held:
            self.notes.append(f"{self.topic}: logged joints held by [robot] fixed_joints: {', '.join(held)}")
        if other:
            self.notes.append(
                f"{self.topic}: logged joints not among the model's moving joints ignored "
                f"(mimic followers or joints the model lacks): {', '.join(other)}"
            )
        self._cache[names] = (idx, fixed, idx < 0)
        if not (idx < 0).any():
            self._whole[names] = idx
        self._joints[names] = tuple(j for j, m in enumerate(self.model) if m in where or m in self.fixed)
        return self._cache[names]

    def unseen(self) -> list[str]:
        """Model joints no message has carried (fixed joints excepted)."""
        have = {j for joints in self._joints.values() for j in joints}
        return [m for j, m in enumerate(self.model) if j not in have]

    def missing_error(self, file: str) -> InputError:
        """The input error for joints no message carried (see unseen)."""
        names = ", ".join(dict.fromkeys(n for k in self._joints for n in k)) or "none"
        return InputError(
            f"no value for model joint(s) {', '.join(self.unseen())} (log names: {names}; "
            "map them with [robot] joint_map)",
            file=file,
            where=self.topic,
        )

    def map(self, s: JointSample, file: str) -> Sample:
        """The sample's positions and velocities in model order (fixed joints: value, speed 0)."""
        whole = self._whole.get(s.names)
        if whole is not None:  # every model joint in the message (layout known): one gather each
            joints = self._joints[s.names] if self.partial else None
            q = s.position[whole] if len(s.position) else self._cache[s.names][1].copy()
            return Sample(s.stamp_ns, q, None if s.velocity is None else s.velocity[whole], joints)
        idx, fixed, mask = self.layout(s.names, file)
        joints = self._joints[s.names] if self.partial else None
        safe = np.where(mask, 0, idx)
        q = np.where(mask, fixed, s.position[safe]) if len(s.position) else fixed.copy()
        v = None
        if s.velocity is not None:
            v = np.where(mask, 0.0, s.velocity[safe])
        return Sample(s.stamp_ns, q, v, joints)


class CloudProcessor:
    """Decoded cloud -> finite points in the base frame with region indices."""

    def __init__(
        self,
        cfg: CellConfig,
        tree: FrameTree,
        base_frame: str | None,
        topic: str,
        link_poses: LinkPoses | None = None,
    ) -> None:
        self.cfg, self.tree, self.base, self.topic = cfg, tree, base_frame, topic
        self.link_poses = link_poses  # the robot's moving links (None: static frames only)
        self._frames: dict[str, np.ndarray | None] = {}
        self._links: dict[str, LinkFrame] = {}  # cloud frame -> the moving link it is fixed to
        self._labels: dict[int, int] = {}
        self._lut = np.zeros(0, dtype=np.int64)  # label -> region index, -1 ignored, UNRESOLVED
        self.notes: list[str] = []

    def transform(self, frame: str, file: str) -> np.ndarray | None:
        """4x4 cloud-frame -> base matrix; None for the identity (or a moving link's frame).

        A frame fixed to a moving link of the robot (see eye_in_hand) is recorded in _links:
        its matrix goes to the link's frame, and the assembler places the cloud at its stamp.
        """
        if frame in self._frames:
            return self._frames[frame]
        if self.base is None:
            self.notes.append(
                f"no base frame configured: clouds in frame {frame!r} taken as in the robot base frame"
            )
            self.base = frame
        if frame == self.base:
            m = None
        else:
            if not frame:
                raise InputError(
                    f"cloud has an empty frame_id (base frame is {self.base!r})", file=file, where=self.topic
                )
            m = self.tree.lookup(self.base, frame)
            if m is None and self._moving(frame):
                self._frames[frame] = None
                return None
            if m is None:
                known = ", ".join(sorted(self.tree.edges)) or "none"
                raise InputError(
                    f"no transform from cloud frame {frame!r} to base frame {self.base!r} "
                    f"(static frames known: {known}; add /tf_static or [cloud] transform)",
                    file=file,
                    where=self.topic,
                )
            self.notes.append(
                f"clouds in frame {frame!r} transformed to {self.base!r} ({self.tree.path(self.base, frame)})"
            )
        self._frames[frame] = m
        return m

    def _moving(self, frame: str) -> bool:
        """Whether `frame` is (fixed to) a moving link of the robot; records it in _links."""
        link = moving_link(self.tree, frame, self.link_poses)
        if link is None:
            return False
        to_link = self.tree.lookup(link, frame)
        assert to_link is not None  # moving_link found it connected
        self._links[frame] = LinkFrame(link, to_link)
        how = f"fixed to {link!r} ({self.tree.path(link, frame)})" if link != frame else "a moving link"
        self.notes.append(
            f"clouds in frame {frame!r} ({how}) placed in {self.base!r} by the forward kinematics at "
            "each cloud's stamp (eye-in-hand)"
        )
        return True

    def region_of(self, label: int, file: str) -> int:
        hit = self._labels.get(label)
        if hit is None:
            try:
                r = self.cfg.label_region_index(int(label))
            except KeyError:
                raise InputError(
                    f"unmapped label {label} (map it in [labels] or list it in [labels] ignore)",
                    file=file,
                    where=self.topic,
                ) from None
            hit = -1 if r is None else r
            self._labels[label] = hit
        return hit

    def regions(self, label: np.ndarray, file: str) -> np.ndarray:
        """Region index per point (-1: ignored label); InputError for the smallest unmapped one.

        Labels in [0, LABEL_LUT_SIZE) go through a lookup table filled on first sight of each
        label (one gather per cloud, no sort); others through np.unique.
        """
        if len(label) == 0:
            return np.zeros(0, dtype=np.int64)
        lo, hi = int(label.min()), int(label.max())
        if lo < 0 or hi >= LABEL_LUT_SIZE:
            uniq, inv = np.unique(label, return_inverse=True)
            return np.array([self.region_of(int(u), file) for u in uniq], dtype=np.int64)[inv.reshape(-1)]
        if hi >= len(self._lut):
            grown = np.full(hi + 1, UNRESOLVED, dtype=np.int64)
            grown[: len(self._lut)] = self._lut
            self._lut = grown
        regions = self._lut[label]
        unresolved = regions == UNRESOLVED
        if unresolved.any():
            for u in np.unique(label[unresolved]):
                self._lut[u] = self.region_of(int(u), file)
            regions = self._lut[label]
        return regions

    def process(self, cloud: CloudData, log_time: int, file: str) -> PendingCloud:
        """Finite points with a region (ignored labels dropped), in the base frame [m]."""
        unlabelled = None if cloud.label is not None else unlabelled_region(self.cfg, file, self.topic)
        m = self.transform(cloud.frame_id, file)
        link = self._links.get(cloud.frame_id)
        if link is not None and link.link != cloud.frame_id:
            m = link.to_link  # to the link's frame here, to the base at the stamp (eye_in_hand)
        xyz = cloud.xyz
        label = cloud.label if cloud.label is not None else np.zeros(len(xyz), dtype=np.int64)
        n_raw = len(xyz)
        finite = np.isfinite(xyz).all(axis=1)
        n_finite = int(np.count_nonzero(finite))
        if n_finite < n_raw:
            xyz, label = xyz[finite], label[finite]
        regions = self.regions(label, file) if unlabelled is None else np.full(len(label), unlabelled)
        keep = regions >= 0
        if not keep.all():
            xyz, regions = xyz[keep], regions[keep]
        if m is not None and len(xyz):
            moved = xyz @ m[:3, :3].T
            moved += m[:3, 3]
            xyz = moved
        return PendingCloud(
            cloud.stamp_ns,
            0,
            log_time,
            cloud.frame_id,
            np.ascontiguousarray(xyz),
            regions,
            n_dropped=n_raw - len(xyz),
            n_nonfinite=n_raw - n_finite,
            n_raw=n_raw,
            link=link,
        )
