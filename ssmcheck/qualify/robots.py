"""Closed-form robots of the validation suite: URDF text, cell configuration and hand formulas.

Planar arms of point masses on revolute joints about z (no rotational inertia), so that B(q),
the Jacobians and m_R^-1 have textbook closed forms, computed here with numpy alone (neither
pinocchio nor ssmcheck's engine): the ground truth the installed tool is compared with.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

#: ISO/TS 15066 Annex A (Table A.2 quasi-static F_max [N], Table A.3 k [N/mm], m_H [kg]),
#: typed in from the standard, not read from ssmcheck: the suite's own reference values.
ANNEX_A: Mapping[str, tuple[float, float, float]] = {
    "skull_forehead": (130, 150, 4.4),
    "face": (65, 75, 4.4),
    "neck": (150, 50, 1.2),
    "back_shoulders": (210, 35, 40),
    "chest": (140, 25, 40),
    "abdomen": (110, 10, 40),
    "pelvis": (180, 25, 40),
    "upper_arm": (150, 30, 3),
    "lower_arm": (160, 40, 2),
    "hand": (140, 75, 0.6),
    "thigh": (220, 50, 75),
    "lower_leg": (130, 60, 75),
}
NO_TRANSIENT = ("skull_forehead", "face")


def region_constant(region: str, *, force_scale: float = 1.0, transient: bool = False) -> tuple[float, float]:
    """(C [m/s kg^0.5], m_H^-1 [1/kg]) of a body region, by hand from Annex A."""
    f_max, k, m_h = ANNEX_A[region]
    if transient and region not in NO_TRANSIENT:
        f_max, inv_mh = 2 * f_max, 1 / m_h
    else:
        inv_mh = 0.0
    return force_scale * f_max / math.sqrt(1000 * k), inv_mh


@dataclass(frozen=True)
class PlanarArm:
    """n revolute joints about z in a plane; link i has length lengths[i] [m] and a point mass
    masses[i] [kg] at its far end. Frames: base, link1..linkn (joint frames), tip (end of last)."""

    lengths: tuple[float, ...]
    masses: tuple[float, ...]

    @property
    def joints(self) -> list[str]:
        return [f"j{i + 1}" for i in range(len(self.lengths))]

    @property
    def segments(self) -> list[tuple[str, str]]:
        frames = [f"link{i + 1}" for i in range(len(self.lengths))] + ["tip"]
        return list(zip(frames[:-1], frames[1:], strict=True))

    def urdf(self) -> str:
        """The URDF: point masses (zero rotational inertia) at each link's far end."""
        parts = ['<?xml version="1.0"?>', '<robot name="planar_arm">', '  <link name="base"/>']
        parent, offset = "base", 0.0
        for i, (length, mass) in enumerate(zip(self.lengths, self.masses, strict=True)):
            link = f"link{i + 1}"
            parts += [
                f'  <joint name="j{i + 1}" type="revolute"><parent link="{parent}"/><child link="{link}"/>',
                f'    <origin xyz="{offset!r} 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>',
                '    <limit lower="-3.0" upper="3.0" effort="100" velocity="10"/></joint>',
                f'  <link name="{link}"><inertial><origin xyz="{length!r} 0 0" rpy="0 0 0"/>'
                f'<mass value="{mass!r}"/>',
                '    <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>',
            ]
            parent, offset = link, length
        parts += [
            f'  <joint name="tip_joint" type="fixed"><parent link="{parent}"/><child link="tip"/>',
            f'    <origin xyz="{offset!r} 0 0" rpy="0 0 0"/></joint>',
            '  <link name="tip"/>',
            "</robot>",
        ]
        return "\n".join(parts) + "\n"

    # ------------------------------------------------------------------ hand kinematics

    def inertia(self, q: np.ndarray) -> np.ndarray:
        """B(q) [kg m^2] = sum over masses of m_i J_i^T J_i (J_i: Jacobian of mass i's position)."""
        n = len(self.lengths)
        b = np.zeros((n, n))
        for i, m in enumerate(self.masses):
            jac = self.point_jacobian(q, i, 1.0)
            b += m * jac.T @ jac
        return b

    def point(self, q: np.ndarray, seg: int, s: float) -> np.ndarray:
        """Position [m] (3,) of r_s on segment seg (link seg+1's length, from its joint)."""
        angles = np.cumsum(q)
        pos = np.zeros(3)
        for i in range(seg):
            pos[:2] += self.lengths[i] * np.array([math.cos(angles[i]), math.sin(angles[i])])
        pos[:2] += s * self.lengths[seg] * np.array([math.cos(angles[seg]), math.sin(angles[seg])])
        return pos

    def point_jacobian(self, q: np.ndarray, seg: int, s: float) -> np.ndarray:
        """d r_s / dq (3, n): joint j moves every point beyond it about its own axis."""
        n = len(self.lengths)
        r = self.point(q, seg, s)
        jac = np.zeros((3, n))
        for j in range(seg + 1):
            axis_at = self.point(q, j - 1, 1.0) if j > 0 else np.zeros(3)
            lever = r - axis_at
            jac[:, j] = [-lever[1], lever[0], 0.0]  # z x lever
        return jac


