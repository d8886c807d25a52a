"""The allowed-speed figures of `ssmcheck limits`: the paper's Fig. 1 and its per-rule extension.

Moved out of ssmcheck.criterion (which stays free of plotting); it takes the criterion's curve
values as arguments and imports nothing from above it. Agg backend, no pyplot state
kept between calls; PNG metadata carries no software version, so bytes repeat.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # types only: report sits below criterion in the layering
    from ..criterion.limits import LimitCurves, RuleCurve

COLOURS = {"lucci2020@1": "black", "iso15066-ssm@1": "tab:red", "iso15066-combined@1": "tab:purple"}


def _save(fig: object, path: str | Path) -> None:
    import matplotlib.pyplot as plt

    text = str(path)
    fig.savefig(text, metadata={"Software": None} if text.endswith(".png") else None)  # type: ignore[attr-defined]
    plt.close(fig)  # type: ignore[arg-type]


def plot_curves(curves: LimitCurves, path: str | Path) -> None:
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
    _save(fig, path)


def plot_rule_curves(curves: Sequence[RuleCurve], title: str, path: str | Path) -> None:
    """Allowed speed against the raw distance for each rule; the budget of each is marked (where
    d_eff = 0, and the ISO 13855 split at 0.5 m). PNG or SVG by suffix."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.2, 4.6), dpi=120)
    top = 0.0
    for c in curves:
        colour = COLOURS.get(c.tag, "tab:green")
        ax.plot(c.distance, c.allowed, color=colour, label=f"{c.tag} (T_ssm = {c.ssm_time:g} s)")
        top = max(top, float(np.max(c.allowed)) if c.allowed.size else 0.0)
        # d_eff = 0 where it lies on its own side of the split (near: d <= split)
        for b in {c.budget_near, c.budget_far}:
            if (b <= c.split) == (b == c.budget_near) or not math.isfinite(c.split):
                ax.axvline(b, color=colour, lw=0.8, ls=":")
    if any(math.isfinite(c.split) for c in curves):
        ax.axvline(0.5, color="0.5", lw=0.8, ls="--", label="ISO 13855 split d = 0.5 m")
    ax.set_xlabel("separating distance d [m] (raw, before the budget)")
    ax.set_ylabel("allowed approach speed [m/s]")
    ax.set_title(title)
    ax.set_xlim(0, float(max(c.distance.max() for c in curves)) if curves else 1.0)
    ax.set_ylim(0, top * 1.05 if top > 0 else 1.0)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize="small", title="dotted: d_eff = 0", title_fontsize="small")
    fig.tight_layout()
    _save(fig, path)
