"""Segments (beams between two frame origins): validation and derivation from the joint chain.

A segment [frame_a, frame_b] is valid when both frames exist and frame_b's origin is fixed in
frame_a's body: its position expressed in frame_a does not depend on q. frame_b itself may rotate
(panda_link3 turns about joint 3, whose axis passes through its origin). This makes the beam a
rigid body, which the engine relies on: (J_b - J_a)^T (r_b - r_a) = 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..errors import ConfigError, ModelError
from .coords import JointCoordinates
from .frame_ids import find_frame, frame_id

RIGID_TOL = 1e-9  # [m] allowed variation of frame_b's origin in frame_a over sampled q
ZERO_LENGTH = 1e-9  # [m] shorter segments are points
N_SAMPLES = 12  # random configurations for the rigidity and mobility checks


@dataclass
class SegmentSet:
    """The segments in use, whether they were derived, and notes on what was dropped.

    radii: capsule radius per segment [m] (CONTRACT §2; derived segments: 0, beams).
    """

    segments: list[tuple[str, str]]
    derived: bool
    tool_frame: str
    notes: list[str] = field(default_factory=list)
    radii: list[float] = field(default_factory=list)

    def radius_array(self) -> np.ndarray:
        """(S,) radii [m], zeros where none were configured (for RobotState.radius)."""
        return np.array(self.radii if self.radii else [0.0] * len(self.segments), dtype=float)


class FrameProbe:
    """Slow-path pinocchio queries on sampled configurations (used only at load time)."""

    def __init__(self, model: pin.Model, coords: JointCoordinates, seed: int = 20200) -> None:
        self.model, self.coords = model, coords
        self.data = model.createData()
        rng = np.random.default_rng(seed)
        Q = np.vstack([np.zeros((1, coords.n)), coords.sample(rng, N_SAMPLES - 1)])
        self.Qfull = coords.full_configurations(Q)
        self._oMf: list[list[pin.SE3]] = []
        for q in self.Qfull:
            pin.framesForwardKinematics(model, self.data, q)
            self._oMf.append([m.copy() for m in self.data.oMf])

    def placements(self, name: str) -> list[pin.SE3]:
        """World placement of a frame at every sampled configuration."""
        fid = frame_id(self.model, name)
        return [frames[fid] for frames in self._oMf]

    def origin_in(self, a: str, b: str) -> np.ndarray:
        """Origin of frame b expressed in frame a, per sample: (N_SAMPLES, 3) [m]."""
        return np.array([pa.actInv(pb.translation) for pa, pb in zip(self.placements(a), self.placements(b))])

    def moves(self, name: str) -> bool:
        """Whether the frame's origin has a non-zero Jacobian w.r.t. the moving joints."""
        fid = frame_id(self.model, name)
        for q in self.Qfull:
            J = pin.computeFrameJacobian(self.model, self.data, q, fid, pin.LOCAL_WORLD_ALIGNED)
            J = np.reshape(J, (6, self.model.nv))[:3]
            if np.max(np.abs(J @ self.coords.G), initial=0.0) > 1e-12:
                return True
        return False

    def effective_moving(self, joint: int) -> bool:
        """Whether pinocchio joint `joint` moves with the log's joints (moving or mimic of one)."""
        jm = self.model.joints[joint]
        return bool(np.any(self.coords.G[jm.idx_v] != 0))


def require_frame(model: pin.Model, name: str, file: str | None, where: str, what: str) -> None:
    """ConfigError unless the model has a frame of that name (by name and type, see frame_ids)."""
    if find_frame(model, name) is None:
        raise ConfigError(f"{what}: no frame {name!r} in the model", file=file, where=where)


def check_rigid(probe: FrameProbe, a: str, b: str, file: str | None, where: str, derived: bool) -> None:
    """ConfigError naming the segment unless b's origin is fixed in a's body."""
    rel = probe.origin_in(a, b)
    drift = float(np.max(np.linalg.norm(rel - rel[0], axis=1)))
    if drift > RIGID_TOL:
        hint = (
            "derived from the joint chain (a prismatic joint?); give [robot] segments"
            if derived
            else "a joint between them moves it; split the segment at that joint"
        )
        raise ConfigError(
            f"segment [{a}, {b}]: the origin of {b} is not fixed in {a}'s body "
            f"(moves by up to {drift:.3g} m over sampled configurations): {hint}",
            file=file,
            where=where,
        )


