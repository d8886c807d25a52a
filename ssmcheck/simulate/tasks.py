"""Robot tasks: smooth, periodic joint-space paths (periodic cubic splines through waypoints).

The path is parametrised by sigma, the *nominal time* [s]: q(sigma) is the position and
q'(sigma) the nominal joint velocity [rad/s] at full speed. A controller that scales the
speed by delta advances sigma at the rate delta, so slower means the task takes longer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

# Waypoints found by damped least-squares IK of the tool point (panda_hand_tcp / tool0) at
# pick (0.25, 0.45, 0.15), via (0.45, 0.25, 0.45), hand-over (0.62, -0.05, 0.28) and
# place (0.35, -0.40, 0.35) [m] in the base frame: the hand-over point lies in the shared
# workspace, toward the operator standing at x ~ 1 m.
_PANDA = (
    "panda_joint1",
    "panda_joint2",
    "panda_joint3",
    "panda_joint4",
    "panda_joint5",
    "panda_joint6",
    "panda_joint7",
)
_PANDA_WAYPOINTS = [
    [0.538, 0.309, 0.473, -2.174, 0.101, 2.227, 0.8],
    [0.237, -0.289, 0.244, -2.119, 0.069, 2.051, 0.8],
    [-0.042, 0.204, -0.038, -1.964, -0.007, 2.292, 0.8],
    [-0.408, -0.108, -0.417, -2.141, -0.11, 2.102, 0.8],
]
_UR5 = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
_UR5_WAYPOINTS = [
    [0.833, -1.231, 1.825, -1.587, -1.467, 0.0],
    [0.29, -1.549, 1.525, -1.633, -1.547, 0.0],
    [-0.251, -1.196, 1.477, -1.695, -1.616, 0.0],
    [-1.03, -1.445, 1.62, -1.616, -1.753, 0.0],
]
#: nominal durations of the four legs pick->via->hand-over->place->pick [s]
_LEGS = (0.55, 0.55, 0.55, 0.85)


@dataclass(frozen=True)
class Task:
    """A periodic joint path. joint_names: the task's joints; period: nominal cycle [s]."""

    robot: str
    joint_names: tuple[str, ...]
    spline: CubicSpline
    period: float

    def position(self, sigma: float) -> np.ndarray:
        """q(sigma) [rad]."""
        return self.spline(sigma % self.period)

    def velocity(self, sigma: float) -> np.ndarray:
        """Nominal joint velocity dq/dsigma at full speed [rad/s]."""
        return self.spline(sigma % self.period, 1)


def make_task(robot: str) -> Task:
    """The pick / hand-over / place task of `robot` ("panda" or "ur5")."""
    names, wps = {"panda": (_PANDA, _PANDA_WAYPOINTS), "ur5": (_UR5, _UR5_WAYPOINTS)}[robot]
    knots = np.concatenate([[0.0], np.cumsum(_LEGS)])
    values = np.array(wps + [wps[0]], dtype=float)
    spline = CubicSpline(knots, values, axis=0, bc_type="periodic")
    return Task(robot=robot, joint_names=names, spline=spline, period=float(knots[-1]))


def held_value(name: str) -> float:
    """Value for a model joint the task does not drive (e.g. Panda fingers half open) [rad or m]."""
    return 0.02 if "finger" in name else 0.0