@dataclass(frozen=True)
class Ratio:
    """v/allowed of the combined bound, and of SSM and PFL alone, at one point (hand formulas)."""

    combined: float
    ssm: float
    pfl: float
    distance: float


@dataclass(frozen=True)
class HumanPoint:
    """A human point [m] with its region's C and m_H^-1 (from `region_constant`)."""

    p: np.ndarray
    c: float
    inv_mh: float


def sampled_utilisation(
    arm: PlanarArm,
    q: np.ndarray,
    qd: np.ndarray,
    points: Sequence[HumanPoint],
    *,
    t_s: float,
    d_min: float,
    samples: int = 20001,
) -> Ratio:
    """The maximum ratios over every segment, point and s on a grid (a lower bound of the exact
    maximum, within O(1/samples^2) of it); close-range pairs add pure PFL (CONTRACT §4).

    r_s and J_s are affine in s on a straight segment, so the grid is evaluated from both ends."""
    b_inv = np.linalg.inv(arm.inertia(q))
    s = np.linspace(0.0, 1.0, samples)[:, None]
    combined = ssm = pfl = 0.0
    dist = math.inf
    for seg in range(len(arm.lengths)):
        r0, r1 = arm.point(q, seg, 0.0), arm.point(q, seg, 1.0)
        j0, j1 = arm.point_jacobian(q, seg, 0.0), arm.point_jacobian(q, seg, 1.0)
        r = r0 + s * (r1 - r0)  # (samples, 3)
        jac = j0[None] + s[:, :, None] * (j1 - j0)[None]  # (samples, 3, n)
        vel = jac @ qd  # (samples, 3)
        speed = np.linalg.norm(vel, axis=1)
        for hp in points:
            diff = hp.p - r
            d = np.linalg.norm(diff, axis=1)
            n = diff / d[:, None]
            v = np.einsum("ij,ij->i", n, vel)
            m_n = np.einsum("ij,ijk,kl,iml,im->i", n, jac, b_inv, jac, n)
            with np.errstate(divide="ignore", invalid="ignore"):
                u = vel / speed[:, None]
                m_u = np.einsum("ij,ijk,kl,iml,im->i", u, jac, b_inv, jac, u)
                ratio_pfl = np.where(speed > 0, speed / (hp.c * np.sqrt(m_u + hp.inv_mh)), 0.0)
            approach = v > 0
            ratio = np.where(approach, v / (d / t_s + hp.c * np.sqrt(m_n + hp.inv_mh)), 0.0)
            ratio_ssm = np.where(approach, v * t_s / d, 0.0)
            close = float(ratio_pfl.max()) if d.min() < d_min else 0.0
            combined = max(combined, close, float(ratio.max()))
            ssm = max(ssm, float(ratio_ssm.max()))
            pfl = max(pfl, float(ratio_pfl.max()))
            dist = min(dist, float(d.min()))
    return Ratio(combined, ssm, pfl, dist)


def cell_toml(
    *,
    urdf: str,
    segments: Sequence[tuple[str, str]],
    labels: Mapping[int, str],
    tool_frame: str = "tip",
    stopping_time: float = 0.25,
    d_min: float = 0.05,
    contact: str = "quasi-static",
    command: bool = True,
    extra_safety: str = "",
    extra: str = "",
) -> str:
    """A cell configuration for a PlanarArm log written by rosgen (topics of rosgen)."""
    segs = ", ".join(f'["{a}", "{b}"]' for a, b in segments)
    lines = [
        "[robot]",
        f'urdf = "{urdf}"',
        'base_frame = "base"',
        f"segments = [{segs}]",
        f'tool_frame = "{tool_frame}"',
        "",
        "[topics]",
        'joint_states = "/joint_states"',
        'human_cloud = "/human/points"',
    ]
    if command:
        lines.append('joint_command = "/joint_command"')
    lines += [
        "",
        "[safety]",
        f"stopping_time = {stopping_time!r}",
        f"d_min = {d_min!r}",
        f'contact = "{contact}"',
        extra_safety,
        "",
        "[labels]",
        *[f'{k} = "{v}"' for k, v in labels.items()],
        extra,
    ]
    return "\n".join(lines) + "\n"
