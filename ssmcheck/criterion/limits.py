"""Allowed speed against distance for one body region and a reflected mass (the paper's Fig. 1).

SSM: v <= d / T_s. PFL: v <= C sqrt(m_R^-1 + m_H^-1). Combined: v <= d / T_s + C sqrt(m_R^-1 + m_H^-1).
rule_curve: the same under any rule with its distance budget (Fig. 1 extended). Plotting is in
ssmcheck.report.limits_plot.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .regions import BodyRegion, region_constant, region_inverse_mass
from .rules import RuleParams


@dataclass(frozen=True)
class LimitCurves:
    """Allowed speeds [m/s] at distances [m] for one region, reflected mass [kg] and T_s [s]."""

    region: str
    reflected_mass: float
    stopping_time: float
    contact: str
    distance: NDArray[np.float64]
    ssm: NDArray[np.float64]
    pfl: NDArray[np.float64]
    combined: NDArray[np.float64]

    @property
    def pfl_speed(self) -> float:
        """The PFL limit [m/s] (independent of distance)."""
        return float(self.pfl[0])

    @property
    def crossover_distance(self) -> float:
        """Distance [m] below which PFL allows more than SSM: d = T_s * v_PFL."""
        return self.stopping_time * self.pfl_speed


def limit_curves(
    region: BodyRegion,
    reflected_mass: float,
    stopping_time: float,
    *,
    contact: str = "quasi-static",
    force_scale: float = 1.0,
    distances: Sequence[float] | NDArray[np.float64] | None = None,
) -> LimitCurves:
    """Compute the three curves; reflected_mass m_R [kg] > 0, stopping_time T_s [s] > 0."""
    if not reflected_mass > 0:
        raise ValueError("reflected mass must be > 0 [kg]")
    if not stopping_time > 0:
        raise ValueError("stopping time must be > 0 [s]")
    d = np.linspace(0.0, 0.5, 11) if distances is None else np.asarray(distances, dtype=float)
    c = region_constant(region, contact, force_scale)
    pfl = c * np.sqrt(1.0 / reflected_mass + region_inverse_mass(region, contact))
    ssm = d / stopping_time
    return LimitCurves(
        region.name, reflected_mass, stopping_time, contact, d, ssm, np.full_like(d, pfl), ssm + pfl
    )


@dataclass(frozen=True)
class RuleCurve:
    """Allowed approach speed [m/s] against the raw distance d [m] under one rule and budget.

    budget_near / budget_far: d - d_eff [m] where d <= split / beyond (split inf: no split);
    ssm, pfl: the two terms of allowed = ssm + pfl at each distance.
    """

    tag: str
    distance: NDArray[np.float64]
    ssm: NDArray[np.float64]
    pfl: NDArray[np.float64]
    budget_near: float
    budget_far: float
    split: float
    ssm_time: float

    @property
    def allowed(self) -> NDArray[np.float64]:
        """ssm + pfl [m/s]."""
        return self.ssm + self.pfl


def rule_curve(
    region: BodyRegion,
    reflected_mass: float,
    rule: RuleParams,
    distances: Sequence[float] | NDArray[np.float64],
    *,
    radius: float = 0.0,
    cloud_age: float = 0.0,
    contact: str = "quasi-static",
    force_scale: float = 1.0,
) -> RuleCurve:
    """allowed(d) = max(d - b(d), 0) / T_ssm + C sqrt(m_R^-1 + m_H^-1) (no PFL for iso15066-ssm),
    b(d) the distance budget (CONTRACT §4) for a segment of the given radius [m]."""
    if not reflected_mass > 0:
        raise ValueError("reflected mass must be > 0 [kg]")
    d = np.asarray(distances, dtype=float)
    near = rule.budget(radius, cloud_age, True)
    far = rule.budget(radius, cloud_age, False)
    split = rule.split_distance if rule.piecewise else math.inf
    b = np.where(d <= split, near, far)
    ssm = np.maximum(d - b, 0.0) / rule.ssm_time
    c = region_constant(region, contact, force_scale) if rule.has_pfl else 0.0
    pfl = np.full_like(d, c * math.sqrt(1.0 / reflected_mass + region_inverse_mass(region, contact)))
    return RuleCurve(rule.definition.tag, d, ssm, pfl, near, far, split, rule.ssm_time)
