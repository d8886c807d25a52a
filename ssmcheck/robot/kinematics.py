"""Batch kinematics and joint-space inertia on pinocchio, with one reused Data.

Per configuration only two pinocchio calls run in the Python loop (computeJointJacobians and
crba, plus one updateFramePlacement per frame); everything else (point Jacobians of the frames, reduction to
the moving joints, Cholesky inversion) is numpy over the whole batch.

Point Jacobians: pinocchio's data.J (WORLD convention) holds per joint column the spatial
velocity (v_O, w) of the body point at the world origin, so the velocity of a point p attached to
a frame's body is v_O + w x p: J_p = J_v - [p]_x J_w on the joint columns supporting that body.
That is the linear part of the LOCAL_WORLD_ALIGNED frame Jacobian (tested against pinocchio's
getFrameJacobian and against finite differences).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import ModelError
from .coords import JointCoordinates
from .frame_ids import frame_id

CHUNK = 512  # configurations per numpy batch (bounds the memory of (N, F, 3, nv) temporaries)


@dataclass(frozen=True)
class BaseTransform:
    """Pose of base_frame in pinocchio's world: rotation R (3, 3), origin p (3,) [m]."""

    R: np.ndarray
    p: np.ndarray

    @property
    def identity(self) -> bool:
        return bool(np.array_equal(self.R, np.eye(3)) and not np.any(self.p))


class Evaluator:
    """Positions, point Jacobians and B^-1 of a fixed list of frames, for batches of q."""

    def __init__(
        self,
        model: pin.Model,
        coords: JointCoordinates,
        frames: list[str],
        armature: np.ndarray,
        base: BaseTransform,
        file: str | None,
    ) -> None:
        self.model, self.coords, self.file = model, coords, file
        self.data = model.createData()
        self.frame_names = list(frames)
        self.frame_ids = [frame_id(model, f, file) for f in frames]
        self.index = {f: i for i, f in enumerate(frames)}
        mask = np.zeros((len(frames), model.nv))
        for i, fid in enumerate(self.frame_ids):
            joint = model.frames[fid].parentJoint
            for s in model.supports[joint]:
                if s > 0:
                    jm = model.joints[s]
                    mask[i, jm.idx_v : jm.idx_v + jm.nv] = 1.0
        self.mask = mask
        self.armature = np.diag(np.asarray(armature, dtype=float))
        self.base = base
        self._base_identity = base.identity
        self._triu = np.triu(np.ones((model.nv, model.nv), dtype=bool))

    def raw(self, Qfull: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pinocchio pass: frame positions (N, F, 3), data.J (N, 6, nv), upper crba (N, nv, nv)."""
        m, d = self.model, self.data
        N, F = Qfull.shape[0], len(self.frame_ids)
        P = np.empty((N, F, 3))
        J = np.empty((N, 6, m.nv))
        B = np.empty((N, m.nv, m.nv))
        ids = list(enumerate(self.frame_ids))
        cjj, crba, place = pin.computeJointJacobians, pin.crba, pin.updateFramePlacement
        shape_j, shape_b = (6, m.nv), (m.nv, m.nv)
        for i in range(N):
            q = Qfull[i]
            J[i] = cjj(m, d, q).reshape(shape_j)
            Pi = P[i]
            for k, fid in ids:
                Pi[k] = place(m, d, fid).translation
            B[i] = crba(m, d, q).reshape(shape_b)
        return P, J, B

    def evaluate(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For Q (N, n): positions (N, F, 3) [m], Jacobians (N, F, 3, n), B^-1 (N, n, n).

        Everything is expressed in base_frame. B = G^T sym(crba) G + diag(armature).
        """
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        outs = [self._evaluate_chunk(Q[s : s + CHUNK]) for s in range(0, Q.shape[0], CHUNK)]
        if len(outs) == 1:
            return outs[0]
        return tuple(np.concatenate(parts) for parts in zip(*outs))  # type: ignore[return-value]

    def _evaluate_chunk(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        P, Jw, Bu = self.raw(self.coords.full_configurations(Q))
        Jp = self._point_jacobians(P, Jw) @ self.coords.G  # (N, F, 3, n)
        B = np.where(self._triu, Bu, np.swapaxes(Bu, 1, 2))
        G = self.coords.G
        Br = G.T @ B @ G + self.armature
        Binv = self._inverse(0.5 * (Br + np.swapaxes(Br, 1, 2)), Q)
        if not self._base_identity:
            R, p = self.base.R, self.base.p
            P = (P - p) @ R
            Jp = np.einsum("ji,nfjk->nfik", R, Jp)
        return P, Jp, Binv

    def _point_jacobians(self, P: np.ndarray, Jw: np.ndarray) -> np.ndarray:
        """J_p = mask * (J_v + J_w x p) for every frame point: (N, F, 3, nv)."""
        Jv, Jang = Jw[:, None, :3, :], Jw[:, None, 3:, :]  # (N, 1, 3, nv)
        p = P[:, :, :, None]  # (N, F, 3, 1)
        cross = np.stack(
            [
                Jang[:, :, 1] * p[:, :, 2] - Jang[:, :, 2] * p[:, :, 1],
                Jang[:, :, 2] * p[:, :, 0] - Jang[:, :, 0] * p[:, :, 2],
                Jang[:, :, 0] * p[:, :, 1] - Jang[:, :, 1] * p[:, :, 0],
            ],
            axis=2,
        )  # w x p: (N, F, 3, nv)
        return (Jv + cross) * self.mask[None, :, None, :]

    def _inverse(self, B: np.ndarray, Q: np.ndarray) -> np.ndarray:
        """B^-1 through a Cholesky factor, batched; ModelError when B is not positive definite."""
        try:
            L = np.linalg.cholesky(B)
        except np.linalg.LinAlgError:
            bad = next(i for i in range(B.shape[0]) if not _is_pd(B[i]))
            joints = ", ".join(self.coords.names[k] for k in _massless_directions(B[bad]))
            raise ModelError(
                "joint-space inertia B(q) is not positive definite at q = "
                f"{np.array2string(Q[bad], precision=4)}: joint(s) {joints} move no mass "
                "(give the links they move <inertial> parameters in the URDF, or hold the "
                "joints in fixed_joints)",
                file=self.file,
            ) from None
        Linv = np.linalg.inv(L)
        Binv = np.swapaxes(Linv, 1, 2) @ Linv
        return 0.5 * (Binv + np.swapaxes(Binv, 1, 2))


def _massless_directions(B: np.ndarray) -> list[int]:
    """Joint indices that dominate B's least-inertia direction (its null space when singular)."""
    scale = max(float(np.max(np.abs(np.diag(B)), initial=0.0)), 1e-300)
    zero = [k for k in range(B.shape[0]) if B[k, k] <= 1e-12 * scale]
    if zero:
        return zero
    _, vectors = np.linalg.eigh(B)
    v = np.abs(vectors[:, 0])
    return [k for k in range(B.shape[0]) if v[k] >= 0.3 * v.max()]


def _is_pd(B: np.ndarray) -> bool:
    try:
        np.linalg.cholesky(B)
        return True
    except np.linalg.LinAlgError:
        return False
