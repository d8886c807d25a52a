"""The cell configuration's typed values (CONTRACT §2): frozen dataclasses, no parsing."""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..criterion.regions import BodyRegion, region_constant, region_inverse_mass
from ..criterion.rules import RuleParams

STRICTEST = "strictest"
BUILTIN_ROBOTS = ("panda", "ur3", "ur5", "ur10", "kinova", "xarm7")


@dataclass(frozen=True)
class Payload:
    """A rigid payload: frame it is attached to, mass [kg], centre of mass [m] in that frame."""

    frame: str
    mass: float
    com: tuple[float, float, float]


@dataclass(frozen=True)
class RobotConfig:
    """[robot]: where the model comes from and how the log maps onto it."""

    urdf: Path | None
    builtin: str | None
    base_frame: str | None
    segments: tuple[tuple[str, str], ...] | None
    joint_map: Mapping[str, str]
    fixed_joints: Mapping[str, float]
    tool_frame: str | None
    armature: tuple[float, ...] | None
    payload: Payload | None
    segment_radii: tuple[float, ...] | None = None  # [m] per configured segment (capsules)
    #: links allowed to carry no mass (CONTRACT §3), stated as an assumption in the verdict
    assume_massless: tuple[str, ...] = ()
    package_paths: Mapping[str, Path] = field(default_factory=dict)  # ROS package -> directory


@dataclass(frozen=True)
class FixedTransform:
    """Pose of `child` in `parent`: translation [m], rotation quaternion (x, y, z, w)."""

    parent: str
    child: str
    translation: tuple[float, float, float]
    rotation_xyzw: tuple[float, float, float, float]

    def matrix(self) -> np.ndarray:
        """4x4 homogeneous transform mapping child coordinates to parent coordinates."""
        return transform_matrix(self.translation, self.rotation_xyzw)


@dataclass(frozen=True)
class Topics:
    """[topics]: topic names; joint_command and scaling are optional."""

    joint_states: str
    human_cloud: str
    joint_command: str | None = None
    scaling: str | None = None
    command_joints: tuple[str, ...] | None = None  # joint order of a Float64MultiArray command


@dataclass(frozen=True)
class SafetyConfig:
    """[safety]: stopping_time T_s [s], d_min [m], contact mode, force_scale in (0, 1], ages [s]."""

    stopping_time: float
    d_min: float = 0.05
    contact: str = "quasi-static"
    force_scale: float = 1.0
    max_state_age: float = 0.02
    max_command_age: float = 0.1
    max_cloud_period: float = 0.5
    #: the measured velocity is the central difference of the positions (CONTRACT §2)
    velocity_from_positions: bool = False
    rule: RuleParams | None = None  # the rule and its budget (criterion.rules); None: lucci2020


