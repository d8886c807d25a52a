"""Multi-process executors: byte-identical to the in-process run, a killed worker, --scheduler.

The reference run is sequential in this process (executors.InProcess, one pass per log); the
other runs are on a LocalCluster of two worker processes, with long logs split into windows.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import cloudpickle
import pytest
from click.testing import CliRunner
from distributed.diagnostics.plugin import WorkerPlugin

from ssmcheck.cli import main
from ssmcheck.fleet.executors import Dask, InProcess
from ssmcheck.fleet.fleet import audit_fleet
from ssmcheck.fleet.run import FleetOptions

WINDOW_S = 0.4  # [s] of log time: the 1.2 s simulated logs are split into windows


class KillOnce(WorkerPlugin):
    """Kills the worker process (os._exit) as it starts the first task whose key holds `part`."""

    def __init__(self, marker: str, part: str) -> None:
        self.marker, self.part = marker, part

    def transition(self, key, start, finish, **kwargs) -> None:
        if finish == "executing" and self.part in str(key) and not os.path.exists(self.marker):
            Path(self.marker).write_text(str(key), encoding="utf-8")
            os._exit(1)


@pytest.fixture(scope="module")
def process_client():
    import dask
    from distributed import Client, LocalCluster

    with (
        dask.config.set({"distributed.scheduler.allowed-failures": 3}),
        LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        yield client


def _reference(small_fleet: Path, out: Path, reports: bool) -> tuple[Path, dict]:
    result = audit_fleet(
        small_fleet, FleetOptions(out, None, reports=reports, window_s=None), executor=InProcess()
    )
    return out, result.document


@pytest.fixture(scope="module")
def reference(small_fleet: Path, tmp_path_factory: pytest.TempPathFactory):
    """Sequential, in this process, one pass per log, without the HTML reports."""
    return _reference(small_fleet, tmp_path_factory.mktemp("ref"), reports=False)


@pytest.fixture(scope="module")
def reference_reports(small_fleet: Path, tmp_path_factory: pytest.TempPathFactory):
    """The same with each recording's HTML report."""
    return _reference(small_fleet, tmp_path_factory.mktemp("ref-reports"), reports=True)


def _files(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def assert_same_outputs(a: Path, b: Path) -> None:
    """Every output byte-identical; fleet.json identical outside `run`."""
    fa, fb = _files(a), _files(b)
    assert sorted(fa) == sorted(fb)
    for rel in fa:
        if rel == "fleet.json":
            da, db = json.loads(fa[rel]), json.loads(fb[rel])
            da.pop("run"), db.pop("run")
            assert da == db
        else:
            assert fa[rel] == fb[rel], rel


def test_a_killed_worker_changes_nothing(small_fleet, reference, process_client, tmp_path) -> None:
    ref_out, ref_doc = reference
    marker = tmp_path / "killed"
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    try:
        process_client.register_plugin(KillOnce(str(marker), "fleet-window-"), name="kill-once")
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    out = tmp_path / "out"
    result = audit_fleet(
        small_fleet, FleetOptions(out, None, reports=False, window_s=WINDOW_S), executor=Dask(process_client)
    )
    assert marker.exists(), "no worker was killed"
    assert marker.read_text(encoding="utf-8").startswith("fleet-window-")
    windows = {rid: r["windows"] for rid, r in result.document["run"]["recordings"].items()}
    assert all(n >= 2 for n in windows.values()), windows  # merged from windows, not the fallback
    assert_same_outputs(ref_out, out)
    assert result.document["exit_status"] == ref_doc["exit_status"]


def test_windows_on_processes_equal_one_pass_in_process(
    small_fleet, reference_reports, process_client, tmp_path
):
    ref_out, _ = reference_reports
    out = tmp_path / "out"
    audit_fleet(
        small_fleet,
        FleetOptions(out, tmp_path / "cache", reports=True, window_s=WINDOW_S),
        executor=Dask(process_client),
    )
    assert_same_outputs(ref_out, out)


def test_the_cli_submits_to_a_running_scheduler(small_fleet, reference, process_client, tmp_path) -> None:
    ref_out, ref_doc = reference
    address = process_client.scheduler.address
    out = tmp_path / "cli"
    run = CliRunner().invoke(
        main,
        ["fleet", str(small_fleet), "-o", str(out), "--scheduler", address, "--no-cache", "--no-reports"],
    )
    assert run.exit_code == ref_doc["exit_status"], run.output
    assert "fleet:" in run.output and "4 recordings" in run.output
    doc = json.loads((out / "fleet.json").read_text(encoding="utf-8"))
    assert doc["run"]["executor"]["executor"] == "scheduler"
    assert doc["run"]["executor"]["scheduler"] == address
    assert_same_outputs(ref_out, out)
