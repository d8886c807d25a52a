"""The cell configuration (CONTRACT §2): TOML -> frozen, validated dataclasses.

Every invalid value raises ConfigError naming the file and the key. Paths are resolved
relative to the configuration file.
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .criterion.regions import (
    CONTACT_MODES,
    ISO_TS_15066_TABLE,
    BodyRegion,
    region_constant,
    region_inverse_mass,
)
from .criterion.rules import RULE_KEYS, RuleParams, parse_rule
from .errors import ConfigError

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
                "segments": [list(s) for s in self.robot.segments] if self.robot.segments else None,
                "joint_map": dict(self.robot.joint_map),
                "fixed_joints": dict(self.robot.fixed_joints),
                "tool_frame": self.robot.tool_frame,
                "armature": list(self.robot.armature) if self.robot.armature else None,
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
            },
            "safety": {
                "stopping_time": self.safety.stopping_time,
                "d_min": self.safety.d_min,
                "contact": self.safety.contact,
                "force_scale": self.safety.force_scale,
                "max_state_age": self.safety.max_state_age,
                "max_command_age": self.safety.max_command_age,
                "max_cloud_period": self.safety.max_cloud_period,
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
        }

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


# --------------------------------------------------------------------------- parsing helpers


class _Reader:
    """Typed access to one TOML table, raising ConfigError with file and key."""

    def __init__(self, table: Mapping[str, Any], prefix: str, file: str) -> None:
        self.table, self.prefix, self.file = table, prefix, file

    def fail(self, key: str, cause: str) -> ConfigError:
        return ConfigError(cause, file=self.file, where=f"{self.prefix}{key}")

    def check_keys(self, allowed: set[str]) -> None:
        for key in self.table:
            if key not in allowed:
                raise self.fail(key, f"unknown key (allowed: {', '.join(sorted(allowed))})")

    def number(self, key: str, default: float | None = None, required: bool = False) -> float | None:
        if key not in self.table:
            if required:
                raise self.fail(key, "missing required value")
            return default
        value = self.table[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(key, f"expected a number, got {type(value).__name__} {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise self.fail(key, "must be finite")
        return value

    def string(self, key: str, default: str | None = None, required: bool = False) -> str | None:
        if key not in self.table:
            if required:
                raise self.fail(key, "missing required value")
            return default
        value = self.table[key]
        if not isinstance(value, str) or not value:
            raise self.fail(key, f"expected a non-empty string, got {value!r}")
        return value

    def sub(self, key: str) -> _Reader:
        value = self.table.get(key, {})
        if not isinstance(value, Mapping):
            raise self.fail(key, "expected a table")
        return _Reader(value, f"{self.prefix}{key}.", self.file)

    def vector(self, key: str, length: int | None = None) -> tuple[float, ...] | None:
        if key not in self.table:
            return None
        value = self.table[key]
        if not isinstance(value, list) or any(
            isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) for v in value
        ):
            raise self.fail(key, f"expected a list of finite numbers, got {value!r}")
        if length is not None and len(value) != length:
            raise self.fail(key, f"expected {length} numbers, got {len(value)}")
        return tuple(float(v) for v in value)


def load_config(path: str | Path) -> CellConfig:
    """Read and validate a cell configuration file (TOML)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(
            f"cannot read configuration: {exc.__class__.__name__}: {exc}", file=str(path)
        ) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"invalid TOML: {exc}", file=str(path)) from None
    return parse_config(data, path)


def parse_config(data: Mapping[str, Any], path: Path | None = None) -> CellConfig:
    """Validate a parsed TOML mapping; `path` anchors relative paths and error messages."""
    file = str(path) if path else "<config>"
    root = _Reader(data, "", file)
    root.check_keys({"robot", "cloud", "topics", "safety", "labels", "body_regions"})
    base = path.parent if path else Path.cwd()
    robot = _parse_robot(root.sub("robot"), base)
    topics = _parse_topics(root.sub("topics"))
    safety = _parse_safety(root.sub("safety"))
    regions = _parse_regions(root.sub("body_regions"))
    labels, ignore = _parse_labels(root.sub("labels"), regions)
    cloud = _parse_cloud(root.sub("cloud"))
    return CellConfig(
        path=path,
        robot=robot,
        topics=topics,
        safety=safety,
        labels=labels,
        ignore_labels=ignore,
        regions=regions,
        cloud_transform=cloud,
        raw=dict(data),
    )


