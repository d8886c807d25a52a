"""The per-cycle table: CSV and Parquet round trips, column order, missing values."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from ssmcheck.audit.result import CYCLE_COLUMNS
from ssmcheck.errors import UsageError
from ssmcheck.report.tables import CONTRACT_COLUMNS, cycles_table, write_cycles


def _two(result_factory):
    return [
        result_factory("a.mcap", violate=[(10, 14)], unverifiable=[(40, 50)], inf_at=70),
        result_factory("b.mcap", n=120, seed=2, hostile=False, scaling=False),
    ]


@pytest.mark.req("SSM-REQ-100")
def test_csv_round_trip(result_factory, tmp_path):
    results = _two(result_factory)
    path = tmp_path / "cycles.csv"
    write_cycles(path, results)
    back = pd.read_csv(path, keep_default_na=True)
    assert list(back.columns[: len(CONTRACT_COLUMNS)]) == list(CONTRACT_COLUMNS)
    assert set(back.columns) == set(CYCLE_COLUMNS)
    assert len(back) == 420 and list(back["log"].unique()) == ["a.mcap", "b.mcap"]
    src = pd.concat([r.cycles for r in results], ignore_index=True)
    for col in ("t", "utilisation", "delta", "margin", "min_distance", "r", "delta_applied"):
        np.testing.assert_array_equal(back[col].to_numpy(float), src[col].to_numpy(float), err_msg=col)
    np.testing.assert_array_equal(back["stamp_ns"].to_numpy(), src["stamp_ns"].to_numpy())
    assert back["stamp_ns"].dtype == np.int64
    assert np.isinf(back["utilisation"]).sum() == 1
    unv = back["status"] == "unverifiable"
    assert unv.sum() == 10 and back.loc[unv, "utilisation"].isna().all()
    assert back.loc[unv, "reason"].str.contains("<script>").all()
    assert back.loc[~unv, "reason"].isna().all()


@pytest.mark.req("SSM-REQ-100")
def test_csv_missing_values_are_empty_cells(result_factory, tmp_path):
    path = tmp_path / "c.csv"
    write_cycles(path, [result_factory(unverifiable=[(0, 3)], hostile=False)])
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    first = lines[1].split(",")
    assert first[header.index("status")] == "unverifiable"
    assert first[header.index("utilisation")] == "" and first[header.index("delta")] == ""
    assert "nan" not in path.read_text().lower().replace("panda", "")


@pytest.mark.req("SSM-REQ-100")
def test_parquet_round_trip(result_factory, tmp_path):
    results = _two(result_factory)
    path = tmp_path / "cycles.parquet"
    write_cycles(path, results)
    back = pd.read_parquet(path)
    assert list(back.columns[: len(CONTRACT_COLUMNS)]) == list(CONTRACT_COLUMNS)
    table = cycles_table(results)
    pd.testing.assert_frame_equal(back, table)
    assert np.isinf(back["utilisation"].to_numpy(float)).sum() == 1
    assert back["stamp_ns"].dtype == "Int64"


def test_output_is_deterministic(result_factory, tmp_path):
    for suffix in (".csv", ".parquet"):
        write_cycles(tmp_path / f"a{suffix}", [result_factory(seed=4)])
        write_cycles(tmp_path / f"b{suffix}", [result_factory(seed=4)])
        assert (tmp_path / f"a{suffix}").read_bytes() == (tmp_path / f"b{suffix}").read_bytes()


@pytest.mark.parametrize("name", ["cycles.xlsx", "cycles", "cycles.json"])
def test_other_suffix_is_a_usage_error(result_factory, tmp_path, name):
    with pytest.raises(UsageError) as err:
        write_cycles(tmp_path / name, [result_factory()])
    assert name in str(err.value) and ".csv" in str(err.value)


def test_extra_columns_follow_and_empty_results_still_have_a_header(result_factory, tmp_path):
    r = result_factory(n=5, hostile=False)
    r.cycles["extra_evidence"] = 0.5
    assert list(cycles_table([r]).columns)[-1] == "extra_evidence"
    empty = result_factory(n=0, hostile=False)
    write_cycles(tmp_path / "e.csv", [empty])
    assert pd.read_csv(tmp_path / "e.csv").columns[0] == "log"
