"""TOML -> CellConfig: load_config and the parsers of [robot], [topics], [safety], [cloud]."""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..criterion.regions import CONTACT_MODES, BodyRegion
from ..criterion.rules import RULE_KEYS, parse_rule
from ..errors import ConfigError
from .files import read_input_file
from .labels import parse_labels, parse_regions
from .reader import Reader
from .types import (
    BUILTIN_ROBOTS,
    STRICTEST,
    CellConfig,
    FixedTransform,
    Payload,
    RobotConfig,
    SafetyConfig,
    Topics,
)


def load_config(path: str | Path) -> CellConfig:
    """Read and validate a cell configuration file (TOML)."""
    path = Path(path)
    raw = read_input_file(path, "configuration", ConfigError)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"cannot read configuration: not UTF-8 text: {exc}", file=str(path)) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"invalid TOML: {exc}", file=str(path)) from None
    return parse_config(data, path)


def parse_config(data: Mapping[str, Any], path: Path | None = None) -> CellConfig:
    """Validate a parsed TOML mapping; `path` anchors relative paths and error messages."""
    file = str(path) if path else "<config>"
    root = Reader(data, "", file)
    root.check_keys({"robot", "cloud", "topics", "safety", "labels", "body_regions"})
    base = path.parent if path else Path.cwd()
    robot = _parse_robot(root.sub("robot"), base)
    topics = _parse_topics(root.sub("topics"))
    safety = _parse_safety(root.sub("safety"))
    regions = parse_regions(root.sub("body_regions"))
    labels, ignore = parse_labels(root.sub("labels"), regions)
    cloud = _parse_cloud(root.sub("cloud"))
    unlabelled = _parse_unlabelled(root.sub("cloud"), regions)
    return CellConfig(
        path=path,
        robot=robot,
        topics=topics,
        safety=safety,
        labels=labels,
        ignore_labels=ignore,
        regions=regions,
        cloud_transform=cloud,
        cloud_unlabelled=unlabelled,
        raw=dict(data),
    )


def _parse_robot(r: Reader, base: Path) -> RobotConfig:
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
            "package_paths",
            "assume_massless",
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
    fixed_joints = {k: fixed.required_number(k) for k in fixed.table}
    armature = r.vector("armature")
    if armature is not None and any(a < 0 for a in armature):
        raise r.fail("armature", "rotor inertias must be >= 0")
    massless = r.table.get("assume_massless", [])
    if not isinstance(massless, list) or not all(isinstance(m, str) and m for m in massless):
        raise r.fail("assume_massless", f"expected a list of link names, got {massless!r}")
    payload = None
    if "payload" in r.table:
        p = r.sub("payload")
        p.check_keys({"frame", "mass", "com"})
        mass = p.required_number("mass")
        if mass <= 0:
            raise p.fail("mass", "must be > 0 [kg]")
        c = p.vector("com", 3) or (0.0, 0.0, 0.0)
        payload = Payload(frame=p.required_string("frame"), mass=mass, com=(c[0], c[1], c[2]))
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
        assume_massless=tuple(dict.fromkeys(massless)),
        package_paths={k: (base / v).resolve() for k, v in _string_map(r, "package_paths").items()},
    )


def _string_map(r: Reader, key: str) -> dict[str, str]:
    sub = r.sub(key)
    out = {}
    for k, v in sub.table.items():
        if not isinstance(v, str) or not v:
            raise sub.fail(k, f"expected a joint name string, got {v!r}")
        out[k] = v
    return out


def _parse_topics(r: Reader) -> Topics:
    r.check_keys({"joint_states", "joint_command", "human_cloud", "scaling", "command_joints"})
    _one_role_per_topic(r, ("joint_states", "joint_command", "human_cloud", "scaling"))
    names = r.table.get("command_joints")
    if names is not None and (
        not isinstance(names, list) or not names or not all(isinstance(n, str) and n for n in names)
    ):
        raise r.fail("command_joints", f"expected a non-empty list of joint names, got {names!r}")
    return Topics(
        command_joints=tuple(names) if names is not None else None,
        joint_states=r.required_string("joint_states"),
        human_cloud=r.required_string("human_cloud"),
        joint_command=r.string("joint_command"),
        scaling=r.string("scaling"),
    )