@dataclass(frozen=True)
class CellConfig:
    """The whole resolved cell configuration.

    regions: every configured body region (table values with overrides applied), in a fixed
    order; labels: cloud label id -> region name (or "strictest"); ignore_labels: ids dropped.
    """

    path: Path | None
    robot: RobotConfig
    topics: Topics
    safety: SafetyConfig
    labels: Mapping[int, str]
    ignore_labels: frozenset[int]
    regions: Mapping[str, BodyRegion]
    cloud_transform: FixedTransform | None = None
    cloud_unlabelled: str | None = None  # [cloud] unlabelled: region (or "strictest") of label-less clouds
    raw: Mapping[str, Any] = field(default_factory=dict, compare=False)

    @property
    def directory(self) -> Path:
        """Directory paths in the config are relative to."""
        return self.path.parent if self.path else Path.cwd()

    def region_names(self) -> tuple[str, ...]:
        """Region names in index order (the index used for per-point region arrays)."""
        return tuple(self.regions)

    def region_constants(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-region arrays (C [sqrt(N m)], m_H^-1 [1/kg]) in region_names() order."""
        contact, scale = self.safety.contact, self.safety.force_scale
        c = np.array([region_constant(r, contact, scale) for r in self.regions.values()])
        mh = np.array([region_inverse_mass(r, contact) for r in self.regions.values()])
        return c, mh

    def strictest_region(self) -> str:
        """The configured region with the smallest C (ties: the smaller m_H^-1, then name).

        "Configured" means named by a [labels] entry or a [body_regions] override; when the
        labels name no region at all (only "strictest"), every table region is a candidate.
        """
        c, mh = self.region_constants()
        names = self.region_names()
        overridden = set((self.raw.get("body_regions") or {}).keys())
        used = {n for n in self.labels.values() if n != STRICTEST} | overridden
        candidates = [i for i, n in enumerate(names) if n in used] or list(range(len(names)))
        order = sorted(candidates, key=lambda i: (c[i], mh[i], names[i]))
        return names[order[0]]

    def label_region_index(self, label: int) -> int | None:
        """Region index for a cloud label id; None when ignored; KeyError when unmapped."""
        if label in self.ignore_labels:
            return None
        name = self.labels[label]
        if name == STRICTEST:
            name = self.strictest_region()
        return self.region_names().index(name)

    def resolved(self) -> dict[str, Any]:
        """The resolved configuration as plain JSON-able data (for the verdict)."""
        return {
            "robot": {
                "urdf": str(self.robot.urdf) if self.robot.urdf else None,
                "builtin": self.robot.builtin,
                "base_frame": self.robot.base_frame,
                "segments": self._resolved_segments(),
                "joint_map": dict(self.robot.joint_map),
                "fixed_joints": dict(self.robot.fixed_joints),
                "tool_frame": self.robot.tool_frame,
                "armature": list(self.robot.armature) if self.robot.armature else None,
                "assume_massless": list(self.robot.assume_massless),
                **(
                    {"package_paths": {k: str(v) for k, v in self.robot.package_paths.items()}}
                    if self.robot.package_paths
                    else {}
                ),
                "payload": (
                    {
                        "frame": self.robot.payload.frame,
                        "mass": self.robot.payload.mass,
                        "com": list(self.robot.payload.com),
                    }
                    if self.robot.payload
                    else None
                ),
            },
            "topics": {
                "joint_states": self.topics.joint_states,
                "joint_command": self.topics.joint_command,
                "human_cloud": self.topics.human_cloud,
                "scaling": self.topics.scaling,
                **(
                    {"command_joints": list(self.topics.command_joints)} if self.topics.command_joints else {}
                ),
            },
            "safety": {
                "stopping_time": self.safety.stopping_time,
                "d_min": self.safety.d_min,
                "contact": self.safety.contact,
                "force_scale": self.safety.force_scale,
                "max_state_age": self.safety.max_state_age,
                "max_command_age": self.safety.max_command_age,
                "max_cloud_period": self.safety.max_cloud_period,
                "velocity_from_positions": self.safety.velocity_from_positions,
                **(self.safety.rule.resolved() if self.safety.rule is not None else {}),
            },
            "labels": {str(k): v for k, v in sorted(self.labels.items())},
            "ignore_labels": sorted(self.ignore_labels),
            "body_regions": {
                n: {
                    "max_force": r.max_force,
                    "spring_constant": r.spring_constant,
                    "effective_mass": r.effective_mass,
                    "transient_allowed": r.transient_allowed,
                }
                for n, r in self.regions.items()
            },
            "cloud_transform": (
                {
                    "parent": self.cloud_transform.parent,
                    "child": self.cloud_transform.child,
                    "translation": list(self.cloud_transform.translation),
                    "rotation_xyzw": list(self.cloud_transform.rotation_xyzw),
                }
                if self.cloud_transform
                else None
            ),
            **({"cloud_unlabelled": self.cloud_unlabelled} if self.cloud_unlabelled else {}),
        }

    def _resolved_segments(self) -> list[list[Any]] | None:
        """Configured segments as [a, b] (beams) or [a, b, radius] (capsules, radius > 0)."""
        if not self.robot.segments:
            return None
        radii = self.robot.segment_radii or (0.0,) * len(self.robot.segments)
        return [[a, b, r] if r > 0 else [a, b] for (a, b), r in zip(self.robot.segments, radii)]

    def sha256(self) -> str:
        """SHA-256 of the canonical JSON of resolved()."""
        text = json.dumps(self.resolved(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


def transform_matrix(translation: tuple[float, ...], rotation_xyzw: tuple[float, ...]) -> np.ndarray:
    """4x4 homogeneous matrix from a translation [m] and a quaternion (x, y, z, w), normalised."""
    x, y, z, w = (float(v) for v in rotation_xyzw)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not norm > 0 or not math.isfinite(norm):
        raise ValueError("quaternion has zero or non-finite norm")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    rot = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    out = np.eye(4)
    out[:3, :3] = rot
    out[:3, 3] = [float(v) for v in translation]
    return out
