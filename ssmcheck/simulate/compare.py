"""The paper's Table I on three runs (SSM, PFL, Mixed): r and the end-effector approach speed.

r = (n . v_tool)/d_tool per CONTRACT §4, computed from the recorded logs (the commanded
velocity, the tool point of the model); only cycles with n . v_tool > 0 and d_tool <= 0.4 m.
The approach speed n . v_tool is taken on the same cycles. Consecutive cycles are correlated,
so both are sampled every 120 ms as in Lucci et al.; one-sided Mann-Whitney U tests
(Mixed > SSM, SSM > PFL, Mixed > PFL) with the effect size A = U/(n1 n2) (probability of
superiority; rank-biserial = 2A - 1).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..config import CellConfig
from .metrics import cycle_metrics

try:  # the report layer's statistics, when present
    from ..report.stats import mann_whitney_greater, sample_every, table_one
except ImportError:  # pragma: no cover - fallback kept equivalent
    from scipy import stats as _sps

    def sample_every(df: pd.DataFrame, period_s: float = 0.12, **_: object) -> pd.DataFrame:
        t = df["t"].to_numpy(dtype=float)
        keep, last = [], -np.inf
        for i, ti in enumerate(t):
            if ti >= last + period_s * (1 - 1e-9):
                keep.append(i)
                last = ti
        return df.iloc[keep]

    def table_one(samples):
        rows = {
            k: (np.mean(v), np.std(v, ddof=1), *np.percentile(v, [25, 75]), np.max(v), len(v))
            for k, v in samples.items()
        }
        return pd.DataFrame.from_dict(rows, orient="index", columns=["mean", "std", "p25", "p75", "max", "n"])

    def mann_whitney_greater(a, b):
        res = _sps.mannwhitneyu(a, b, alternative="greater")
        return float(res.statistic), float(res.pvalue), float(res.statistic) / (len(a) * len(b))


RUNS = ("PFL", "SSM", "Mixed")
TESTS = (("Mixed", "SSM"), ("SSM", "PFL"), ("Mixed", "PFL"))
PERIOD = 0.12  # [s] the paper's sampling period
#: Lucci et al. 2020, Table I, and the end-effector speed gains stated in Sec. IV-B.
PAPER_R = {
    "PFL": (0.4526, 0.7978, 0.0890, 0.3947, 4.8702),
    "SSM": (0.6448, 0.6354, 0.0791, 0.9261, 4.9942),
    "Mixed": (1.1820, 1.3981, 0.4521, 1.4517, 18.464),
}


@dataclass
class Comparison:
    """Table I for r [1/s] and the approach speed [m/s], tests, and the per-run samples."""

    table_r: pd.DataFrame
    table_speed: pd.DataFrame
    tests: pd.DataFrame
    samples: dict[str, pd.DataFrame]
    n_cycles: dict[str, int]


def run_samples(path: Path, cfg: CellConfig, model, period: float = PERIOD) -> tuple[pd.DataFrame, int]:
    """Cloud cycles of one log sampled every `period` [s], then filtered (r defined).

    Only the cycles at a cloud's stamp (event "cloud..."), as in Lucci et al.: the cycles
    between clouds hold the same human points and would weigh each cloud by the control rate.
    """
    df = cycle_metrics([path], cfg, model, evaluate=False)
    df = df[df["event"].str.startswith("cloud")] if len(df) else df  # per cloud, as in the paper
    if df.empty:
        return df, 0
    sampled = sample_every(df, period)
    return sampled[np.isfinite(sampled["r"].to_numpy(dtype=float))], len(df)


def compare(logs: Mapping[str, Path], cfg: CellConfig, model, period: float = PERIOD) -> Comparison:
    """The comparison of the runs in `logs` (keys "SSM", "PFL", "Mixed")."""
    samples, counts = {}, {}
    for name in RUNS:
        samples[name], counts[name] = run_samples(Path(logs[name]), cfg, model, period)
    r = {n: samples[n]["r"].to_numpy(dtype=float) for n in RUNS}
    v = {n: samples[n]["tool_speed"].to_numpy(dtype=float) for n in RUNS}
    rows = []
    for a, b in TESTS:
        for metric, data in (("r", r), ("approach speed", v)):
            u, p, eff = mann_whitney_greater(data[a], data[b])
            gain = np.mean(data[a]) / np.mean(data[b]) - 1 if len(data[a]) and len(data[b]) else np.nan
            rows.append(
                {
                    "metric": metric,
                    "hypothesis": f"{a} > {b}",
                    "U": u,
                    "p": p,
                    "A": eff,
                    "rank_biserial": 2 * eff - 1,
                    "mean_gain": gain,
                }
            )
    return Comparison(table_one(r), table_one(v), pd.DataFrame(rows), samples, counts)


def format_comparison(c: Comparison) -> str:
    """Plain-text tables (Table I layout) for the terminal."""

    def table(t: pd.DataFrame, label: str) -> list[str]:
        out = [f"{label:<14}{'mean':>9}{'std':>9}{'25th':>9}{'75th':>9}{'max':>9}{'n':>6}"]
        for name, row in t.iterrows():
            out.append(
                f"{name:<14}{row['mean']:9.4f}{row['std']:9.4f}{row['p25']:9.4f}"
                f"{row['p75']:9.4f}{row['max']:9.4f}{int(row['n']):6d}"
            )
        return out

    lines = ["Table I: r = n.v_tool / d_tool [1/s], sampled every 120 ms (n.v_tool > 0, d_tool <= 0.4 m)"]
    lines += table(c.table_r, "r")
    lines += ["", "End-effector approach speed n.v_tool [m/s], same samples"]
    lines += table(c.table_speed, "speed")
    lines += ["", "One-sided Mann-Whitney U tests (A = P(a > b), rank-biserial = 2A - 1)"]
    for _, t in c.tests.iterrows():
        lines.append(
            f"  {t['metric']:<15}{t['hypothesis']:<14} p = {t['p']:.3g}  A = {t['A']:.3f}  "
            f"rank-biserial = {t['rank_biserial']:+.3f}  mean gain = {100 * t['mean_gain']:+.0f} %"
        )
    lines += [
        "",
        "Paper (Lucci et al. 2020, Table I): mean r PFL 0.4526, SSM 0.6448, Mixed 1.1820; "
        "speed Mixed +20 % over SSM, +460 % over PFL",
    ]
    return "\n".join(lines)