def _one_role_per_topic(r: Reader, roles: tuple[str, ...]) -> None:
    """ConfigError naming the topic and both roles when two roles share one topic.

    Names compare with and without a leading slash (CONTRACT §3).
    """
    seen: dict[str, str] = {}
    for role in roles:
        name = r.table.get(role)
        if not isinstance(name, str) or not name:
            continue
        key = name.lstrip("/")
        if key in seen:
            raise r.fail(
                role,
                f"topic {name!r} is given for two roles, {seen[key]} and {role}: "
                "each role needs its own topic",
            )
        seen[key] = role


def _parse_safety(r: Reader) -> SafetyConfig:
    r.check_keys(
        {
            "stopping_time",
            "d_min",
            "contact",
            "force_scale",
            "max_state_age",
            "max_command_age",
            "max_cloud_period",
            "velocity_from_positions",
            *RULE_KEYS,
        }
    )
    from_positions = r.table.get("velocity_from_positions", False)
    if not isinstance(from_positions, bool):
        raise r.fail("velocity_from_positions", f"expected true or false, got {from_positions!r}")
    ts = r.required_number("stopping_time")
    if ts <= 0:
        raise r.fail("stopping_time", f"must be > 0 [s], got {ts}")
    contact = r.string("contact", "quasi-static") or "quasi-static"
    if contact not in CONTACT_MODES:
        raise r.fail("contact", f"must be one of {', '.join(CONTACT_MODES)}, got {contact!r}")
    scale = r.number("force_scale", 1.0)
    assert scale is not None
    if not 0 < scale <= 1:
        raise r.fail("force_scale", f"must lie in (0, 1], got {scale}")
    values: dict[str, float] = {}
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
    return SafetyConfig(
        stopping_time=ts,
        contact=contact,
        force_scale=scale,
        velocity_from_positions=from_positions,
        d_min=values["d_min"],
        max_state_age=values["max_state_age"],
        max_command_age=values["max_command_age"],
        max_cloud_period=values["max_cloud_period"],
        rule=parse_rule(r.table, ts, file=r.file, prefix=r.prefix),
    )


def _is_radius(value: Any) -> bool:
    """A capsule radius [m]: a finite number >= 0."""
    return (
        not isinstance(value, bool)
        and isinstance(value, (int, float))
        and math.isfinite(value)
        and value >= 0
    )


def _parse_cloud(r: Reader) -> FixedTransform | None:
    r.check_keys({"transform", "unlabelled"})
    if "transform" not in r.table:
        return None
    t = r.sub("transform")
    t.check_keys({"parent", "child", "translation", "rotation_xyzw"})
    p = t.vector("translation", 3) or (0.0, 0.0, 0.0)
    q = t.vector("rotation_xyzw", 4) or (0.0, 0.0, 0.0, 1.0)
    if math.sqrt(sum(v * v for v in q)) < 1e-9:
        raise t.fail("rotation_xyzw", "quaternion has zero norm")
    return FixedTransform(
        parent=t.required_string("parent"),
        child=t.required_string("child"),
        translation=(p[0], p[1], p[2]),
        rotation_xyzw=(q[0], q[1], q[2], q[3]),
    )


def _parse_unlabelled(r: Reader, regions: Mapping[str, BodyRegion]) -> str | None:
    """[cloud] unlabelled: a region name or "strictest" (every point of a label-less cloud)."""
    value = r.string("unlabelled")
    if value is not None and value != STRICTEST and value not in regions:
        raise r.fail("unlabelled", f"unknown body region {value!r} (a region name or {STRICTEST!r})")
    return value