def _parse_robot(r: _Reader, base: Path) -> RobotConfig:
    r.check_keys(
        {
            "urdf",
            "builtin",
            "base_frame",
            "segments",
            "joint_map",
            "fixed_joints",
            "tool_frame",
            "armature",
            "payload",
        }
    )
    urdf, builtin = r.string("urdf"), r.string("builtin")
    if (urdf is None) == (builtin is None):
        raise r.fail("urdf", "give exactly one of [robot] urdf or [robot] builtin")
    if builtin is not None and builtin not in BUILTIN_ROBOTS:
        raise r.fail("builtin", f"unknown built-in robot {builtin!r} (known: {', '.join(BUILTIN_ROBOTS)})")
    urdf_path = (base / urdf).resolve() if urdf else None
    segments = None
    radii = None
    if "segments" in r.table:
        raw = r.table["segments"]
        if (
            not isinstance(raw, list)
            or not raw
            or not all(
                isinstance(s, list)
                and len(s) in (2, 3)
                and all(isinstance(f, str) and f for f in s[:2])
                and (len(s) == 2 or _is_radius(s[2]))
                for s in raw
            )
        ):
            raise r.fail(
                "segments",
                "expected a non-empty list of [frame_a, frame_b] or [frame_a, frame_b, radius >= 0]",
            )
        segments = tuple((s[0], s[1]) for s in raw)
        radii = tuple(float(s[2]) if len(s) == 3 else 0.0 for s in raw)
    joint_map = _string_map(r, "joint_map")
    fixed = r.sub("fixed_joints")
    fixed_joints = {k: fixed.number(k) for k in fixed.table}
    armature = r.vector("armature")
    if armature is not None and any(a < 0 for a in armature):
        raise r.fail("armature", "rotor inertias must be >= 0")
    payload = None
    if "payload" in r.table:
        p = r.sub("payload")
        p.check_keys({"frame", "mass", "com"})
        mass = p.number("mass", required=True)
        if mass <= 0:
            raise p.fail("mass", "must be > 0 [kg]")
        com = p.vector("com", 3) or (0.0, 0.0, 0.0)
        payload = Payload(frame=p.string("frame", required=True), mass=mass, com=com)  # type: ignore[arg-type]
    return RobotConfig(
        urdf=urdf_path,
        builtin=builtin,
        base_frame=r.string("base_frame"),
        segments=segments,
        joint_map=joint_map,
        fixed_joints=fixed_joints,
        tool_frame=r.string("tool_frame"),
        armature=armature,
        payload=payload,
        segment_radii=radii,
    )


def _is_radius(value: Any) -> bool:
    """A capsule radius [m]: a finite number >= 0."""
    return (
        not isinstance(value, bool)
        and isinstance(value, (int, float))
        and math.isfinite(value)
        and value >= 0
    )


def _string_map(r: _Reader, key: str) -> dict[str, str]:
    sub = r.sub(key)
    out = {}
    for k, v in sub.table.items():
        if not isinstance(v, str) or not v:
            raise sub.fail(k, f"expected a joint name string, got {v!r}")
        out[k] = v
    return out


def _parse_topics(r: _Reader) -> Topics:
    r.check_keys({"joint_states", "joint_command", "human_cloud", "scaling"})
    return Topics(
        joint_states=r.string("joint_states", required=True),  # type: ignore[arg-type]
        human_cloud=r.string("human_cloud", required=True),  # type: ignore[arg-type]
        joint_command=r.string("joint_command"),
        scaling=r.string("scaling"),
    )


