"""Statistics of the SSM / PFL / combined comparison."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from ssmcheck.report import stats


def test_sample_every_keeps_rows_at_least_a_period_apart_per_log():
    t = np.concatenate([np.arange(0, 3, 1 / 30), np.arange(0, 2, 1 / 25)])
    df = pd.DataFrame({"log": ["a"] * 90 + ["b"] * 50, "t": t})
    df = df.sample(frac=1.0, random_state=1)  # order must not matter
    out = stats.sample_every(df, 0.12)
    for log, g in out.groupby("log"):
        gaps = np.diff(g["t"].to_numpy())
        assert (gaps >= 0.12 - 1e-9).all(), log
        assert gaps.max() < 0.12 + 1 / 25 + 1e-9  # greedy: the first row after each period
        assert g["t"].iloc[0] == 0.0
    assert set(out["log"]) == {"a", "b"}
    assert 20 <= (out["log"] == "a").sum() <= 26


def test_sample_every_with_exact_multiples_and_nan():
    df = pd.DataFrame({"t": [0.0, 0.06, 0.12, 0.18, 0.24, np.nan, 0.36]})
    out = stats.sample_every(df, 0.12)
    assert out["t"].tolist() == [0.0, 0.12, 0.24, 0.36]
    assert stats.sample_every(df.iloc[0:0]).empty


def test_table_one_matches_numpy():
    rng = np.random.default_rng(0)
    a, b = rng.normal(1, 0.3, 500), np.array([1.0, np.nan, np.inf, 3.0])
    tab = stats.table_one({"x": a, "y": b, "z": np.array([])})
    assert list(tab.columns) == ["mean", "std", "p25", "p75", "max", "n"]
    assert tab.loc["x", "mean"] == pytest.approx(a.mean())
    assert tab.loc["x", "std"] == pytest.approx(a.std(ddof=1))
    assert tab.loc["x", "p25"] == pytest.approx(np.percentile(a, 25))
    assert tab.loc["x", "p75"] == pytest.approx(np.percentile(a, 75))
    assert tab.loc["x", "max"] == a.max() and tab.loc["x", "n"] == 500
    assert tab.loc["y", "n"] == 2 and tab.loc["y", "mean"] == 2.0
    assert tab.loc["z", "n"] == 0 and np.isnan(tab.loc["z", "mean"])


def test_mann_whitney_greater():
    rng = np.random.default_rng(1)
    a, b = rng.normal(1.0, 0.2, 80), rng.normal(0.8, 0.2, 90)
    u, p, eff = stats.mann_whitney_greater(a, b)
    ref = sps.mannwhitneyu(a, b, alternative="greater")
    assert u == pytest.approx(ref.statistic) and p == pytest.approx(ref.pvalue)
    assert p < 1e-6 and 0.7 < eff <= 1.0
    _, p_rev, eff_rev = stats.mann_whitney_greater(b, a)
    assert p_rev > 0.99 and eff_rev == pytest.approx(1 - eff)
    assert all(np.isnan(stats.mann_whitney_greater([], b)))


def test_comparison_scales_by_each_delta(result_factory):
    df = result_factory(hostile=False).cycles
    comp = stats.comparison(df)
    checked = df[df.status != "unverifiable"]
    sampled = stats.sample_every(checked)
    assert comp["n_sampled"] == len(sampled)
    expected = (sampled["tool_speed"] * sampled["delta_pfl"]).dropna()
    assert comp["tool_speed"].loc["PFL only", "mean"] == pytest.approx(expected.mean())
    assert comp["deltas"].loc["combined", "n"] == len(checked)
    assert len(comp["tests"]) == 4
    assert {(t["metric"], t["than"]) for t in comp["tests"]} == {
        ("r", "SSM only"),
        ("r", "PFL only"),
        ("tool_speed", "SSM only"),
        ("tool_speed", "PFL only"),
    }
