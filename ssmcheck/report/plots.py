"""Figures of the compliance report (matplotlib, Agg backend, PNG bytes, deterministic).

No pyplot state is used: each figure is a `matplotlib.figure.Figure` rendered by Agg. Text
from the log (segment and region names) is drawn with mathtext disabled, so a `$` in a name is
plain text. PNG metadata carries no software version or time, so bytes repeat.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ..audit.result import UnverifiableInterval, ViolationInterval  # noqa: E402
from ..criterion.rules import RuleParams  # noqa: E402

DPI = 110
RC: Any = {  # matplotlib types rc keys as Literals
    "text.parse_math": False,
    "text.usetex": False,
    "svg.hashsalt": "ssmcheck",
    "font.family": "DejaVu Sans",
    "font.size": 9,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
}
COLOURS = {
    "ok": "#3b6ea8",
    "violation": "#c62828",
    "unverifiable": "#9e9e9e",
    "ssm": "#2e7d32",
    "pfl": "#ef6c00",
    "combined": "#3949ab",
}
MAX_BARS = 12


def _png(fig: Figure) -> bytes:
    buf = io.BytesIO()
    FigureCanvasAgg(fig)
    fig.savefig(buf, format="png", dpi=DPI, metadata={"Software": None})
    return buf.getvalue()


def _figure(width: float, height: float, rows: int = 1, cols: int = 1, **kw: Any) -> tuple[Figure, Any]:
    fig = Figure(figsize=(width, height), layout="constrained")
    axes = fig.subplots(rows, cols, **kw)
    return fig, axes


def _col(df: pd.DataFrame, name: str) -> np.ndarray:
    return df[name].to_numpy(dtype=float) if name in df else np.full(len(df), np.nan)


def _shade(
    ax: Any, violations: Sequence[ViolationInterval], unverifiable: Sequence[UnverifiableInterval], pad: float
) -> None:
    """Violation intervals in red, unverifiable stretches hatched grey."""
    for i, v in enumerate(violations):
        ax.axvspan(
            v.start_t - pad,
            v.end_t + pad,
            color=COLOURS["violation"],
            alpha=0.18,
            lw=0,
            label="violation interval" if i == 0 else None,
        )
    for i, u in enumerate(unverifiable):
        ax.axvspan(
            u.start_t,
            max(u.end_t, u.start_t + pad),
            facecolor="none",
            edgecolor=COLOURS["unverifiable"],
            hatch="///",
            lw=0,
            label="not verifiable" if i == 0 else None,
        )


def timeline(
    df: pd.DataFrame, violations: Sequence[ViolationInterval], unverifiable: Sequence[UnverifiableInterval]
) -> bytes:
    """Utilisation (combined, measured) and minimum distance over time [s]."""
    with matplotlib.rc_context(RC):
        fig, (ax_u, ax_d) = _figure(9.0, 5.2, 2, 1, sharex=True)
        t, u = _col(df, "t"), _col(df, "utilisation")
        pad = float(np.nanmedian(np.diff(t))) / 2 if len(t) > 1 and np.isfinite(t).sum() > 1 else 0.01
        finite = u[np.isfinite(u)]
        top = max(1.25, float(finite.max()) * 1.08) if finite.size else 1.25
        _shade(ax_u, violations, unverifiable, pad)
        ax_u.plot(
            t,
            np.where(np.isinf(u), np.nan, u),
            color=COLOURS["combined"],
            lw=1,
            label="utilisation (checked velocity)",
        )
        um = _col(df, "utilisation_measured")
        if np.isfinite(um).any():
            ax_u.plot(
                t,
                np.where(np.isinf(um), np.nan, um),
                color=COLOURS["pfl"],
                lw=0.8,
                ls="--",
                label="utilisation (measured velocity)",
            )
        if np.isinf(u).any():
            ax_u.plot(
                t[np.isinf(u)],
                np.full(int(np.isinf(u).sum()), top * 0.97),
                "v",
                color=COLOURS["violation"],
                ms=5,
                label="infinite (allowed speed 0)",
            )
        ax_u.axhline(1.0, color=COLOURS["violation"], lw=1, ls=":", label="bound (1)")
        ax_u.set_ylim(0, top)
        ax_u.set_ylabel("utilisation v/allowed [-]")
        ax_u.legend(loc="lower left", bbox_to_anchor=(0, 1.01), fontsize=7, ncol=3, frameon=False)
        _shade(ax_d, violations, unverifiable, pad)
        ax_d.plot(t, _col(df, "min_distance"), color="#455a64", lw=1, label="minimum distance")
        ax_d.set_ylabel("minimum distance [m]")
        ax_d.set_xlabel("time since the first message [s]")
        ax_d.set_ylim(bottom=0)
        return _png(fig)


#: The PFL term as computed, by contact model (quasi-static: m_H^-1 does not enter).
PFL_FORMULA = {"quasi-static": "C·√(m_R⁻¹)", "transient": "C·√(m_R⁻¹+m_H⁻¹)"}


def pfl_term(df: pd.DataFrame, stopping_time: float) -> tuple[float | None, str]:
    """The PFL allowance C sqrt(m_R^-1 + m_H^-1) [m/s] for drawing Fig. 1, and its origin.

    Taken at the checked cycle with the largest finite utilisation and a positive allowed
    speed: from a `pfl_speed` column when the audit provides one, otherwise estimated there
    as allowed_speed - d/T_s with d the binding (or, without that column, minimum) distance.
    """
    if not len(df) or "status" not in df:
        return None, ""
    u, allowed = _col(df, "utilisation"), _col(df, "allowed_speed")
    usable = df["status"].isin(["ok", "violation"]).to_numpy() & np.isfinite(u) & (allowed > 0)
    if not usable.any():
        return None, ""
    i = int(np.argmax(np.where(usable, u, -np.inf)))
    row = df.iloc[i]
    where = f"at the cycle of largest finite utilisation, t = {float(row['t']):.4g} s"
    if "pfl_speed" in df and np.isfinite(float(row["pfl_speed"])):
        return float(row["pfl_speed"]), where
    d = float(row["binding_distance"] if "binding_distance" in df else row["min_distance"])
    if not np.isfinite(d):
        return None, ""
    return max(float(allowed[i]) - d / stopping_time, 0.0), f"estimated as allowed − d/Tₛ {where}"


def speed_distance(
    df: pd.DataFrame, stopping_time: float, contact: str = "quasi-static", rule: RuleParams | None = None
) -> bytes:
    """Approach speed against distance at the binding pair, with the SSM, PFL, combined curves.

    contact: the configured contact model; it decides the PFL formula of the legend. rule: with
    a budget or an iso15066 rule the x axis is d_eff and the SSM curve the rule's SSM term.
    """
    if rule is not None and not rule.is_paper_default() and "d_eff" in df:
        return _speed_budget(df, rule, contact)
    with matplotlib.rc_context(RC):
        fig, ax = _figure(9.0, 4.6)
        xcol = "binding_distance" if "binding_distance" in df else "min_distance"
        x, v = _col(df, xcol), _col(df, "approach_speed")
        status = df["status"].astype(str).to_numpy() if "status" in df else np.array([""] * len(df))
        for name in ("ok", "violation"):
            m = (status == name) & np.isfinite(x) & np.isfinite(v)
            ax.plot(
                x[m],
                v[m],
                ".",
                ms=3 if name == "ok" else 5,
                color=COLOURS[name],
                alpha=0.6 if name == "ok" else 0.9,
                label=f"{name} cycles",
                ls="none",
            )
        finite_x = x[np.isfinite(x)]
        xmax = max(float(finite_x.max()) * 1.05, 0.1) if finite_x.size else 1.0
        grid = np.linspace(0, xmax, 200)
        ax.plot(grid, grid / stopping_time, color=COLOURS["ssm"], lw=1.5, label="SSM: d/Tₛ")
        term, origin = pfl_term(df, stopping_time)
        if term is not None:
            ax.plot(
                grid,
                np.full_like(grid, term),
                color=COLOURS["pfl"],
                lw=1.5,
                label=f"PFL: {PFL_FORMULA.get(contact, PFL_FORMULA['transient'])}\n= {term:.3g} m/s",
            )
            ax.plot(
                grid,
                grid / stopping_time + term,
                color=COLOURS["combined"],
                lw=2,
                label="combined: d/Tₛ + PFL",
            )
        finite_v = v[np.isfinite(v)]
        vmax = max(float(finite_v.max()) if finite_v.size else 0.0, (term or 0.0) * 1.5, 0.1)
        ax.set_ylim(min(0.0, float(finite_v.min()) if finite_v.size else 0.0), vmax * 1.1)
        ax.set_xlim(0, xmax)
        ax.set_xlabel(("binding" if xcol == "binding_distance" else "minimum") + " distance d [m]")
        ax.set_ylabel("approach speed at the binding pair [m/s]")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
        return _png(fig)


def _speed_budget(df: pd.DataFrame, rule: RuleParams, contact: str) -> bytes:
    """speed_distance on d_eff: SSM term max(d_eff, 0)/(T_r + k T_s) (d_eff/T_s for lucci2020)."""
    with matplotlib.rc_context(RC):
        fig, ax = _figure(9.0, 4.6)
        x, v = _col(df, "d_eff"), _col(df, "approach_speed")
        status = df["status"].astype(str).to_numpy() if "status" in df else np.array([""] * len(df))
        for name in ("ok", "violation"):
            m = (status == name) & np.isfinite(x) & np.isfinite(v)
            ax.plot(x[m], v[m], ".", ms=3 if name == "ok" else 5, color=COLOURS[name], label=f"{name} cycles")
        finite_x = x[np.isfinite(x)]
        xmin = min(float(finite_x.min()) * 1.05, 0.0) if finite_x.size else 0.0
        xmax = max(float(finite_x.max()) * 1.05, 0.1) if finite_x.size else 1.0
        grid = np.linspace(xmin, xmax, 300)
        lucci = rule.rule == "lucci2020"
        ssm = grid / rule.ssm_time if lucci else np.maximum(grid, 0.0) / rule.ssm_time
        label = "SSM: d_eff/Tₛ" if lucci else f"SSM: max(d_eff, 0)/(T_r + {rule.k:g} Tₛ)"
        ax.plot(grid, ssm, color=COLOURS["ssm"], lw=1.5, label=label)
        term = None
        if rule.has_pfl:
            pfl = _col(df, "v_pfl")
            u = _col(df, "utilisation")
            ok = np.isfinite(pfl) & np.isfinite(u)
            term = float(pfl[np.argmax(np.where(ok, u, -np.inf))]) if ok.any() else None
        if term is not None:
            formula = PFL_FORMULA.get(contact, PFL_FORMULA["transient"])
            ax.plot(
                grid,
                np.full_like(grid, term),
                color=COLOURS["pfl"],
                lw=1.5,
                label=f"PFL: {formula}\n= {term:.3g} m/s",
            )
            ax.plot(grid, ssm + term, color=COLOURS["combined"], lw=2, label="combined: SSM + PFL")
        finite_v = v[np.isfinite(v)]
        vmax = max(float(finite_v.max()) if finite_v.size else 0.0, (term or 0.0) * 1.5, 0.1)
        ax.set_ylim(min(0.0, float(finite_v.min()) if finite_v.size else 0.0), vmax * 1.1)
        ax.set_xlim(xmin, xmax)
        ax.set_xlabel(f"d_eff at the binding pair [m] (rule {rule.definition.tag}; d minus the budget)")
        ax.set_ylabel("approach speed at the binding pair [m/s]")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
        return _png(fig)


def breakdown_table(df: pd.DataFrame, by: str) -> pd.DataFrame:
    """Per binding `by` (body_region or segment): cycles, violations, max utilisation, min margin."""
    checked = df[df["status"].isin(["ok", "violation"])] if "status" in df else df
    keyed = checked[checked[by].fillna("").astype(str) != ""] if by in checked else checked.iloc[0:0]
    if keyed.empty:
        return pd.DataFrame(columns=["cycles", "violations", "max_utilisation", "min_margin"])
    g = keyed.groupby(keyed[by].astype(str), sort=True)
    out = pd.DataFrame(
        {
            "cycles": g.size(),
            "violations": g["status"].apply(lambda s: int((s == "violation").sum())),
            "max_utilisation": g["utilisation"].max(),
            "min_margin": g["margin"].min() if "margin" in keyed else np.nan,
        }
    )
    return out.sort_values(["max_utilisation", "cycles"], ascending=[False, False], kind="stable")


def _bars(ax: Any, table: pd.DataFrame, title: str) -> None:
    table = table.head(MAX_BARS).iloc[::-1]
    vals = table["max_utilisation"].to_numpy(dtype=float) if len(table) else np.array([])
    finite = vals[np.isfinite(vals)]
    cap = max(1.25, float(finite.max()) * 1.1) if finite.size else 1.25
    shown = np.where(np.isinf(vals), cap, vals)
    colours = [COLOURS["violation"] if v > 1 + 1e-9 else COLOURS["ok"] for v in vals]
    labels = [str(k) if len(str(k)) <= 32 else str(k)[:29] + "..." for k in table.index]
    ax.barh(np.arange(len(table)), shown, color=colours, hatch=["//" if np.isinf(v) else "" for v in vals])
    ax.set_yticks(np.arange(len(table)), labels)
    for i, (v, n) in enumerate(zip(vals, table["cycles"])):
        ax.text(shown[i], i, f" {'inf' if np.isinf(v) else f'{v:.3f}'} ({n} cycles)", va="center", fontsize=7)
    ax.axvline(1.0, color=COLOURS["violation"], ls=":", lw=1)
    ax.set_xlim(0, cap * 1.9)
    ax.set_xlabel("peak utilisation [-]")
    ax.set_title(title, fontsize=9)
    if not len(table):
        ax.text(0.5, 0.5, "no checked cycle with a binding pair", ha="center", transform=ax.transAxes)


def breakdown(df: pd.DataFrame) -> bytes:
    """Peak utilisation per binding body region and per binding segment."""
    with matplotlib.rc_context(RC):
        regions, segments = breakdown_table(df, "body_region"), breakdown_table(df, "segment")
        rows = max(len(regions.head(MAX_BARS)), len(segments.head(MAX_BARS)), 2)
        fig, (a, b) = _figure(9.0, 1.0 + 0.32 * rows, 1, 2)
        _bars(a, regions, "per body region (binding)")
        _bars(b, segments, "per segment (binding)")
        return _png(fig)


def comparison(samples: dict[str, dict[str, np.ndarray]]) -> bytes:
    """Box plots of r and of the end-effector approach speed under each criterion."""
    with matplotlib.rc_context(RC):
        fig, axes = _figure(9.0, 3.4, 1, len(samples))
        axes = np.atleast_1d(axes)
        units = {"r": "r = n·v_tool / d_tool [1/s]", "tool_speed": "end-effector approach speed [m/s]"}
        for ax, (metric, per) in zip(axes, samples.items()):
            names = list(per)
            data = [per[n] if per[n].size else np.array([np.nan]) for n in names]
            bp = ax.boxplot(
                data, tick_labels=names, showfliers=False, patch_artist=True, medianprops={"color": "black"}
            )
            for patch, key in zip(bp["boxes"], ("ssm", "pfl", "combined")):
                patch.set_facecolor(COLOURS[key])
                patch.set_alpha(0.45)
            ax.set_ylabel(units.get(metric, metric))
        return _png(fig)