def explicit_segments(
    probe: FrameProbe,
    segments: tuple[tuple[str, str], ...],
    tool_frame: str | None,
    file: str | None,
    radii: tuple[float, ...] | None = None,
) -> SegmentSet:
    """Validate configured segments; the tool frame defaults to the last segment's frame_b."""
    notes = []
    for i, (a, b) in enumerate(segments):
        where = f"robot.segments[{i}]"
        for f in (a, b):
            require_frame(probe.model, f, file, where, f"segment [{a}, {b}]")
        check_rigid(probe, a, b, file, where, derived=False)
        length = float(np.linalg.norm(probe.origin_in(a, b)[0]))
        if length < ZERO_LENGTH:
            notes.append(f"segment {a}->{b} has zero length (a point)")
    return SegmentSet(list(segments), False, tool_frame or segments[-1][1], notes, list(radii or ()))


def derive_segments(
    probe: FrameProbe, root_link: str, tool_frame: str | None, file: str | None
) -> SegmentSet:
    """Segments between consecutive joint origins from the root to the tip (or tool_frame)."""
    model = probe.model
    chain, notes = _chain(probe, tool_frame)
    points = [root_link] + [_child_link_frame(model, j) for j in chain]
    tip = tool_frame or _tip_frame(probe, chain[-1] if chain else 0, points[-1])
    if tip != points[-1]:
        points.append(tip)
    segments = []
    for a, b in zip(points[:-1], points[1:]):
        length = float(np.linalg.norm(probe.origin_in(a, b)[0]))
        if length < ZERO_LENGTH:
            notes.append(f"derived segment {a}->{b} dropped: zero length (coinciding joint origins)")
            continue
        if not (probe.moves(a) or probe.moves(b)):
            notes.append(f"derived segment {a}->{b} dropped: it cannot move")
            continue
        check_rigid(probe, a, b, file, "robot.segments", derived=True)
        segments.append((a, b))
    if not segments:
        raise ModelError(
            "no moving segment could be derived from the joint chain; give [robot] segments",
            file=file,
            where="robot.segments",
        )
    return SegmentSet(segments, True, tool_frame or segments[-1][1], notes)


def _chain(probe: FrameProbe, tool_frame: str | None) -> tuple[list[int], list[str]]:
    """Moving pinocchio joints from the root to the tip: stops where the tree branches."""
    model = probe.model
    if tool_frame is not None:
        joint = model.frames[frame_id(model, tool_frame)].parentJoint
        return [j for j in model.supports[joint] if j > 0 and probe.effective_moving(j)], []

    def movers(i: int) -> list[int]:
        out: list[int] = []
        for c in model.children[i]:
            out.extend([c] if probe.effective_moving(c) else movers(c))
        return out

    chain: list[int] = []
    notes: list[str] = []
    cur = 0
    while True:
        nxt = movers(cur)
        if len(nxt) != 1:
            if len(nxt) > 1:
                notes.append(
                    f"segment derivation stops at {model.names[cur]}: the chain branches into "
                    f"{', '.join(model.names[c] for c in nxt)} (give [robot] segments to cover them)"
                )
            return chain, notes
        cur = nxt[0]
        chain.append(cur)


def _child_link_frame(model: pin.Model, joint: int) -> str:
    """The URDF child link of a joint (BODY frame at the joint origin), else the joint's frame."""
    for f in model.frames:
        if f.parentJoint == joint and f.type == pin.FrameType.BODY and f.placement.isIdentity():
            return f.name
    return model.names[joint]


def _tip_frame(probe: FrameProbe, joint: int, last: str) -> str:
    """Farthest BODY frame rigidly carried by `joint` (through locked joints) from `last`."""
    model = probe.model
    rigid, stack = set(), [joint]
    while stack:
        j = stack.pop()
        rigid.add(j)
        stack.extend(c for c in model.children[j] if not probe.effective_moving(c))
    best, best_d = last, ZERO_LENGTH
    for f in model.frames:
        if f.type == pin.FrameType.BODY and f.parentJoint in rigid:
            d = float(np.linalg.norm(probe.origin_in(last, f.name)[0]))
            if d >= best_d:
                best, best_d = f.name, d
    return best
