"""A fleet of 53 simulated recordings (one a ROS 2 bag directory) on an in-process LocalCluster.

Checked against sequential verify (the CLI itself for a few, the audit + verdict writer for
all), re-run from the cache with no audit call, fleet.json against its schema, the Parquet
dataset read back by pandas and dask.dataframe, the index worst first.
"""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pandas as pd
import pytest
from click.testing import CliRunner

from ssmcheck.audit import audit_recording
from ssmcheck.cli import main
from ssmcheck.config import load_config
from ssmcheck.fleet import audit_api
from ssmcheck.fleet.executors import Dask
from ssmcheck.fleet.fleet import audit_fleet
from ssmcheck.fleet.run import FleetOptions
from ssmcheck.report.tables import cycles_table
from ssmcheck.report.verdict import build_verdict, dumps
from ssmcheck.robot import RobotModel
from ssmcheck.status import most_severe

from .conftest import FLEET_SIZE

ROOT = Path(__file__).resolve().parents[2]
SCHEMA = json.loads((ROOT / "schemas" / "fleet.schema.json").read_text(encoding="utf-8"))


@pytest.fixture(scope="session")
def first_run(fleet_dir: Path, thread_client, tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("fleet-out")
    cache = tmp_path_factory.mktemp("fleet-cache")
    options = FleetOptions(out, cache, reports=False, window_s=None)
    result = audit_fleet(fleet_dir, options, executor=Dask(thread_client), command=["test"])
    return out, cache, result


def _entries(doc: dict) -> dict[str, dict]:
    return {r["id"]: r for r in doc["recordings"]}


def _sequential(log: Path, config: Path) -> tuple[str, pd.DataFrame]:
    """What `ssmcheck verify LOG --config CELL` computes (jobs 1), in this process."""
    cfg = load_config(config)
    result = audit_recording([log], cfg, RobotModel.from_config(cfg))
    return dumps(build_verdict([result], command=None)), cycles_table([result])


@pytest.mark.req("SSM-REQ-140")
def test_every_recording_matches_sequential_verify(first_run) -> None:
    out, _, result = first_run
    doc = result.document
    assert len(doc["recordings"]) == FLEET_SIZE >= 50
    audited = [r for r in doc["recordings"] if r["config"]]
    assert len(audited) == FLEET_SIZE - 1
    for r in audited:
        verdict_text, cycles = _sequential(Path(r["log"]), Path(r["config"]))
        assert (out / r["verdict_path"]).read_text(encoding="utf-8") == verdict_text, r["id"]
        verdict = json.loads(verdict_text)["recordings"][0]
        assert r["exit_status"] == verdict["exit_status"]
        assert r["counts"] == verdict["counts"]
        assert r["hashes"]["files"] == [{"path": f["path"], "sha256": f["sha256"]} for f in verdict["files"]]
        assert r["hashes"]["model_sha256"] == verdict["model"]["sha256"]
        fleet_cycles = pd.read_parquet(out / r["cycles_path"] / "part-0.parquet")
        pd.testing.assert_frame_equal(fleet_cycles, cycles)
    assert doc["exit_status"] == int(most_severe(r["exit_status"] for r in doc["recordings"]))
    statuses = {r["exit_status"] for r in audited}
    assert 1 in statuses and len(statuses) >= 2, statuses  # the faults do produce violations


def test_the_verify_cli_writes_the_same_verdicts(first_run, tmp_path: Path) -> None:
    out, _, result = first_run
    picks = [r for r in result.document["recordings"] if r["config"]][::17]
    for r in picks:
        path = tmp_path / f"{r['id']}.json"
        run = CliRunner().invoke(
            main, ["verify", r["log"], "--config", r["config"], "--json", str(path), "-q"]
        )
        assert run.exit_code == r["exit_status"], run.output
        mine = json.loads((out / r["verdict_path"]).read_text(encoding="utf-8"))
        theirs = json.loads(path.read_text(encoding="utf-8"))
        assert mine["command"] is None and theirs["command"][:2] == ["ssmcheck", "verify"]
        assert {**mine, "command": None} == {**theirs, "command": None}


def test_a_recording_without_a_cell_is_an_error_naming_it(first_run) -> None:
    _, _, result = first_run
    doc = result.document
    orphan = _entries(doc)["orphan"]
    assert orphan["exit_status"] == 2 and orphan["verdict"] == "INPUT ERROR"
    assert "orphan.mcap" in orphan["error"] and "no cell configuration" in orphan["error"]
    assert orphan["verdict_path"] is None and orphan["counts"]["cycles"] == 0
    assert doc["exit_status"] == 2  # the rest was audited, the fleet status reflects it
    assert _entries(doc)["solo"]["config"].endswith("solo.toml")
    cells = {r["cell"] for r in doc["recordings"]}
    assert cells == {"cell_0", "cell_1", "cell_2", "cell_3", "cell_4", "solo", "bags", "-"}
    bag = _entries(doc)["bags__shift_bag"]
    assert bag["log"].endswith("shift_bag") and bag["counts"]["cycles"] > 0
    assert [Path(f["path"]).name for f in bag["hashes"]["files"]] == ["shift_bag_0.mcap"]


@pytest.mark.req("SSM-REQ-140")
def test_fleet_json_is_valid_against_its_schema(first_run) -> None:
    out, _, _ = first_run
    doc = json.loads((out / "fleet.json").read_text(encoding="utf-8"))
    jsonschema.Draft202012Validator(SCHEMA, format_checker=jsonschema.FormatChecker()).validate(doc)
    bad = {**doc, "recordings": [{**doc["recordings"][0], "exit_status": 5}]}
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.Draft202012Validator(SCHEMA).validate(bad)
    assert doc["totals"]["cycles"] == sum(r["counts"]["cycles"] for r in doc["recordings"])
    assert sum(doc["totals"]["by_status"].values()) == FLEET_SIZE


def test_the_parquet_dataset_reads_back_with_pandas_and_dask(first_run) -> None:
    import dask.dataframe as dd

    out, _, result = first_run
    doc = result.document
    df = pd.read_parquet(out / "cycles")
    assert len(df) == doc["totals"]["cycles"]
    per = df.groupby(df["recording"].astype(str), observed=True).size().to_dict()
    expected = {r["id"]: r["counts"]["cycles"] for r in doc["recordings"] if r["counts"]["cycles"]}
    assert per == expected
    worst = dd.read_parquet(str(out / "cycles")).groupby("recording", observed=True)["utilisation"].max()
    worst = worst.compute()
    for r in doc["recordings"]:
        if r["counts"]["cycles"] and isinstance(r["worst_utilisation"], float):
            assert worst[r["id"]] >= r["worst_utilisation"] - 1e-12


@pytest.mark.req("SSM-REQ-141")
def test_an_unchanged_rerun_does_no_audit_work(first_run, fleet_dir, thread_client, tmp_path, monkeypatch):
    out, cache, result = first_run
    calls: list[str] = []
    for name in ("audit_recording", "audit_window", "windows_result"):
        real = getattr(audit_api, name)
        monkeypatch.setattr(
            audit_api, name, lambda *a, _r=real, _n=name, **k: calls.append(_n) or _r(*a, **k)
        )
    again = audit_fleet(fleet_dir, FleetOptions(tmp_path / "again", cache, reports=False, window_s=None),
                        executor=Dask(thread_client))  # fmt: skip
    assert calls == []
    assert again.document["run"]["cache_hits"] == FLEET_SIZE - 1 and again.document["run"]["audited"] == 0
    strip = lambda d: {k: v for k, v in d.items() if k != "run"}  # noqa: E731
    assert strip(again.document) == strip(result.document)
    for r in result.document["recordings"]:
        if r["verdict_path"]:
            assert (tmp_path / "again" / r["verdict_path"]).read_bytes() == (
                out / r["verdict_path"]
            ).read_bytes()
            part = Path(r["cycles_path"]) / "part-0.parquet"
            assert (tmp_path / "again" / part).read_bytes() == (out / part).read_bytes()
    # --no-cache: everything audited again
    forced = audit_fleet(fleet_dir, FleetOptions(tmp_path / "forced", None, reports=False, window_s=None),
                         executor=Dask(thread_client))  # fmt: skip
    assert forced.document["run"]["cache_hits"] == 0
    assert calls.count("audit_recording") == FLEET_SIZE - 1


@pytest.mark.req("SSM-REQ-140")
def test_the_index_lists_every_recording_worst_first(first_run) -> None:
    out, _, result = first_run
    html = (out / "index.html").read_text(encoding="utf-8")
    assert "http://" not in html and "https://" not in html
    rank = {4: 0, 2: 1, 1: 2, 3: 3, 0: 4}
    rows = [line for line in html.splitlines() if line.startswith("<tr class=")]
    assert len(rows) == FLEET_SIZE
    order = [int(line.split('data-status="')[1][0]) for line in rows]
    assert [rank[s] for s in order] == sorted(rank[s] for s in order)
    assert 'id="cell"' in html and 'id="status"' in html and "applyFilter" in html
    for cell, png in result.document["trends"].items():
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", cell
    assert set(result.document["trends"]) == {
        "cell_0",
        "cell_1",
        "cell_2",
        "cell_3",
        "cell_4",
        "solo",
        "bags",
    }
