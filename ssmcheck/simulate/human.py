"""A human operator: ISO/TS 15066 body regions as capsules on a kinematic skeleton.

The skeleton is posed from a few motion parameters (root position and heading, forward
lean, lateral sway, two hand targets, gait phase); the arms are solved by two-link inverse
kinematics. All lengths in [m], angles in [rad], in the robot base frame (z up); the floor
lies at ``floor_z``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Label ids written into the clouds, and the ISO/TS 15066 region each one denotes.
LABELS: dict[int, str] = {
    0: "skull_forehead",
    1: "face",
    2: "neck",
    3: "back_shoulders",
    4: "chest",
    5: "abdomen",
    6: "pelvis",
    7: "upper_arm",
    8: "lower_arm",
    9: "hand",
    10: "thigh",
    11: "lower_leg",
}
LABEL_OF = {name: i for i, name in LABELS.items()}

UPPER_ARM, FOREARM, HAND = 0.30, 0.27, 0.17  # segment lengths [m]


@dataclass(frozen=True)
class Pose:
    """Motion parameters of one instant.

    root: (x, y) of the pelvis on the floor [m]; heading: direction the operator faces [rad];
    lean: forward bend at the hips [rad]; sway: lateral pelvis shift [m]; hands: (2, 3) wrist
    targets (right, left) in the base frame [m], or None for arms hanging; gait: walking phase
    [rad] (None when standing).
    """

    root: tuple[float, float]
    heading: float
    lean: float = 0.0
    sway: float = 0.0
    hands: np.ndarray | None = None
    gait: float | None = None


@dataclass(frozen=True)
class Capsules:
    """K capsules: end points a, b (K, 3) [m], radii (K,) [m], label ids (K,).

    front_label: label id for points on the front side of a capsule (facing `forward`), -1
    when the capsule has one label; forward: (3,) unit vector the operator faces.
    """

    a: np.ndarray
    b: np.ndarray
    radius: np.ndarray
    label: np.ndarray
    front_label: np.ndarray
    forward: np.ndarray


def _rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rot_y(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def two_link_ik(shoulder: np.ndarray, target: np.ndarray, pole: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Elbow and wrist positions reaching `target` from `shoulder`; the elbow bends toward `pole`."""
    reach = target - shoulder
    dist = float(np.linalg.norm(reach))
    max_reach = 0.98 * (UPPER_ARM + FOREARM)
    if dist > max_reach:
        target = shoulder + reach * (max_reach / dist)
        reach, dist = target - shoulder, max_reach
    dist = max(dist, 0.05)
    axis = reach / dist
    along = (UPPER_ARM**2 - FOREARM**2 + dist**2) / (2.0 * dist)
    height = np.sqrt(max(UPPER_ARM**2 - along**2, 0.0))
    side = pole - axis * float(pole @ axis)
    side /= max(float(np.linalg.norm(side)), 1e-9)
    return shoulder + along * axis + height * side, target


def skeleton(pose: Pose, floor_z: float) -> Capsules:
    """The capsules of the operator in `pose` (upright height about 1.75 m)."""
    rz = _rot_z(pose.heading)
    fwd, left, up = rz[:, 0], rz[:, 1], np.array([0.0, 0.0, 1.0])
    hip_c = np.array([pose.root[0], pose.root[1], floor_z + 0.93]) + pose.sway * left
    upper = rz @ _rot_y(pose.lean)  # trunk frame: bent forward about the hip axis

    def trunk(x: float, y: float, z: float) -> np.ndarray:
        return hip_c + upper @ np.array([x, y, z])

    caps: list[tuple[np.ndarray, np.ndarray, float, int, int]] = []

    def add(a: np.ndarray, b: np.ndarray, r: float, label: str, front: str | None = None) -> None:
        caps.append((a, b, r, LABEL_OF[label], LABEL_OF[front] if front else -1))

    add(hip_c - 0.08 * left, hip_c + 0.08 * left, 0.12, "pelvis")
    add(trunk(0, 0, 0.12), trunk(0, 0, 0.27), 0.13, "back_shoulders", "abdomen")
    add(trunk(0, 0, 0.32), trunk(0, 0, 0.45), 0.15, "back_shoulders", "chest")
    shoulders = [trunk(0, -0.19, 0.50), trunk(0, 0.19, 0.50)]
    add(shoulders[0], shoulders[1], 0.06, "back_shoulders")
    add(trunk(0, 0, 0.52), trunk(0, 0, 0.62), 0.05, "neck")
    add(trunk(0.01, 0, 0.71), trunk(0.01, 0, 0.79), 0.10, "skull_forehead", "face")
    _arms(pose, shoulders, fwd, left, up, add)
    _legs(pose, hip_c, fwd, left, floor_z, add)
    a, b, r, lab, front = zip(*caps)
    return Capsules(np.array(a), np.array(b), np.array(r), np.array(lab), np.array(front), fwd)


def _arms(
    pose: Pose, shoulders: list[np.ndarray], fwd: np.ndarray, left: np.ndarray, up: np.ndarray, add
) -> None:
    swing = 0.25 * np.sin(pose.gait) if pose.gait is not None else 0.0
    for i, (shoulder, sign) in enumerate(zip(shoulders, (-1.0, 1.0))):
        if pose.hands is not None:
            target = np.asarray(pose.hands[i], dtype=float)
        else:  # hanging, swinging with the gait (opposite phase left/right)
            target = shoulder - 0.54 * up + (sign * swing) * fwd + 0.12 * fwd + 0.04 * sign * left
        pole = -up * 0.6 + sign * left * 0.5 - fwd * 0.3
        elbow, wrist = two_link_ik(shoulder, target, pole)
        direction = (wrist - elbow) / max(float(np.linalg.norm(wrist - elbow)), 1e-9)
        add(shoulder, elbow, 0.05, "upper_arm")
        add(elbow, wrist, 0.04, "lower_arm")
        add(wrist + 0.03 * direction, wrist + (HAND - 0.05) * direction, 0.04, "hand")


def _legs(pose: Pose, hip_c: np.ndarray, fwd: np.ndarray, left: np.ndarray, floor_z: float, add) -> None:
    for sign in (-1.0, 1.0):
        hip = hip_c + sign * 0.09 * left - np.array([0, 0, 0.05])
        if pose.gait is not None:
            phase = pose.gait if sign > 0 else pose.gait + np.pi
            thigh_ang, shin_ang = 0.35 * np.sin(phase), 0.35 * max(0.0, np.sin(phase + 1.2))
        else:
            thigh_ang, shin_ang = 0.0, 0.0
        knee = hip + 0.44 * (np.cos(thigh_ang) * np.array([0, 0, -1.0]) + np.sin(thigh_ang) * fwd)
        ang = thigh_ang - shin_ang
        ankle = knee + 0.42 * (np.cos(ang) * np.array([0, 0, -1.0]) + np.sin(ang) * fwd)
        ankle[2] = max(ankle[2], floor_z + 0.06)
        add(hip, knee, 0.075, "thigh")
        add(knee, ankle, 0.055, "lower_leg")
