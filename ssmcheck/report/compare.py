"""The paper's Table I on three audited runs (SSM, PFL, Mixed): r and the end-effector approach speed.

r = (n . v_tool)/d_tool per CONTRACT §4, read from each run's audited cycles table (the `r`
and `tool_speed` columns the audit wrote for the checked velocity); only cycles with
n . v_tool > 0 and d_tool <= 0.4 m have an r. The approach speed n . v_tool is taken on the
same cycles. Consecutive cycles are correlated, so both are sampled every 120 ms as in Lucci et
al.; one-sided Mann-Whitney U tests (Mixed > SSM, SSM > PFL, Mixed > PFL) with the effect size
A = U/(n1 n2) (probability of superiority; rank-biserial = 2A - 1).

The audits themselves are run by the caller (the `compare` command): this module only reads
RecordingResults, like the rest of report/.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..audit.result import RecordingResult
from .stats import mann_whitney_greater, sample_every, table_one

RUNS = ("PFL", "SSM", "Mixed")
TESTS = (("Mixed", "SSM"), ("SSM", "PFL"), ("Mixed", "PFL"))
PERIOD = 0.12  # [s] the paper's sampling period


@dataclass(frozen=True)
class Comparison:
    """Table I for r [1/s] and the approach speed [m/s], tests, and the per-run samples."""

    table_r: pd.DataFrame
    table_speed: pd.DataFrame
    tests: pd.DataFrame
    samples: dict[str, pd.DataFrame]
    n_cycles: dict[str, int]


def run_samples(result: RecordingResult, period: float = PERIOD) -> tuple[pd.DataFrame, int]:
    """The audited cloud cycles of one run sampled every `period` [s], then filtered (r defined).

    Only the cycles at a cloud's stamp (event "cloud..."), as in Lucci et al.: the cycles
    between clouds hold the same human points and would weigh each cloud by the control rate.
    """
    df = result.cycles
    if len(df):
        df = df[df["event"].astype(str).str.startswith("cloud")]
    if df.empty:
        return df, 0
    sampled = sample_every(df, period)
    return sampled[np.isfinite(sampled["r"].to_numpy(dtype=float))], len(df)


def compare_results(results: Mapping[str, RecordingResult], period: float = PERIOD) -> Comparison:
    """The comparison of the audited runs in `results` (keys "SSM", "PFL", "Mixed")."""
    samples, counts = {}, {}
    for name in RUNS:
        samples[name], counts[name] = run_samples(results[name], period)
    r = {n: samples[n]["r"].to_numpy(dtype=float) for n in RUNS}
    v = {n: samples[n]["tool_speed"].to_numpy(dtype=float) for n in RUNS}
    rows = []
    for a, b in TESTS:
        for metric, data in (("r", r), ("approach speed", v)):
            rows.append(_test_row(metric, a, b, data[a], data[b]))
    return Comparison(table_one(r), table_one(v), pd.DataFrame(rows), samples, counts)


def _test_row(metric: str, a: str, b: str, x: np.ndarray, y: np.ndarray) -> dict[str, object]:
    """One-sided Mann-Whitney U of run a > run b on one metric, with effect sizes and mean gain."""
    u, p, eff = mann_whitney_greater(x, y)
    gain = np.mean(x) / np.mean(y) - 1 if len(x) and len(y) else np.nan
    return {
        "metric": metric,
        "hypothesis": f"{a} > {b}",
        "U": u,
        "p": p,
        "A": eff,
        "rank_biserial": 2 * eff - 1,
        "mean_gain": gain,
    }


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
