"""A time-of-flight depth camera (Kinect v2 class: 512x424, 70.6 x 60 deg) that ray-casts
the operator's capsules, one ray per pixel, with occlusion by the robot's table, depth noise
and pixel dropout. Vectorised over pixels and capsules.

Camera frame ("camera"): ROS optical convention, z forward, x right, y down [m].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .human import Capsules


@dataclass(frozen=True)
class Table:
    """An occluding horizontal table top at height z [m] over x, y ranges [m] (base frame)."""

    z: float
    x: tuple[float, float]
    y: tuple[float, float]


@dataclass(frozen=True)
class DepthCamera:
    """Pinhole camera posed in the base frame.

    position (3,) [m]; rotation (3, 3): columns = camera axes in the base frame; width,
    height [px]; fov_x, fov_y [deg]; noise: depth sigma = noise_a + noise_b z^2 [m];
    dropout: fraction of valid pixels lost; max_range [m]; decimation: keep every n-th
    pixel in each direction (density / n^2).
    """

    position: np.ndarray
    rotation: np.ndarray
    width: int = 512
    height: int = 424
    fov_x: float = 70.6
    fov_y: float = 60.0
    noise_a: float = 0.0015
    noise_b: float = 0.0015
    dropout: float = 0.02
    max_range: float = 4.5
    decimation: int = 1

    def margin(self, depth: np.ndarray) -> np.ndarray:
        """Per point at `depth` (P,) [m]: 3 sigma of depth noise + the pixel spacing (after
        decimation) + half the millimetre quantisation [m]: how much nearer a surface can show
        in another frame than the nearest point sampled in this one."""
        pixel = 2.0 * np.tan(np.radians(self.fov_x / 2)) / self.width * self.decimation
        return 3.0 * (self.noise_a + self.noise_b * depth**2) + pixel * depth + 5e-4

    @staticmethod
    def looking_at(position, target, **kw) -> DepthCamera:
        """A camera at `position` whose optical axis points at `target` (base frame, z up)."""
        position, target = np.asarray(position, float), np.asarray(target, float)
        z = target - position
        z /= np.linalg.norm(z)
        x = np.cross(z, [0.0, 0.0, 1.0])
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        return DepthCamera(position=position, rotation=np.column_stack([x, y, z]), **kw)

    @property
    def focal(self) -> tuple[float, float]:
        """fx, fy [px] at full resolution."""
        return (
            self.width / 2 / np.tan(np.radians(self.fov_x / 2)),
            self.height / 2 / np.tan(np.radians(self.fov_y / 2)),
        )

    def quaternion_xyzw(self) -> np.ndarray:
        """Orientation of the camera frame in the base frame, (x, y, z, w)."""
        m = self.rotation
        w = np.sqrt(max(1e-12, 1.0 + m[0, 0] + m[1, 1] + m[2, 2])) / 2.0
        q = np.array(
            [(m[2, 1] - m[1, 2]) / (4 * w), (m[0, 2] - m[2, 0]) / (4 * w), (m[1, 0] - m[0, 1]) / (4 * w), w]
        )
        return q / np.linalg.norm(q)

    def capture(
        self, caps: Capsules, rng: np.random.Generator, table: Table | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """One frame: (points (P, 3) in the camera frame [m], label ids (P,) uint8)."""
        rays = self._rays(caps)
        if rays is None:
            return np.zeros((0, 3)), np.zeros(0, np.uint8)
        dirs_cam = rays
        dirs = dirs_cam @ self.rotation.T  # base frame, unit length
        t, k = _cast(self.position, dirs, caps)
        hit = np.isfinite(t) & (t < self.max_range)
        if table is not None:
            hit &= ~_occluded(self.position, dirs, t, table)
        hit &= rng.random(len(t)) >= self.dropout
        t, k, dirs, dirs_cam = t[hit], k[hit], dirs[hit], dirs_cam[hit]
        label = _labels(self.position + t[:, None] * dirs, k, caps)
        depth = t * dirs_cam[:, 2]
        depth = depth + rng.normal(0.0, 1.0, len(depth)) * (self.noise_a + self.noise_b * depth**2)
        depth = np.round(depth, 3)  # millimetre depth, as ToF cameras report
        pts = dirs_cam * (depth / dirs_cam[:, 2])[:, None]
        return pts, label.astype(np.uint8)

    def _rays(self, caps: Capsules) -> np.ndarray | None:
        """Unit ray directions (camera frame) of the pixels that may see a capsule."""
        fx, fy = self.focal
        cx, cy = self.width / 2, self.height / 2
        ends = np.concatenate([caps.a, caps.b]) - self.position
        rad = np.concatenate([caps.radius, caps.radius])
        cam = ends @ self.rotation
        front = cam[:, 2] > 0.05
        if not front.any():
            return None
        cam, rad = cam[front], rad[front]
        u, v = fx * cam[:, 0] / cam[:, 2] + cx, fy * cam[:, 1] / cam[:, 2] + cy
        mu, mv = fx * rad / cam[:, 2] + 2, fy * rad / cam[:, 2] + 2
        u0, u1 = max(0, int(np.min(u - mu))), min(self.width, int(np.ceil(np.max(u + mu))))
        v0, v1 = max(0, int(np.min(v - mv))), min(self.height, int(np.ceil(np.max(v + mv))))
        if u0 >= u1 or v0 >= v1:
            return None
        n = self.decimation
        uu, vv = np.meshgrid(np.arange(u0 - u0 % n, u1, n) + 0.5, np.arange(v0 - v0 % n, v1, n) + 0.5)
        d = np.stack([(uu.ravel() - cx) / fx, (vv.ravel() - cy) / fy, np.ones(uu.size)], axis=1)
        return d / np.linalg.norm(d, axis=1, keepdims=True)


def _cast(origin: np.ndarray, dirs: np.ndarray, caps: Capsules) -> tuple[np.ndarray, np.ndarray]:
    """Nearest ray-capsule hit: distance t (M,) [m] (inf for none) and capsule index (M,)."""
    ba = caps.b - caps.a  # (K, 3)
    oa = origin[None, :] - caps.a  # (K, 3)
    baba = np.einsum("kj,kj->k", ba, ba)
    bard = dirs @ ba.T  # (M, K)
    baoa = np.einsum("kj,kj->k", ba, oa)
    rdoa = dirs @ oa.T
    oaoa = np.einsum("kj,kj->k", oa, oa)
    r2 = caps.radius**2
    qa = baba - bard**2
    qb = baba * rdoa - baoa * bard
    qc = baba * oaoa - baoa**2 - r2 * baba
    h = qb**2 - qa * qc
    with np.errstate(invalid="ignore", divide="ignore"):
        t_body = (-qb - np.sqrt(h)) / qa
        y = baoa + t_body * bard
        body_ok = (h >= 0) & (qa > 1e-12) & (y > 0) & (y < baba) & (t_body > 0)
        # caps: the sphere at a when y <= 0, at b otherwise
        ob = origin[None, :] - caps.b
        rdob = dirs @ ob.T
        obob = np.einsum("kj,kj->k", ob, ob)
        use_a = y <= 0
        cb = np.where(use_a, rdoa, rdob)
        cc = np.where(use_a, oaoa, obob) - r2
        hs = cb**2 - cc
        t_cap = -cb - np.sqrt(hs)
        cap_ok = (hs >= 0) & (t_cap > 0)
    t = np.where(body_ok, t_body, np.where(cap_ok, t_cap, np.inf))
    k = np.argmin(t, axis=1)
    return t[np.arange(len(t)), k], k


def _occluded(origin: np.ndarray, dirs: np.ndarray, t: np.ndarray, table: Table) -> np.ndarray:
    """Rays that cross the table top before reaching their hit."""
    with np.errstate(divide="ignore", invalid="ignore"):
        tt = (table.z - origin[2]) / dirs[:, 2]
    p = origin[None, :] + tt[:, None] * dirs
    inside = (
        (p[:, 0] >= table.x[0]) & (p[:, 0] <= table.x[1]) & (p[:, 1] >= table.y[0]) & (p[:, 1] <= table.y[1])
    )
    return inside & (tt > 0) & (tt < t)


def _labels(points: np.ndarray, k: np.ndarray, caps: Capsules) -> np.ndarray:
    """Label per hit point; two-sided capsules label their front half with front_label."""
    a, ba = caps.a[k], caps.b[k] - caps.a[k]
    s = np.clip(np.einsum("ij,ij->i", points - a, ba) / np.einsum("ij,ij->i", ba, ba), 0.0, 1.0)
    normal = points - (a + s[:, None] * ba)
    front = normal @ caps.forward > 0.3 * caps.radius[k]
    fl = caps.front_label[k]
    return np.where((fl >= 0) & front, fl, caps.label[k])
