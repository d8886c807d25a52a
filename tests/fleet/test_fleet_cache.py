"""The cache (a corrupt or partial entry is recomputed), unreadable files, discovery, the CLI's
usage errors. Sequential in this process (executors.InProcess)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from ssmcheck.cli import main
from ssmcheck.errors import UsageError
from ssmcheck.fleet import cache as fleet_cache
from ssmcheck.fleet.discover import discover, is_recording
from ssmcheck.fleet.executors import InProcess
from ssmcheck.fleet.fleet import audit_fleet
from ssmcheck.fleet.run import FleetOptions, run_fleet


def _run(source: Path, out: Path, cache: Path | None):
    return audit_fleet(source, FleetOptions(out, cache, reports=False, window_s=None), executor=InProcess())


def _entries(cache: Path) -> list[Path]:
    return sorted(p for p in cache.glob("*/*") if p.is_dir() and not p.name.startswith("."))


def _strip(doc: dict) -> dict:
    return {k: v for k, v in doc.items() if k != "run"}


@pytest.mark.req("SSM-REQ-141")
def test_a_corrupt_cache_entry_is_detected_and_recomputed(small_fleet: Path, tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    first = _run(small_fleet, tmp_path / "a", cache)
    entries = _entries(cache)
    assert len(entries) == 4
    verdict = entries[0] / "verdict.json"
    data = bytearray(verdict.read_bytes())
    data[len(data) // 2] ^= 0x01  # one flipped bit
    verdict.write_bytes(bytes(data))
    (entries[1] / "cycles.parquet").unlink()  # a partial entry
    (entries[2] / fleet_cache.MANIFEST_HASH).write_text("0" * 64 + "\n", encoding="ascii")  # a bad manifest
    assert [fleet_cache.lookup(cache, e.name) for e in entries[:3]] == [None, None, None]
    second = _run(small_fleet, tmp_path / "b", cache)
    cached = {rid: r["cached"] for rid, r in second.document["run"]["recordings"].items()}
    assert sorted(cached.values()) == [False, False, False, True]
    assert _strip(second.document) == _strip(first.document)
    for r in first.document["recordings"]:
        a = (tmp_path / "a" / r["verdict_path"]).read_bytes()
        assert (tmp_path / "b" / r["verdict_path"]).read_bytes() == a
    assert all(fleet_cache.lookup(cache, e.name) == e for e in entries)  # repaired
    third = _run(small_fleet, tmp_path / "c", cache)
    assert third.document["run"]["cache_hits"] == 4


@pytest.mark.req("SSM-REQ-141")
def test_a_changed_config_misses_the_cache(small_fleet: Path, tmp_path: Path) -> None:
    fleet = tmp_path / "fleet"
    shutil.copytree(small_fleet, fleet)
    cache = tmp_path / "cache"
    _run(fleet, tmp_path / "a", cache)
    cell = fleet / "cell_1" / "cell.toml"
    cell.write_text(
        cell.read_text(encoding="utf-8").replace("force_scale = 1.0", "force_scale = 0.9"), "utf-8"
    )
    again = _run(fleet, tmp_path / "b", cache)
    cached = {rid: r["cached"] for rid, r in again.document["run"]["recordings"].items()}
    assert cached == {
        "cell_0__run_00": True,
        "cell_0__run_05": True,
        "cell_1__run_03": False,
        "cell_1__run_06": False,
    }


def test_a_file_the_workers_cannot_read_is_reported_not_waited_for(small_fleet: Path, tmp_path: Path) -> None:
    fleet = tmp_path / "fleet"
    shutil.copytree(small_fleet, fleet)
    entries = discover(fleet)
    gone = entries[1].log
    gone.unlink()  # seen by the client when listing, not by the worker
    run = run_fleet(entries, FleetOptions(tmp_path / "out", None, reports=False), InProcess())
    outcome = run.outcomes[1]
    assert outcome.exit_status == 2
    assert str(gone) in outcome.message and "shared filesystem" in outcome.message
    assert "not readable from worker in-process" in outcome.message
    assert all(o.exit_status != 2 and o.summary.get("counts") for k, o in enumerate(run.outcomes) if k != 1)


def test_fleet_toml_lists_recordings_with_paths_relative_to_it(small_fleet: Path, tmp_path: Path) -> None:
    listing = tmp_path / "fleet.toml"
    log = small_fleet / "cell_0" / "run_00.mcap"
    listing.write_text(
        f'[[recording]]\nlog = "{log}"\nconfig = "{small_fleet / "cell_0" / "cell.toml"}"\ncell = "line 1"\n'
        f'[[recording]]\nlog = "{log}"\nconfig = "missing.toml"\n',
        encoding="utf-8",
    )
    entries = discover(listing)
    assert [e.cell for e in entries] == ["line 1", "missing"]
    assert entries[0].problem is None and entries[1].problem and "missing.toml" in entries[1].problem
    assert len({e.rid for e in entries}) == 2
    doc = _run(listing, tmp_path / "out", None).document
    assert [r["exit_status"] for r in doc["recordings"]][1] == 2 and doc["exit_status"] == 2


def test_recordings_are_mcap_files_and_bag_directories(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n", encoding="utf-8")
    (tmp_path / "a.mcap").write_bytes(b"")
    (tmp_path / "notes.txt").write_text("x", encoding="utf-8")
    assert is_recording(bag) and is_recording(tmp_path / "a.mcap")
    assert not is_recording(tmp_path / "notes.txt") and not is_recording(tmp_path)
    assert sorted(e.rid for e in discover(tmp_path)) == ["a", "bag"]


def test_usage_errors(small_fleet: Path, tmp_path: Path) -> None:
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "precious.txt").write_text("keep", encoding="utf-8")
    runner = CliRunner()
    cases = [
        (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "exclude each other"),
        (["--cache", str(tmp_path / "c"), "--no-cache"], "exclude each other"),
    ]
    for extra, text in cases:
        run = runner.invoke(main, ["fleet", str(small_fleet), "-o", str(tmp_path / "o"), *extra])
        assert run.exit_code == 2 and text in run.output, run.output
    run = runner.invoke(main, ["fleet", str(small_fleet), "-o", str(busy), "--no-cache"])
    assert run.exit_code == 2 and "not empty" in run.output
    assert (busy / "precious.txt").read_text(encoding="utf-8") == "keep"
    with pytest.raises(UsageError, match="no recording"):
        discover(tmp_path / "busy")


def test_fleet_json_is_deterministic_outside_run(small_fleet: Path, tmp_path: Path) -> None:
    a = _run(small_fleet, tmp_path / "a", None).document
    b = _run(small_fleet, tmp_path / "a", None).document  # a re-run into the same OUTDIR
    assert _strip(a) == _strip(b)
    text = (tmp_path / "a" / "fleet.json").read_text(encoding="utf-8")
    assert json.loads(text)["run"]["executor"]["executor"] == "in-process"


def test_fleet_help_has_examples_and_documents_every_option() -> None:
    import click

    res = CliRunner().invoke(main, ["fleet", "--help"])
    assert res.exit_code == 0 and "Example" in res.output
    for param in main.commands["fleet"].params:
        if isinstance(param, click.Option):
            assert param.help, param.opts[0]
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    assert "ssmcheck fleet" in readme


@pytest.mark.req("SSM-REQ-125")
def test_a_bug_is_exit_4_with_its_traceback_and_the_fleet_goes_on(small_fleet, tmp_path, monkeypatch) -> None:
    from ssmcheck.fleet import audit_api

    broken = small_fleet / "cell_0" / "run_05.mcap"
    real = audit_api.audit_recording

    def audit(paths, *args, **kwargs):
        if Path(paths[0]) == broken:
            raise ZeroDivisionError("a bug")
        return real(paths, *args, **kwargs)

    monkeypatch.setattr(audit_api, "audit_recording", audit)
    doc = _run(small_fleet, tmp_path / "out", tmp_path / "cache").document
    entries = {r["id"]: r for r in doc["recordings"]}
    bug = entries["cell_0__run_05"]
    assert bug["exit_status"] == 4 and "internal error, please report" in bug["error"]
    trace = tmp_path / "out" / "recordings" / "cell_0__run_05" / "traceback.txt"
    assert str(trace) in bug["error"] and "ZeroDivisionError: a bug" in trace.read_text(encoding="utf-8")
    assert doc["exit_status"] == 4
    assert all(r["verdict_path"] for rid, r in entries.items() if rid != "cell_0__run_05")
    assert len(_entries(tmp_path / "cache")) == 3  # nothing cached for the failed one
