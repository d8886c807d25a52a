"""Allowed speed against distance for one body region and a reflected mass (the paper's Fig. 1).

SSM: v <= d / T_s. PFL: v <= C sqrt(m_R^-1 + m_H^-1). Combined: v <= d / T_s + C sqrt(m_R^-1 + m_H^-1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .regions import BodyRegion, region_constant, region_inverse_mass


@dataclass(frozen=True)
class LimitCurves:
    """Allowed speeds [m/s] at distances [m] for one region, reflected mass [kg] and T_s [s]."""

    region: str
    reflected_mass: float
    stopping_time: float
    contact: str
    distance: np.ndarray
    ssm: np.ndarray
    pfl: np.ndarray
    combined: np.ndarray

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
    distances: np.ndarray | None = None,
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


def plot_curves(curves: LimitCurves, path: str) -> None:
    """Write the Fig. 1-style plot (PNG or SVG by suffix)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = np.linspace(0.0, max(float(curves.distance.max()), 0.05), 201)
    ssm = d / curves.stopping_time
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=120)
    ax.plot(d, ssm, color="tab:red", label="SSM  d / T_s")
    # quasi-static contact: m_H^-1 does not enter (criterion.regions.region_inverse_mass)
    pfl = "C sqrt(m_R^-1 + m_H^-1)" if curves.contact == "transient" else "C sqrt(m_R^-1)"
    ax.plot(d, np.full_like(d, curves.pfl_speed), color="tab:blue", label=f"PFL  {pfl}")
    ax.plot(d, ssm + curves.pfl_speed, "k--", label="combined (Lucci et al. 2020)")
    ax.axvline(curves.crossover_distance, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel("separating distance d [m]")
    ax.set_ylabel("allowed approach speed [m/s]")
    ax.set_title(
        f"{curves.region}, m_R = {curves.reflected_mass:g} kg, T_s = {curves.stopping_time:g} s, "
        f"{curves.contact}"
    )
    ax.set_xlim(0, d.max())
    ax.set_ylim(0, None)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(path, metadata={"Software": None} if str(path).endswith(".png") else None)
    plt.close(fig)
