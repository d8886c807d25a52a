"""Map the log's joint values q (n,) onto pinocchio's full configuration.

The pinocchio model is built with every URDF joint as a joint of its own (mimic tags ignored
by pinocchio, applied here). Each full joint's value [rad or m] is an affine function of the
moving joints: value = q @ W[:, j] + c[j]. Moving joints: a unit column; joints held by
`fixed_joints` (locked): zero column, c = the held value; mimic followers: multiplier times
their leader's column, c composed from the offsets. The same W maps velocities:
v_full = G qd with G = W^T placed at the velocity indices, so J = J_full G and
B = G^T B_full G (locked joints' rows and columns drop out; mimic followers add their inertia
through the leader).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import ConfigError, ModelError
from .urdf_info import UrdfInfo


@dataclass(frozen=True)
class FullJoint:
    """One pinocchio joint: name, q index, v index, continuous (nq = 2: cos, sin)."""

    name: str
    idx_q: int
    idx_v: int
    continuous: bool
    kind: str  # "moving" | "locked" | "mimic"


class JointCoordinates:
    """The affine map from the n moving joints to the full pinocchio configuration."""

    def __init__(
        self, model: pin.Model, info: UrdfInfo, fixed_joints: Mapping[str, float], file: str | None
    ) -> None:
        self.model = model
        self.file = file
        self.joints = self._classify(info, fixed_joints)
        self.moving = [j for j in self.joints if j.kind == "moving"]
        self.names = tuple(j.name for j in self.moving)
        self.continuous = tuple(j.continuous for j in self.moving)
        self.n = len(self.moving)
        self.W, self.c = self._affine(info, fixed_joints)
        self.G = np.zeros((model.nv, self.n))
        for k, j in enumerate(self.joints):
            self.G[j.idx_v] = self.W[:, k]
        self._lin = np.array([j.idx_q for j in self.joints if not j.continuous], dtype=int)
        self._lin_k = np.array([k for k, j in enumerate(self.joints) if not j.continuous], dtype=int)
        self._cont = np.array([j.idx_q for j in self.joints if j.continuous], dtype=int)
        self._cont_k = np.array([k for k, j in enumerate(self.joints) if j.continuous], dtype=int)

    # ------------------------------------------------------------------ construction
    def _classify(self, info: UrdfInfo, fixed: Mapping[str, float]) -> list[FullJoint]:
        m = self.model
        names = [m.names[i] for i in range(1, m.njoints)]
        for key in fixed:
            self._check_fixed_key(key, names, info)
        out = []
        for i in range(1, m.njoints):
            jm, name = m.joints[i], m.names[i]
            if jm.nv != 1:
                raise ModelError(
                    f"joint {name!r} has {jm.nv} degrees of freedom; only 1-DoF joints "
                    "(revolute, continuous, prismatic) are supported",
                    file=str(info.path),
                )
            kind = "mimic" if name in info.mimic else "locked" if name in fixed else "moving"
            out.append(FullJoint(name, jm.idx_q, jm.idx_v, jm.nq == 2, kind))
        return out

    def _check_fixed_key(self, key: str, names: list[str], info: UrdfInfo) -> None:
        where = f"robot.fixed_joints.{key}"
        if key in info.mimic:
            raise ConfigError(
                f"joint {key!r} is a mimic joint following {info.mimic[key].leader!r}: "
                "hold its leader instead",
                file=self.file,
                where=where,
            )
        if key not in names:
            kind = info.joint_types.get(key)
            cause = (
                f"joint {key!r} is a fixed joint in the URDF and takes no value"
                if kind == "fixed"
                else f"no joint {key!r} in the model (joints: {', '.join(names)})"
            )
            raise ConfigError(cause, file=self.file, where=where)

    def _affine(self, info: UrdfInfo, fixed: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
        index = {j.name: k for k, j in enumerate(self.joints)}
        moving = {j.name: k for k, j in enumerate(self.moving)}
        W = np.zeros((self.n, len(self.joints)))
        c = np.zeros(len(self.joints))

        def resolve(name: str, depth: int = 0) -> tuple[np.ndarray, float]:
            if depth > len(self.joints):
                raise ModelError(f"mimic joints form a cycle at {name!r}", file=str(info.path))
            if name in moving:
                col = np.zeros(self.n)
                col[moving[name]] = 1.0
                return col, 0.0
            if name in fixed:
                return np.zeros(self.n), float(fixed[name])
            mim = info.mimic.get(name)
            if mim is None or mim.leader not in index:
                raise ModelError(
                    f"mimic joint {name!r} follows unknown joint {mim.leader if mim else None!r}",
                    file=str(info.path),
                )
            col, off = resolve(mim.leader, depth + 1)
            return mim.multiplier * col, mim.multiplier * off + mim.offset

        for k, j in enumerate(self.joints):
            W[:, k], c[k] = resolve(j.name)
        return W, c

    # ------------------------------------------------------------------ evaluation
    def values(self, Q: np.ndarray) -> np.ndarray:
        """Every full joint's value (N, n_full) [rad or m] for Q (N, n)."""
        return Q @ self.W + self.c

    def full_configurations(self, Q: np.ndarray) -> np.ndarray:
        """Pinocchio configurations (N, nq) for Q (N, n); continuous joints as (cos, sin)."""
        A = self.values(Q)
        out = np.empty((Q.shape[0], self.model.nq))
        out[:, self._lin] = A[:, self._lin_k]
        out[:, self._cont] = np.cos(A[:, self._cont_k])
        out[:, self._cont + 1] = np.sin(A[:, self._cont_k])
        return out

    def value_map(self, q: np.ndarray) -> dict[str, float]:
        """URDF joint name -> value for every non-fixed-type joint (moving, locked, mimic)."""
        vals = self.values(np.asarray(q, dtype=float).reshape(1, -1))[0]
        return {j.name: float(v) for j, v in zip(self.joints, vals)}

    def sample(self, rng: np.random.Generator, count: int) -> np.ndarray:
        """`count` random configurations (count, n) within joint limits ([-pi, pi] when unbounded)."""
        lo = np.empty(self.n)
        hi = np.empty(self.n)
        for k, j in enumerate(self.moving):
            a, b = -math.pi, math.pi
            if not j.continuous:
                la, lb = self.model.lowerPositionLimit[j.idx_q], self.model.upperPositionLimit[j.idx_q]
                if np.isfinite(la) and np.isfinite(lb) and lb > la and lb - la < 1e3:
                    a, b = la, lb
            lo[k], hi[k] = a, b
        return rng.uniform(lo, hi, size=(count, self.n))

    def limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper position limits (n,) [rad or m] of the moving joints.

        -inf / +inf for continuous joints and for limits the URDF does not state (pinocchio
        reads a missing or degenerate limit as an empty or huge interval).
        """
        lo = np.full(self.n, -np.inf)
        hi = np.full(self.n, np.inf)
        for k, j in enumerate(self.moving):
            if j.continuous:
                continue
            la, lb = self.model.lowerPositionLimit[j.idx_q], self.model.upperPositionLimit[j.idx_q]
            if np.isfinite(la) and np.isfinite(lb) and lb > la and lb - la < 1e3:
                lo[k], hi[k] = la, lb
        return lo, hi

    def locked_out_of_limits(self, fixed: Mapping[str, float]) -> list[str]:
        """Notes for held values outside the URDF limits."""
        notes = []
        for j in self.joints:
            if j.kind != "locked" or j.continuous:
                continue
            v = fixed[j.name]
            la, lb = self.model.lowerPositionLimit[j.idx_q], self.model.upperPositionLimit[j.idx_q]
            if np.isfinite(la) and np.isfinite(lb) and lb > la and not la - 1e-9 <= v <= lb + 1e-9:
                notes.append(f"fixed joint {j.name} = {v} lies outside its URDF limits [{la}, {lb}]")
        return notes
