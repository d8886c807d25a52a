"""RobotModel: a URDF through pinocchio, reduced to the joints the log gives (CONTRACT §2)."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..config import CellConfig, Payload
from ..criterion.types import RobotState
from ..errors import ConfigError, InputError, ModelError
from . import builtin as builtin_mod
from .coords import JointCoordinates
from .description import FramePose, VisualDescription, description_path, fixed_frame_poses, visual_description
from .frame_ids import find_frame, frame_id
from .kinematics import BaseTransform, Evaluator
from .mapping import JointMapping, check_joint_map, map_log_joints
from .mass import chain_bodies, check_masses
from .segments import FrameProbe, SegmentSet, derive_segments, explicit_segments, require_frame
from .urdf_info import UrdfInfo, package_dirs, read_urdf

NO_ARMATURE = "URDF inertia without armature: m_R^-1 is overstated (permissive)"


class RobotModel:
    """The robot layer: segment end points, their Jacobians and B(q)^-1 per configuration.

    Build with `from_config(cfg)` or `from_urdf(path, ...)`. Every array is expressed in
    `base_frame`; Jacobian columns follow `joint_names` (pinocchio velocity order).
    """

    def __init__(
        self,
        info: UrdfInfo,
        *,
        builtin: str | None = None,
        base_frame: str | None = None,
        segments: Sequence[Sequence[str]] | None = None,
        joint_map: Mapping[str, str] | None = None,
        fixed_joints: Mapping[str, float] | None = None,
        tool_frame: str | None = None,
        armature: Sequence[float] | None = None,
        payload: Payload | None = None,
        config_file: str | None = None,
        assume_massless: Sequence[str] = (),
        segment_radii: Sequence[float] | None = None,
    ) -> None:
        self.urdf_path = info.path
        self.builtin = builtin
        self._info, self._file = info, config_file
        self._fixed = dict(fixed_joints or {})
        self._joint_map = dict(joint_map or {})
        self.payload = payload
        self.model = _build_pinocchio(info)
        self.notes: list[str] = []
        if payload is not None:
            self._add_payload(payload)
        self.coords = JointCoordinates(self.model, info, self._fixed, config_file)
        self.joint_names: tuple[str, ...] = self.coords.names
        self.continuous: tuple[bool, ...] = self.coords.continuous
        self.mimic = {j: m.leader for j, m in info.mimic.items()}
        check_joint_map(self._joint_map, self.joint_names, tuple(self._fixed), self.mimic, config_file)
        self.armature = self._armature(armature)
        probe = FrameProbe(self.model, self.coords)
        self.base_frame, base = self._base(probe, base_frame)
        segset = self._segments(probe, segments, tool_frame, segment_radii)
        #: (S,) capsule radius of each segment [m] (0: a beam; derived segments are beams)
        self.segment_radii = segset.radius_array()
        self.segments: tuple[tuple[str, str], ...] = tuple(segset.segments)
        self.segment_labels = tuple(f"{a}->{b}" for a, b in self.segments)
        self.segments_derived = segset.derived
        self.tool_frame = segset.tool_frame
        self.notes += segset.notes + self.coords.locked_out_of_limits(self._fixed)
        self.assume_massless = tuple(assume_massless)
        self._massless = self._check_masses()
        self.lower, self.upper = self.coords.limits()
        self.prismatic: tuple[bool, ...] = tuple(
            info.joint_types.get(n) == "prismatic" for n in self.joint_names
        )
        self.held_prismatic = frozenset(n for n in self._fixed if info.joint_types.get(n) == "prismatic")
        frames = list(dict.fromkeys([f for s in self.segments for f in s] + [self.tool_frame]))
        self._eval = Evaluator(self.model, self.coords, frames, self.armature, base, config_file)
        self._ia = np.array([self._eval.index[a] for a, _ in self.segments], dtype=int)
        self._ib = np.array([self._eval.index[b] for _, b in self.segments], dtype=int)
        self._it = self._eval.index[self.tool_frame]
        self._eval.evaluate(self.coords.sample(np.random.default_rng(7), 8))  # B(q) > 0 or ModelError
        self.assumptions = self._assumptions()
        self.package_dirs: list[Path] = package_dirs(info, self._builtin_share())
        self.package_paths: dict[str, Path] = {}  # [robot] package_paths (from_config)
        self.sha256 = self._hash()
        self._moving: frozenset[str] | None = None  # see moving_frames

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_config(cls, cfg: CellConfig) -> RobotModel:
        """The model of a cell configuration's [robot] table."""
        r = cfg.robot
        file = str(cfg.path) if cfg.path else None
        path = r.urdf if r.urdf is not None else builtin_mod.builtin_urdf_path(r.builtin or "", file=file)
        if r.urdf is not None:  # xacro expanded, package:// resolved (builtins are plain URDFs)
            path = description_path(Path(path), r.package_paths)
        model = cls(
            read_urdf(Path(path)),
            builtin=r.builtin,
            base_frame=r.base_frame,
            segments=r.segments,
            segment_radii=r.segment_radii,
            joint_map=r.joint_map,
            fixed_joints=r.fixed_joints,
            tool_frame=r.tool_frame,
            armature=r.armature,
            payload=r.payload,
            config_file=file,
            assume_massless=r.assume_massless,
        )
        model.package_paths = dict(r.package_paths)
        return model

    @classmethod
    def from_urdf(cls, path: str | Path, **options: Any) -> RobotModel:
        """The model of a URDF file; options as in [robot] (payload: Payload or a dict)."""
        payload = options.get("payload")
        if isinstance(payload, Mapping):
            options["payload"] = Payload(
                payload["frame"], float(payload["mass"]), tuple(payload.get("com", (0.0, 0.0, 0.0)))
            )  # type: ignore[arg-type]
        return cls(read_urdf(Path(path)), **options)

    @classmethod
    def from_builtin(cls, name: str, **options: Any) -> RobotModel:
        """A built-in robot of example-robot-data by name (panda, ur3, ur5, ur10, kinova, xarm7)."""
        return cls(read_urdf(builtin_mod.builtin_urdf_path(name)), builtin=name, **options)

    def visual_description(self) -> VisualDescription:
        """The URDF for a viewer: package:// resolved, unresolvable meshes removed (counted)."""
        return visual_description(Path(self.urdf_path), self.package_paths, self.package_dirs)

    def fixed_frame_poses(self) -> list[FramePose]:
        """Poses of the links fixed to the base frame (URDF fixed joints), for cloud frames."""
        return fixed_frame_poses(self._info.data, self.base_frame)

    # ------------------------------------------------------------------ per configuration
    def states(self, Q: np.ndarray) -> list[RobotState]:
        """RobotState for every row of Q (N, n) [rad or m] in joint_names order (batch path)."""
        return self._states(*self._eval.evaluate(self._check_q(Q, 2)))

    def states_and_tools(self, Q: np.ndarray) -> tuple[list[RobotState], tuple[np.ndarray, np.ndarray]]:
        """(states(Q), tools(Q)) from one kinematics pass (the audit's batch: the same values)."""
        P, J, Binv = self._eval.evaluate(self._check_q(Q, 2))
        return self._states(P, J, Binv), (P[:, self._it], J[:, self._it])

    def _states(self, P: np.ndarray, J: np.ndarray, Binv: np.ndarray) -> list[RobotState]:
        ra, rb, Ja, Jb = P[:, self._ia], P[:, self._ib], J[:, self._ia], J[:, self._ib]
        radius = self.segment_radii if np.any(self.segment_radii > 0) else None  # None: beams, the fast path
        return [
            RobotState(r_a=ra[i], r_b=rb[i], J_a=Ja[i], J_b=Jb[i], B_inv=Binv[i], radius=radius)
            for i in range(len(P))
        ]

    def state(self, q: np.ndarray) -> RobotState:
        """RobotState of one configuration q (n,)."""
        return self.states(self._check_q(q, 1)[None, :])[0]

    def tool(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tool point position (3,) [m] and positional Jacobian (3, n) in base_frame."""
        P, J, _ = self._eval.evaluate(self._check_q(q, 1)[None, :])
        return P[0, self._it], J[0, self._it]

    def tools(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tool positions (N, 3) [m] and Jacobians (N, 3, n) for Q (N, n)."""
        P, J, _ = self._eval.evaluate(self._check_q(Q, 2))
        return P[:, self._it], J[:, self._it]

    def frame_position(self, name: str, q: np.ndarray) -> np.ndarray:
        """Origin of any model frame in base_frame (3,) [m]; ConfigError for an unknown frame."""
        require_frame(self.model, name, self._file, "frame", "frame_position")
        data = self.model.createData()
        qf = self.coords.full_configurations(self._check_q(q, 1)[None, :])[0]
        pin.framesForwardKinematics(self.model, data, qf)
        p = data.oMf[frame_id(self.model, name)].translation.copy()
        base = self._eval.base
        return (p - base.p) @ base.R

    @property
    def moving_frames(self) -> frozenset[str]:
        """Names of the frames that move with the log's joints (eye-in-hand cloud frames)."""
        if self._moving is None:
            G = self.coords.G  # rows: pinocchio velocity index; non-zero: driven by a log joint

            def moves(fid: int) -> bool:
                joints = self.model.supports[self.model.frames[fid].parentJoint]
                return any(np.any(G[self.model.joints[j].idx_v] != 0) for j in joints if j > 0)

            names = {f.name for f in self.model.frames}
            self._moving = frozenset(n for n in names if moves(find_frame(self.model, n) or 0))
        return self._moving

    def link_pose(self, frame: str, q: np.ndarray) -> np.ndarray | None:
        """4x4 pose of a model frame in base_frame [m] at q (n,) by forward kinematics; None: no frame."""
        fid = find_frame(self.model, frame)
        if fid is None:
            return None
        data = self.model.createData()
        qf = self.coords.full_configurations(self._check_q(q, 1)[None, :])[0]
        pin.framesForwardKinematics(self.model, data, qf)
        oMf, base = data.oMf[fid], self._eval.base
        pose = np.eye(4)
        pose[:3, :3] = base.R.T @ oMf.rotation
        pose[:3, 3] = base.R.T @ (oMf.translation - base.p)
        return pose

    def urdf_joint_values(self, q: np.ndarray) -> dict[str, float]:
        """Every non-fixed URDF joint (moving, held, mimic) -> value [rad or m], to pose a viewer."""
        return self.coords.value_map(self._check_q(q, 1))

    def map_log_joints(
        self, log_names: Sequence[str], *, file: str | None = None, where: str | None = None
    ) -> JointMapping:
        """Where each of joint_names sits in a log's joint list (joint_map applied)."""
        return map_log_joints(
            log_names,
            self.joint_names,
            self._joint_map,
            tuple(self._fixed),
            self.mimic,
            file=file,
            where=where,
        )

    # ------------------------------------------------------------------ reporting
    def summary(self) -> dict[str, Any]:
        """JSON-able description for `inspect` and reports."""
        return {
            "source": f"builtin:{self.builtin}" if self.builtin else "urdf",
            "builtin": self.builtin,
            "urdf": str(self.urdf_path),
            "example_robot_data_version": builtin_mod.version() if self.builtin else None,
            "joint_names": list(self.joint_names),
            "continuous": list(self.continuous),
            "fixed_joints": dict(self._fixed),
            "mimic": dict(self.mimic),
            "joint_map": dict(self._joint_map),
            "segments": [
                {"frame_a": a, "frame_b": b, "label": f"{a}->{b}", "derived": self.segments_derived}
                for a, b in self.segments
            ],
            "segments_derived": self.segments_derived,
            "tool_frame": self.tool_frame,
            "base_frame": self.base_frame,
            "armature": [float(a) for a in self.armature] if self._armature_given else None,
            "payload": (
                {"frame": self.payload.frame, "mass": self.payload.mass, "com": list(self.payload.com)}
                if self.payload
                else None
            ),
            "assumptions": list(self.assumptions),
            "notes": list(self.notes),
            "sha256": self.sha256,
        }

    # ------------------------------------------------------------------ construction helpers
    def _fail(self, where: str, cause: str) -> ConfigError:
        return ConfigError(cause, file=self._file, where=where)

    def _add_payload(self, payload: Payload) -> None:
        """Add the payload as a point mass to the inertia of the body carrying its frame."""
        require_frame(self.model, payload.frame, self._file, "robot.payload.frame", "payload")
        frame = self.model.frames[frame_id(self.model, payload.frame)]
        lever = frame.placement.act(np.asarray(payload.com, dtype=float))
        joint = frame.parentJoint
        self.model.inertias[joint] = self.model.inertias[joint] + pin.Inertia(
            payload.mass, lever, np.zeros((3, 3))
        )
        if joint == 0:
            self.notes.append(f"payload frame {payload.frame} does not move: the payload changes nothing")

    def _armature(self, armature: Sequence[float] | None) -> np.ndarray:
        self._armature_given = armature is not None
        if armature is None:
            return np.zeros(len(self.joint_names))
        arm = np.asarray(armature, dtype=float)
        if arm.shape != (len(self.joint_names),):
            raise self._fail(
                "robot.armature",
                f"expected {len(self.joint_names)} rotor inertias (one per "
                f"joint: {', '.join(self.joint_names)}), got {arm.size}",
            )
        if np.any(arm < 0) or not np.all(np.isfinite(arm)):
            raise self._fail("robot.armature", "rotor inertias must be finite and >= 0 [kg m^2]")
        return arm

    def _base(self, probe: FrameProbe, base_frame: str | None) -> tuple[str, BaseTransform]:
        name = base_frame or self._info.root_link
        require_frame(self.model, name, self._file, "robot.base_frame", "base_frame")
        if probe.moves(name):
            raise self._fail(
                "robot.base_frame",
                f"{name!r} moves with the joints; the base frame must be fixed to the model root",
            )
        oMb = probe.placements(name)[0]
        return name, BaseTransform(R=oMb.rotation.copy(), p=oMb.translation.copy())

    def _segments(
        self,
        probe: FrameProbe,
        segments: Sequence[Sequence[str]] | None,
        tool_frame: str | None,
        radii: Sequence[float] | None,
    ) -> SegmentSet:
        if tool_frame is not None:
            require_frame(self.model, tool_frame, self._file, "robot.tool_frame", "tool_frame")
        if segments:
            pairs = tuple((a, b) for a, b in segments)
            return explicit_segments(probe, pairs, tool_frame, self._file, tuple(radii) if radii else None)
        return derive_segments(probe, self._info.root_link, tool_frame, self._file)

    def _check_masses(self) -> list[str]:
        """ConfigError unless every moving body on a segment's chain carries mass (mass.py)."""
        moving = np.zeros(self.model.njoints, dtype=bool)
        for j in range(1, self.model.njoints):
            moving[j] = bool(np.any(self.coords.G[self.model.joints[j].idx_v] != 0))
        bodies = chain_bodies(self.model, moving, [f for seg in self.segments for f in seg])
        links = [f.name for f in self.model.frames if f.type == pin.FrameType.BODY]
        return check_masses(bodies, self.assume_massless, links, self._file)

    def _assumptions(self) -> list[str]:
        out = list(self._massless)
        if not self._armature_given or not np.any(self.armature > 0):
            out.append(NO_ARMATURE)
        out.append("URDF inertial parameters taken as exact")
        if self.payload is not None:
            out.append(
                f"payload {self.payload.mass} kg at {list(self.payload.com)} m in {self.payload.frame} "
                "modelled as a point mass (its rotational inertia is neglected: permissive)"
            )
        if self._fixed:
            out.append(
                "joints held by fixed_joints are locked in B(q) (rows and columns removed before "
                "inversion, the stricter choice): "
                + ", ".join(f"{k} = {v}" for k, v in sorted(self._fixed.items()))
            )
        for follower, m in sorted(self._info.mimic.items()):
            out.append(f"mimic joint {follower} = {m.multiplier} * {m.leader} + {m.offset}")
        out.append("segments are lines between frame origins: link thickness is not modelled")
        return out

    def _builtin_share(self) -> list[Path]:
        try:
            return [builtin_mod.share_dir()] if self.builtin else []
        except ModelError:
            return []

    def _hash(self) -> str:
        options = {
            "builtin": self.builtin,
            "base_frame": self.base_frame,
            "segments": [list(s) for s in self.segments],
            "segments_derived": self.segments_derived,
            "joint_map": self._joint_map,
            "fixed_joints": self._fixed,
            "tool_frame": self.tool_frame,
            "armature": [float(a) for a in self.armature] if self._armature_given else None,
            "payload": (
                {"frame": self.payload.frame, "mass": self.payload.mass, "com": list(self.payload.com)}
                if self.payload
                else None
            ),
            "assume_massless": list(self.assume_massless),
        }
        h = hashlib.sha256(self._info.data)
        h.update(json.dumps(options, sort_keys=True, separators=(",", ":")).encode())
        return h.hexdigest()

    def _check_q(self, q: np.ndarray, ndim: int) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        n = len(self.joint_names)
        if q.ndim != ndim or q.shape[-1] != n:
            want = "(n,)" if ndim == 1 else "(N, n)"
            raise ValueError(f"expected joint values of shape {want} with n = {n}, got {q.shape}")
        if not np.all(np.isfinite(q)):
            bad = sorted({self.joint_names[i] for i in np.nonzero(~np.isfinite(q))[-1]})
            raise InputError(f"non-finite joint values for {', '.join(bad)}")
        return q


def _build_pinocchio(info: UrdfInfo) -> pin.Model:
    """pinocchio model with every URDF joint as its own joint (mimic applied by JointCoordinates)."""
    try:
        return pin.buildModelFromUrdf(str(info.path), mimic=False)
    except Exception as exc:  # pinocchio raises ValueError / RuntimeError / std::exception wrappers
        raise ModelError(
            f"pinocchio cannot parse the URDF: {' '.join(str(exc).split())}", file=str(info.path)
        ) from None
