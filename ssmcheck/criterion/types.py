"""Inputs and outputs of the combined SSM+PFL engine (pure numpy, no pinocchio)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RobotState:
    """The robot quantities of one configuration q, for S segments and n joints.

    r_a, r_b: (S, 3) segment end positions in the base frame [m].
    J_a, J_b: (S, 3, n) positional Jacobians of those points, base-frame axes [m/rad or m/m].
    B_inv: (n, n) inverse joint-space inertia B(q)^-1, symmetric positive definite.
    """

    r_a: np.ndarray
    r_b: np.ndarray
    J_a: np.ndarray
    J_b: np.ndarray
    B_inv: np.ndarray

    @property
    def n_segments(self) -> int:
        return int(self.r_a.shape[0])


@dataclass(frozen=True)
class HumanPoints:
    """The human points of one cycle, P of them, in the base frame.

    points: (P, 3) [m]; C: (P,) region constant force_scale*F_max/sqrt(1000 k) [sqrt(N m)];
    mh_inv: (P,) human inverse effective mass [1/kg] (0 for quasi-static contact);
    region: (P,) int region index (into the cell's region_names()).
    """

    points: np.ndarray
    C: np.ndarray
    mh_inv: np.ndarray
    region: np.ndarray

    @property
    def n_points(self) -> int:
        return int(self.points.shape[0])


@dataclass(frozen=True)
class CycleEvaluation:
    """The engine's verdict on one cycle (CONTRACT §4).

    utilisation: max over segments, points and s of v/allowed (0 when nothing approaches;
    inf when allowed = 0 with v > 0). delta = min(1, 1/utilisation), exact, rounded down.
    margin: allowed - v at the binding pair [m/s] (nan when nothing approaches).
    segment, point: binding indices (-1 when nothing approaches); s_star in [0, 1] (nan).
    approach_speed, allowed_speed: v and allowed at the binding pair [m/s] (nan if none).
    min_distance: smallest point-segment distance [m] (inf without points).
    *_ssm / *_pfl: the same under SSM alone and PFL alone.
    close_range: the binding pair was checked as a close-range pair (d < d_min).
    n_fallback: pairs for which the exact path fell back to the bracketing method.
    """

    utilisation: float
    delta: float
    margin: float
    segment: int
    point: int
    s_star: float
    approach_speed: float
    allowed_speed: float
    min_distance: float
    utilisation_ssm: float
    delta_ssm: float
    utilisation_pfl: float
    delta_pfl: float
    close_range: bool = False
    n_fallback: int = 0
