"""`inspect --config`: every configuration problem at once (topics, joints, frames, labels).

Each check adds its findings to the report's problems and goes on; the cycle stream is
computed only when no configuration problem was found (it would stop at the first).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..config import CellConfig
from ..errors import InputError, SsmcheckError
from .decode import StaticTransform
from .eye_in_hand import LinkPoses, moving_link
from .frames import FrameTree, urdf_frames

if TYPE_CHECKING:
    from .inspect import InspectReport, _Inspector


def with_config(
    paths: Sequence[Path], cfg: CellConfig, ins: _Inspector, report: InspectReport
) -> dict[str, Any]:
    """The config part of the report; problems appended to report.problems."""
    before = len(report.problems)
    out: dict[str, Any] = {"path": str(cfg.path) if cfg.path else None, "topics": {}}
    t = cfg.topics
    for role, topic in (
        ("joint_states", t.joint_states),
        ("joint_command", t.joint_command),
        ("human_cloud", t.human_cloud),
        ("scaling", t.scaling),
    ):
        if topic is None:
            continue
        present = topic in ins.stats
        out["topics"][role] = {"topic": topic, "present": present}
        if not present:
            report.problems.append(f"{report.log}: {topic}: configured {role} topic not found in the log")
    out["labels"] = _label_regions(cfg, ins.labels.get(t.human_cloud, Counter()), report)
    _unlabelled(cfg, ins, report)
    out["robot"], joints = _robot(cfg, report)
    if joints is not None:
        _joint_names(cfg, joints, ins, report)
        _frames(cfg, joints[2], ins, report, joints[3])
    if joints is not None and len(report.problems) == before:
        out["cycles"] = _cycles(paths, cfg, joints, report)
    elif joints is not None:
        report.notes.append("cycles not computed: fix the configuration problems first")
    return out


def _label_regions(cfg: CellConfig, hist: Counter, report: InspectReport) -> dict[str, Any]:
    out = {}
    for label, count in sorted(hist.items()):
        try:
            idx = cfg.label_region_index(int(label))
            region = "ignored" if idx is None else cfg.region_names()[idx]
        except KeyError:
            region = None
            report.problems.append(
                f"{report.log}: {cfg.topics.human_cloud}: unmapped label {label} "
                "(map it in [labels] or list it in [labels] ignore)"
            )
        out[str(label)] = {"points": count, "region": region}
    return out


def _unlabelled(cfg: CellConfig, ins: _Inspector, report: InspectReport) -> None:
    n = ins.unlabelled.get(cfg.topics.human_cloud, 0)
    if n and cfg.cloud_unlabelled is None:
        report.problems.append(
            f"{report.log}: {cfg.topics.human_cloud}: {n} clouds have no 'label' field "
            '(set [cloud] unlabelled = "strictest" or a region to check them)'
        )


def _robot(cfg: CellConfig, report: InspectReport) -> tuple[dict[str, Any] | None, tuple | None]:
    try:
        from ..robot import RobotModel  # written by the robot layer; imported lazily
    except ImportError as exc:
        report.notes.append(f"robot model unavailable ({exc}); segments and cycles not inspected")
        return None, None
    try:
        model = RobotModel.from_config(cfg)
        summary = model.summary()
    except SsmcheckError as exc:
        report.problems.append(exc.one_line())
        return None, None
    return summary, (list(model.joint_names), list(model.continuous), model.base_frame, model)


def _joint_names(cfg: CellConfig, joints: tuple, ins: _Inspector, report: InspectReport) -> None:
    """Every distinct joint-name list on the state and command topics against the model."""
    from .normalise import JointMapper

    for topic in (cfg.topics.joint_states, cfg.topics.joint_command):
        if topic is None:
            continue
        mapper = JointMapper(cfg, joints[0], topic)
        for names in ins.names.get(topic, Counter()):
            try:
                mapper.layout(tuple(names), report.log)
            except InputError as exc:
                report.problems.append(exc.one_line())
        report.notes.extend(mapper.notes)


def _frames(
    cfg: CellConfig, model_base: str, ins: _Inspector, report: InspectReport, poses: LinkPoses | None = None
) -> None:
    """Every cloud frame must reach the base frame (URDF, /tf_static, [cloud] transform) or a moving link."""
    base = cfg.robot.base_frame or model_base
    tree = FrameTree()
    for t in urdf_frames(cfg, base):
        tree.add(t, "URDF")
    identity = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    for child, (parent, topic) in ins.static.items():  # connectivity only: poses not needed here
        tree.add(StaticTransform(parent, child, *identity), topic)
    ct = cfg.cloud_transform
    if ct is not None:
        tree.add(StaticTransform(ct.parent, ct.child, ct.translation, ct.rotation_xyzw), "[cloud] transform")
    for frame in sorted(ins.frames.get(cfg.topics.human_cloud, set())):
        if frame == base:
            continue
        m = tree.lookup(base, frame) if frame else None
        if (m is None or not np.all(np.isfinite(m))) and moving_link(tree, frame, poses) is None:
            known = ", ".join(sorted(tree.edges)) or "none"
            report.problems.append(
                f"{report.log}: {cfg.topics.human_cloud}: no transform from cloud frame {frame!r} to base "
                f"frame {base!r} (frames known: {known}; add /tf_static or [cloud] transform)"
            )


def _cycles(paths: Sequence[Path], cfg: CellConfig, joints: tuple, report: InspectReport) -> dict[str, Any]:
    from .recording import open_recording

    names, continuous, base, poses = joints
    reasons: Counter = Counter()
    n = 0
    try:
        rec = open_recording(paths, cfg, names, continuous, base_frame=base, link_poses=poses)
        for c in rec.cycles():
            n += 1
            if c.reason:
                reasons[c.reason.split(":")[0]] += 1
    except InputError as exc:
        report.problems.append(exc.one_line())
        return {"error": exc.one_line()}
    info = rec.info
    report.notes.extend(info.notes)
    return {
        "cycles": n,
        "unverifiable": sum(reasons.values()),
        "reasons": dict(reasons),
        "velocity_source": info.velocity_source,
        "has_measured_velocity": info.has_measured_velocity,
        "gaps": [{"start_ns": g.start_ns, "end_ns": g.end_ns, "reason": g.reason} for g in info.gaps],
    }