def _parse_safety(r: _Reader) -> SafetyConfig:
    r.check_keys(
        {
            "stopping_time",
            "d_min",
            "contact",
            "force_scale",
            "max_state_age",
            "max_command_age",
            "max_cloud_period",
            *RULE_KEYS,
        }
    )
    ts = r.number("stopping_time", required=True)
    assert ts is not None
    if ts <= 0:
        raise r.fail("stopping_time", f"must be > 0 [s], got {ts}")
    contact = r.string("contact", "quasi-static")
    if contact not in CONTACT_MODES:
        raise r.fail("contact", f"must be one of {', '.join(CONTACT_MODES)}, got {contact!r}")
    scale = r.number("force_scale", 1.0)
    assert scale is not None
    if not 0 < scale <= 1:
        raise r.fail("force_scale", f"must lie in (0, 1], got {scale}")
    values = {}
    for key, default in (
        ("d_min", 0.05),
        ("max_state_age", 0.02),
        ("max_command_age", 0.1),
        ("max_cloud_period", 0.5),
    ):
        v = r.number(key, default)
        assert v is not None
        if v < 0 or (key != "d_min" and v == 0):
            raise r.fail(key, f"must be {'>= 0' if key == 'd_min' else '> 0'}, got {v}")
        values[key] = v
    rule = parse_rule(r.table, ts, file=r.file, prefix=r.prefix)
    return SafetyConfig(stopping_time=ts, contact=contact, force_scale=scale, rule=rule, **values)  # type: ignore[arg-type]


def _parse_regions(r: _Reader) -> dict[str, BodyRegion]:
    regions = dict(ISO_TS_15066_TABLE)
    for name in r.table:
        sub = r.sub(name)
        sub.check_keys({"max_force", "spring_constant", "effective_mass"})
        base = regions.get(name)
        if base is None:
            missing = [k for k in ("max_force", "spring_constant", "effective_mass") if k not in sub.table]
            if missing:
                raise sub.fail(
                    missing[0],
                    f"unknown body region {name!r}: a new region needs "
                    "max_force, spring_constant and effective_mass",
                )
            base = BodyRegion(name, 0.0, 1.0, 1.0)
        values = {}
        for key in ("max_force", "spring_constant", "effective_mass"):
            v = sub.number(key, getattr(base, key))
            assert v is not None
            if key == "max_force" and v < 0 or key != "max_force" and v <= 0:
                raise sub.fail(key, f"invalid value {v}")
            values[key] = v
        regions[name] = BodyRegion(name, transient_allowed=base.transient_allowed, **values)
    return regions


def _parse_labels(r: _Reader, regions: Mapping[str, BodyRegion]) -> tuple[dict[int, str], frozenset[int]]:
    labels: dict[int, str] = {}
    ignore: set[int] = set()
    for key, value in r.table.items():
        if key == "ignore":
            if not isinstance(value, list) or not all(
                isinstance(v, int) and not isinstance(v, bool) for v in value
            ):
                raise r.fail(key, "expected a list of integer label ids")
            ignore.update(value)
            continue
        try:
            label = int(key)
        except ValueError:
            raise r.fail(key, "label keys must be integer ids") from None
        if not isinstance(value, str) or (value not in regions and value != STRICTEST):
            raise r.fail(key, f"unknown body region {value!r} (known: {', '.join(regions)}, {STRICTEST})")
        labels[label] = value
    if not labels:
        raise ConfigError("at least one label id must map to a body region", file=r.file, where="[labels]")
    both = ignore & set(labels)
    if both:
        raise r.fail("ignore", f"label ids both mapped and ignored: {sorted(both)}")
    return labels, frozenset(ignore)


def _parse_cloud(r: _Reader) -> FixedTransform | None:
    r.check_keys({"transform"})
    if "transform" not in r.table:
        return None
    t = r.sub("transform")
    t.check_keys({"parent", "child", "translation", "rotation_xyzw"})
    translation = t.vector("translation", 3) or (0.0, 0.0, 0.0)
    rotation = t.vector("rotation_xyzw", 4) or (0.0, 0.0, 0.0, 1.0)
    if math.sqrt(sum(v * v for v in rotation)) < 1e-9:
        raise t.fail("rotation_xyzw", "quaternion has zero norm")
    return FixedTransform(
        parent=t.string("parent", required=True),
        child=t.string("child", required=True),  # type: ignore[arg-type]
        translation=translation,
        rotation_xyzw=rotation,
    )  # type: ignore[arg-type]
