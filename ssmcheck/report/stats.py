"""Statistics of the SSM-only / PFL-only / combined comparison (the paper's Table I).

Consecutive cycles are strongly correlated, so samples are taken at least 120 ms apart
(`sample_every`) before computing statistics and tests, as in Lucci et al. (RA-L 2020).
Within one log, the value a criterion would have allowed is the checked value scaled by that
criterion's delta (r and the approach speed are linear in the joint velocity).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd
from scipy import stats as _sps

#: Criterion name -> the delta column that scales the checked velocity under it.
CRITERIA = {"SSM only": "delta_ssm", "PFL only": "delta_pfl", "combined": "delta"}

#: Table I columns.
TABLE_ONE_COLUMNS = ("mean", "std", "p25", "p75", "max", "n")


def sample_every(
    df: pd.DataFrame, period_s: float = 0.12, *, time_col: str = "t", group_col: str = "log"
) -> pd.DataFrame:
    """Rows at least `period_s` [s] apart in `time_col`, greedily from the first, per log.

    Rows without a finite time are dropped. The result keeps the original index and order
    by log (first appearance), then time.
    """
    if df.empty:
        return df.iloc[0:0]
    groups = df.groupby(group_col, sort=False) if group_col in df else [(None, df)]
    picked = []
    for _, g in groups:
        g = g[np.isfinite(g[time_col].to_numpy(dtype=float))].sort_values(time_col, kind="stable")
        t = g[time_col].to_numpy(dtype=float)
        keep, i = [], 0
        while i < len(t):
            keep.append(i)
            nxt = int(np.searchsorted(t, t[i] + period_s * (1 - 1e-9), side="left"))
            i = max(nxt, i + 1)
        picked.append(g.iloc[keep])
    return pd.concat(picked) if picked else df.iloc[0:0]


def _finite(values: Any) -> np.ndarray:
    a = np.asarray(values, dtype=float).ravel()
    return a[np.isfinite(a)]


def table_one(samples: dict[str, np.ndarray]) -> pd.DataFrame:
    """mean, std (ddof=1), 25th and 75th percentile, max and n of each sample (finite values).

    One row per key, in the given order; statistics are NaN for an empty sample.
    """
    rows = []
    for name, values in samples.items():
        a = _finite(values)
        if a.size:
            p25, p75 = np.percentile(a, [25, 75])
            std = float(np.std(a, ddof=1)) if a.size > 1 else float("nan")
            rows.append((float(a.mean()), std, float(p25), float(p75), float(a.max()), a.size))
        else:
            rows.append((np.nan, np.nan, np.nan, np.nan, np.nan, 0))
    out = pd.DataFrame(rows, index=list(samples), columns=list(TABLE_ONE_COLUMNS))
    out["n"] = out["n"].astype(int)
    return out


def mann_whitney_greater(a: Any, b: Any) -> tuple[float, float, float]:
    """One-sided Mann-Whitney U test that `a` tends to be greater than `b`.

    Returns (U of a, p-value, effect size). The effect size is the probability of superiority
    (Vargha-Delaney A = U / (n_a n_b)): the chance that a random value of `a` exceeds one of
    `b` (ties count half); 0.5 means no difference. NaN for an empty sample.
    """
    x, y = _finite(a), _finite(b)
    if not x.size or not y.size:
        return float("nan"), float("nan"), float("nan")
    res = _sps.mannwhitneyu(x, y, alternative="greater", method="auto")
    u = float(res.statistic)
    return u, float(res.pvalue), u / (x.size * y.size)


def criterion_samples(df: pd.DataFrame, metric: str) -> dict[str, np.ndarray]:
    """`metric` (e.g. "r", "tool_speed") scaled by each criterion's delta, finite rows only."""
    out = {}
    base = df[metric].to_numpy(dtype=float) if metric in df else np.full(len(df), np.nan)
    for name, col in CRITERIA.items():
        delta = df[col].to_numpy(dtype=float) if col in df else np.full(len(df), np.nan)
        out[name] = _finite(base * delta)
    return out


def delta_samples(df: pd.DataFrame) -> dict[str, np.ndarray]:
    """delta of each criterion over the given (checked) cycles."""
    return {name: _finite(df[col]) if col in df else np.array([]) for name, col in CRITERIA.items()}


def cloud_rows(df: pd.DataFrame) -> pd.DataFrame:
    """The cycles at a cloud's stamp (event "cloud", "cloud+command", ...): the paper's samples.

    The productivity analysis stays per cloud as in Lucci et al.: the cycles between clouds
    (commands, joint states) hold the same human points and are checked for compliance only.
    A table without an `event` column (one cycle per cloud) is returned as it is.
    """
    if "event" not in df or not len(df):
        return df
    return df[df["event"].astype(str).str.startswith("cloud")]


def comparison(df: pd.DataFrame, period_s: float = 0.12) -> dict[str, Any]:
    """The whole comparison for one recording's cycles (its cloud cycles only, see cloud_rows).

    Keys: "deltas" (Table I of delta over every checked cycle, not sampled), "r" and
    "tool_speed" (Table I on samples `period_s` apart), "tests" (one-sided Mann-Whitney of
    combined > SSM only and combined > PFL only, for r and tool_speed), "n_sampled".
    """
    df = cloud_rows(df)
    checked = df[df["status"].isin(["ok", "violation"])] if "status" in df else df
    sampled = sample_every(checked, period_s)
    out: dict[str, Any] = {
        "deltas": table_one(delta_samples(checked)),
        "n_sampled": len(sampled),
        "period_s": period_s,
        "tests": [],
    }
    for metric in ("r", "tool_speed"):
        samples = criterion_samples(sampled, metric)
        out[metric] = table_one(samples)
        for other in ("SSM only", "PFL only"):
            u, p, a = mann_whitney_greater(samples["combined"], samples[other])
            out["tests"].append(
                {
                    "metric": metric,
                    "greater": "combined",
                    "than": other,
                    "U": u,
                    "p": p,
                    "effect_size": a,
                    "n_a": samples["combined"].size,
                    "n_b": samples[other].size,
                }
            )
    return out
